"""The bundled synthetic sample recording: generate it and write it in CHB-MIT format.

``write_sample_recording("data")`` writes ``data/chb00_01.edf`` and ``data/chb00-summary.txt``
(patient "chb00" does not exist in CHB-MIT, so the files are clearly synthetic). The model is
:mod:`eegctl.simulate.eeg_model`; ``data/README.md`` describes it.
"""

from __future__ import annotations

import datetime as _dt
import logging
import os
from pathlib import Path

from eegctl.errors import InputError
from eegctl.io.edf_write import SummaryEntry, write_chbmit_summary, write_edf
from eegctl.simulate.eeg_model import DEFAULT_SEED, generate_sample

__all__ = ["DEFAULT_SEED", "SAMPLE_EDF_NAME", "SAMPLE_SUMMARY_NAME", "write_sample_recording"]

SAMPLE_EDF_NAME = "chb00_01.edf"
SAMPLE_SUMMARY_NAME = "chb00-summary.txt"
SAMPLE_START = _dt.datetime(2000, 1, 1, 10, 0, 0)  # neutral placeholder date and time

logger = logging.getLogger("eegctl")


def write_sample_recording(
    out_dir: str | os.PathLike = "data",
    *,
    seed: int = DEFAULT_SEED,
    duration_s: float = 240.0,
) -> dict[str, Path]:
    """Generate the synthetic sample and write the EDF and its summary into ``out_dir``.

    Parameters
    ----------
    out_dir : path-like
        Output folder (created if missing). Existing sample files there are replaced atomically.
    seed : int
        Seed of the generator (default :data:`DEFAULT_SEED`); the same seed gives the same bytes.
    duration_s : float
        Length [s], a whole number of seconds, at least 20. The seizure lies at
        round(5/12 * duration) .. round(3/4 * duration) s (100-180 s for the default 240 s).

    Returns
    -------
    dict
        ``{"edf": Path, "summary": Path}``.

    Raises
    ------
    InputError
        For a bad seed or duration (nothing is written).
    """
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError(f"seed must be a non-negative integer; got {seed!r}. Use e.g. --seed 1.")
    if not float(duration_s).is_integer():
        raise InputError(
            f"duration must be a whole number of seconds (EDF records of 1 s); got {duration_s!r}."
            " Use e.g. --duration 240."
        )
    try:
        data, ch_names, meta = generate_sample(seed=seed, duration_s=float(duration_s))
    except ValueError as exc:
        raise InputError(str(exc)) from None
    out = Path(out_dir)
    edf_path = out / SAMPLE_EDF_NAME
    summary_path = out / SAMPLE_SUMMARY_NAME
    write_edf(
        edf_path,
        data,
        meta["sfreq"],
        ch_names,
        start_datetime=SAMPLE_START,
        patient_id="X X X Synthetic_eegctl_sample",
        recording_id=f"Startdate 01-JAN-2000 X eegctl synthetic_seed_{seed}",
    )
    entry = SummaryEntry(
        file_name=SAMPLE_EDF_NAME,
        start_time=SAMPLE_START.time(),
        duration_s=meta["duration_s"],
        seizures=((meta["onset_s"], meta["offset_s"]),),
    )
    write_chbmit_summary(summary_path, [entry], sfreq=meta["sfreq"], ch_names=ch_names)
    logger.info("wrote %s and %s (seed %d, %g s)", edf_path, summary_path, seed, duration_s)
    return {"edf": edf_path, "summary": summary_path}
