"""Well-posedness table of the shared real recordings (issue 19): verdicts and analytic checks.

For each real recording in ``../shared/data`` (the CHB-MIT excerpt, EEGMMIDB S001R03, the
Ombao recording), with the default pipeline configuration (``pipelines/eeg.toml``: all EEG
channels, default window, seed 0) and each estimator (``corrected``, ``paper``), prints:

- the verdict counts (``usable``, ``poor fit``, ``collapses``, ``blows up``, ``ill-posed``)
  and the simulated check's own verdicts (frozen thresholds) beside them;
- the analytic counts of :func:`eegctl.identify.wellposed.check_well_posed`: g^2 < 0
  somewhere on the data range, g^2 below its margin, drift not confining, ill-posed;
- constrained fits (drift / g^2 moved by the well-posedness constraints), constrained fits
  that failed, and fallbacks from ``corrected`` to ``paper`` (always 0: there is none).

With ``--steps``: per step of the fit (``corrections.steps`` of the result), the channels
whose drift is not confining or has a positive cubic term, or whose g^2 is negative on the
data range after that step.

Run by hand (about ten seconds): ``/work/venv-identify/bin/python benchmarks/wellposed_table.py
[--data ../shared/data] [--json FILE]``. Rerun it after a change to compare.
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path

from eegctl.identify.wellposed import check_well_posed
from eegctl.pipeline.identify import identify_recording, load_eeg_config

RECORDINGS = {
    "chbmit excerpt": "chbmit/chb01_03_NonSeizure.edf",
    "S001R03": "eegmmidb/S001R03.edf",
    "ombao": "ombao/ombao_8ch_preictal_ictal.edf",
}
VERDICT_ORDER = ("usable", "poor fit", "collapses", "blows up", "ill-posed")


def table_row(path: Path, estimator: str) -> dict:
    """Counts of one recording and estimator."""
    cfg = load_eeg_config(overrides=[f"identify.estimator={estimator}"])
    result, arrays = identify_recording(path, config=cfg)
    data = arrays["overview_normalized"]
    verdicts: Counter = Counter()
    simulated: Counter = Counter()
    counts: Counter = Counter()
    for fit in result.channels.values():
        diag = fit.diagnostics
        verdicts[diag.verdict] += 1
        simulated[getattr(diag, "simulated_verdict", None) or diag.verdict] += 1
        chk = check_well_posed(fit.drift.coef, fit.diffusion.coef, data[:, fit.index].astype(float))
        counts["g2 < 0 on range"] += chk.g2_min < 0
        counts["g2 below margin"] += not chk.g2_ok
        counts["drift not confining"] += not chk.drift_confining
        counts["positive top-odd drift"] += bool(len(fit.drift.coef) > 3 and fit.drift.coef[3] > 0)
        counts["ill-posed"] += not chk.well_posed
        cons = getattr(fit.corrections, "constrained", None)
        if cons is not None:
            counts["drift constrained"] += cons.drift_changed
            counts["g2 constrained"] += cons.diffusion_changed
            counts["constraint failures"] += (cons.drift_failure or cons.diffusion_failure) is not None
            counts["fallback to paper"] += 0  # eegctl has no per-channel corrected -> paper fallback
    steps: Counter = Counter()
    for fit in result.channels.values():  # what each step of the fit gave (corrections.steps)
        x = data[:, fit.index].astype(float)
        for st in fit.corrections.steps:
            if st.drift_coef:
                chk = check_well_posed(st.drift_coef, [1.0], x)
                steps[f"{st.step}: drift not confining"] += not chk.drift_confining
                steps[f"{st.step}: cubic > 0"] += bool(len(st.drift_coef) > 3 and st.drift_coef[3] > 0)
            elif st.g2_min is not None:
                steps[f"{st.step}: min g2 < 0"] += st.g2_min < 0
    return {
        "channels": len(result.channels),
        "steps": dict(steps),
        "verdicts": {k: verdicts[k] for k in VERDICT_ORDER if verdicts[k]},
        "simulated": {k: simulated[k] for k in VERDICT_ORDER if simulated[k]},
        "analytic": dict(counts),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=str(Path(__file__).resolve().parents[1] / ".." / "shared" / "data"))
    ap.add_argument("--json", default=None, help="also write the table as JSON here")
    ap.add_argument("--steps", action="store_true", help="also count, per step of the fit, the "
                    "channels with a non-confining drift, a positive cubic or a negative g^2")
    args = ap.parse_args()
    out = {}
    for name, rel in RECORDINGS.items():
        path = Path(args.data) / rel
        if not path.exists():
            print(f"{name}: {path} absent, skipped")  # noqa: T201
            continue
        for est in ("corrected", "paper"):
            row = table_row(path, est)
            out[f"{name} / {est}"] = row
            print(f"{name:15s} {est:9s} n={row['channels']:2d}  verdicts {row['verdicts']}  "  # noqa: T201
                  f"simulated {row['simulated']}  analytic {row['analytic']}")
            if args.steps:
                for step, count in row["steps"].items():
                    print(f"    {step:90s} {count}")  # noqa: T201
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
