"""The demo job (README command 1): the main pipeline on the bundled sample recording."""

from __future__ import annotations

import logging
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from eegctl.io import RecordingInfo, read_info
from eegctl.io.sample import SAMPLE_EDF_NAME, write_sample_recording
from eegctl.options import NOISE_MODES
from eegctl.results.control import ControlResult
from eegctl.results.identify import IdentifyResult

from .control import choose_channel, run_control
from .identify import RunOutput, load_eeg_config, run_identify

__all__ = ["DemoOutput", "find_sample", "run_demo"]

logger = logging.getLogger("eegctl")

@dataclass(frozen=True)
class DemoOutput:
    """What the demo did: the sample used, its header and each stage's outputs.

    ``identify.result`` holds the seizures found (``recording.seizures``); ``control`` maps the
    noise mode (``"causal"``, ``"oracle"``) to that run's output, on the channel that carries
    the most of the seizure (``channel``; ``channel_choice`` says why).
    """

    sample: Path
    regenerated: bool
    info: RecordingInfo
    identify: RunOutput[IdentifyResult]
    control: dict[str, RunOutput[ControlResult]] = field(default_factory=dict)
    channel: str = ""
    channel_choice: str = ""


def find_sample(out: str | os.PathLike) -> tuple[Path, bool]:
    """The bundled sample ``data/chb00_01.edf`` of a checkout, or a regenerated identical copy.

    An installed eegctl run outside the checkout has no ``data/``: the sample is then written
    (deterministically, from the same seed) to ``out/sample/``.
    """
    for folder in (Path.cwd() / "data", Path(__file__).resolve().parents[2] / "data"):
        if (folder / SAMPLE_EDF_NAME).is_file():
            return folder / SAMPLE_EDF_NAME, False
    paths = write_sample_recording(Path(out) / "sample")
    return Path(paths["edf"]), True


def run_demo(
    out: str | os.PathLike = "reports",
    *,
    progress: Callable[[str], None] | None = None,
    command_line: list[str] | None = None,
) -> DemoOutput:
    """info + identify (all EEG channels) + control, in both noise modes, of the channel that
    carries the most of the seizure (:func:`~eegctl.pipeline.control.choose_channel`)."""
    sample, regenerated = find_sample(out)
    say = progress or (lambda msg: None)
    say(f"sample recording: {sample}" + (" (regenerated)" if regenerated else ""))
    info = read_info(sample)
    cfg = load_eeg_config()
    say("identifying every EEG channel")
    ident = run_identify(info, config=cfg, out=out, command_line=command_line)
    control: dict[str, RunOutput[ControlResult]] = {}
    channel, why = choose_channel(info, cfg)
    say(why)
    for mode in NOISE_MODES:
        say(f"control of {channel} ({mode} noise mode)")
        mcfg = load_eeg_config(data={"control": {"noise_mode": mode}})
        control[mode] = run_control(info, channel, config=mcfg, model=ident.result_path, out=out,
                                    channel_choice=why,
                                    command_line=command_line,
                                    sha256=ident.result.input.sha256 if ident.result.input else None)
    return DemoOutput(sample=sample, regenerated=regenerated, info=info, identify=ident, control=control,
                      channel=channel, channel_choice=why)
