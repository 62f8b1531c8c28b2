"""Choosing the analysis window (METHOD.md section 1: the paper's layout)."""

from __future__ import annotations

import logging
from dataclasses import dataclass

from eegctl.errors import InputError

__all__ = ["Window", "choose_window", "MIN_SAMPLES"]

logger = logging.getLogger("eegctl")

MIN_SAMPLES = 200
"""Fewest downsampled samples an analysis window may hold."""


@dataclass(frozen=True)
class Window:
    """An analysis window in seconds from the start of the recording.

    Attributes
    ----------
    start_s, stop_s : float
        Span of the window.
    onset_s : float or None
        Seizure onset (None when no seizure is known).
    placement : str
        How the window was placed, in words (shown to the user).
    clipped : bool
        True when the requested window did not fit and was clipped to the recording.
    """

    start_s: float
    stop_s: float
    onset_s: float | None
    placement: str
    clipped: bool = False

    @property
    def duration_s(self) -> float:
        return self.stop_s - self.start_s

    def to_dict(self) -> dict:
        return {"start_s": self.start_s, "stop_s": self.stop_s, "onset_s": self.onset_s,
                "placement": self.placement, "clipped": self.clipped}


def choose_window(
    duration_s: float,
    dt: float,
    *,
    onset_s: float | None = None,
    start_s: float | None = None,
    window_duration_s: float | None = None,
    n_samples: int = 1500,
    onset_sample: int = 600,
    recording: str = "",
) -> Window:
    """Place the analysis window.

    Default: ``n_samples`` downsampled samples (of ``dt`` seconds) with the seizure onset at
    sample ``onset_sample`` (the paper: 1500 and 600), or from the start of the recording
    when no seizure is known. ``start_s`` / ``window_duration_s`` override. A window that does
    not fit is clipped to the recording (with a warning naming ``recording``); fewer than :data:`MIN_SAMPLES`
    downsampled samples is an error.
    """
    if start_s is not None and start_s < 0:
        raise InputError(f"--start must be >= 0 s, got {start_s:g}.")
    if window_duration_s is not None and window_duration_s <= 0:
        raise InputError(f"--duration must be > 0 s, got {window_duration_s:g}.")
    length = window_duration_s if window_duration_s is not None else n_samples * dt
    where = f"{recording}: " if recording else ""
    if start_s is not None and start_s >= duration_s:
        raise InputError(
            f"{where}--start {start_s:.12g} s lies beyond the recording's end ({duration_s:.12g} s); give "
            f"--start below {duration_s:.12g} s."
        )
    if start_s is not None:
        start, placement = float(start_s), f"from --start {start_s:g} s"
    elif onset_s is not None:
        start = onset_s - onset_sample * dt
        placement = f"seizure onset at sample {onset_sample} of the window (the paper's layout)"
    else:
        start, placement = 0.0, "from the start of the recording (no seizure known)"
    stop = start + length
    clipped = False
    if start < 0 or stop > duration_s:
        clipped = True
        new_start, new_stop = max(0.0, start), min(duration_s, stop)
        logger.warning(
            "%sthe analysis window [%.2f, %.2f) s does not fit the recording (%.2f s); clipped to [%.2f, %.2f) s",
            f"{recording}: " if recording else "", start, stop, duration_s, new_start, new_stop,
        )
        start, stop = new_start, new_stop
        placement += " (clipped to the recording)"
    if (stop - start) / dt < MIN_SAMPLES:
        fit = f" (clipped to the recording's {duration_s:g} s)" if clipped else ""
        raise InputError(
            f"{where}the analysis window [{start:.2f}, {stop:.2f}) s{fit} holds {int((stop - start) / dt)} "
            f"samples at dt = {dt:g} s; at least {MIN_SAMPLES} ({MIN_SAMPLES * dt:g} s) are needed: use a "
            "longer recording, an earlier --start, a longer --duration or a smaller --downsample."
        )
    return Window(start_s=start, stop_s=stop, onset_s=onset_s, placement=placement, clipped=clipped)
