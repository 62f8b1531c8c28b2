"""Well-posedness section of the identify report (issue 19), from the saved result alone.

Per channel: the analytic check (:class:`eegctl.identify.wellposed.WellPosedness`: confining
drift, g^2 above its margin on the data range) beside the simulated check's own verdict, what
the well-posedness constraints changed, and the coefficients after each step of the fit
(``corrections.steps``, CSV export). Results saved before these fields existed show a note.
"""

from __future__ import annotations

from typing import Any

from eegctl.results.identify import IdentifyResult

from .html import Report

__all__ = ["wellposed_section"]


def _row(ch: str, fit: Any) -> dict[str, Any]:
    dg, cons = fit.diagnostics, fit.corrections.constrained
    wp = dg.well_posedness
    row: dict[str, Any] = {"channel": ch, "verdict": dg.verdict, "simulated verdict": dg.simulated_verdict or dg.verdict}
    if wp is not None:
        beyond = ", ".join(f"{r:.3g}" for r in wp.drift_sign_changes_beyond) or "none"
        row.update({"well posed": wp.well_posed, "drift leading term": wp.drift_leading,
                    "f changes sign beyond the data at": beyond, "min g^2 on range": wp.g2_min,
                    "g^2 margin": wp.g2_margin})
    if cons is not None:
        row.update({"drift constrained (RMS change)": cons.drift_change_rms if cons.drift_changed else "no",
                    "g^2 constrained (RMS change)": cons.diffusion_change_rms if cons.diffusion_changed else "no",
                    "constraint failure": cons.drift_failure or cons.diffusion_failure or "none"})
    return row


def wellposed_section(rep: Report, result: IdentifyResult) -> None:
    """Add the "Well-posedness" section: counts, a table per channel and the fit steps (CSV)."""
    import pandas as pd

    sec = rep.section("Well-posedness")
    chans = result.channels
    checked = [d.diagnostics.well_posedness for d in chans.values() if d.diagnostics.well_posedness is not None]
    if not checked:
        sec.text("This result was saved before the analytic well-posedness check existed; rerun identify to see it.")
        return
    ill = sum(not w.well_posed for w in checked)
    cons = [d.corrections.constrained for d in chans.values() if d.corrections.constrained is not None]
    sec.text(
        f"A model can stand in for the recording only if its drift is confining (highest power odd with a negative "
        f"coefficient) and g^2 stays above a margin (a fraction of its mean) on the data range. {ill} of "
        f"{len(checked)} channel(s) fail this analytic check (verdict 'ill-posed' unless the simulation already "
        f"showed a collapse or blow-up). The fit constrains both: the drift of {sum(c.drift_changed for c in cons)} "
        f"and the g^2 of {sum(c.diffusion_changed for c in cons)} channel(s) were moved to the closest well-posed "
        f"model; {sum((c.drift_failure or c.diffusion_failure) is not None for c in cons)} constrained fit(s) failed. "
        "No channel falls back from one estimator to the other (0 fallbacks)."
    )
    rows = [_row(ch, d) for ch, d in chans.items()]
    sec.table(rows, caption="Analytic well-posedness, the simulated check's verdict and the constraints, per channel")
    steps = [{"channel": ch, "step": s.step, "drift coef": " ".join(f"{v:.4g}" for v in s.drift_coef),
              "g^2 coef": " ".join(f"{v:.4g}" for v in s.diffusion_coef), "min g^2 on range": s.g2_min}
             for ch, d in chans.items() for s in d.corrections.steps]
    if steps:
        sec.csv_export("fit-steps", pd.DataFrame(steps), "the coefficients after each step of each channel's fit")
