"""Configuration of the EEG pipeline (identify and control); defaults of pipelines/eeg.toml.

Precedence: these defaults < ``pipelines/eeg.toml`` (or a file given by the user) < command
line options. Settings that change results live here; execution settings (output folder,
report on/off) are arguments of the run functions.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from eegctl.errors import ConfigError, check_option
from eegctl.options import ESTIMATORS, MODEL_CLASSES, NOISE_MODES, NORMALIZATIONS

__all__ = ["PreprocessConfig", "IdentifyConfig", "ControlConfig", "EEGConfig"]


@dataclass(frozen=True)
class PreprocessConfig:
    """Loading and preprocessing (METHOD.md section 1).

    downsample: block length N (dt = N / sfreq); normalize: minmax | zscore | none;
    window_samples / onset_sample: the paper's window layout (1500 samples, onset at 600);
    start / duration (s): override the window placement; onset (s): explicit seizure onset.
    """

    downsample: int = 16
    normalize: str = "minmax"
    window_samples: int = 1500
    onset_sample: int = 600
    start: float | None = None
    duration: float | None = None
    onset: float | None = None

    def __post_init__(self) -> None:
        check_option("preprocess.normalize", self.normalize, NORMALIZATIONS)
        if self.downsample < 1:
            raise ConfigError(f"preprocess.downsample must be >= 1, got {self.downsample}.", key="preprocess.downsample")


@dataclass(frozen=True)
class IdentifyConfig:
    """Kramers-Moyal identification (METHOD.md section 2).

    estimator: corrected (default; dt- and block-average-aware) | paper (the naive method);
    threshold: relative sparsity threshold (None: the estimator's default, 0.1 for corrected
    with its least-squares refit, 1e-3 for paper); test_size: the held-out tail (paper 300/1500);
    regimes: also fit the pre-ictal and ictal parts separately; diagnostic_paths: simulated
    paths of the identified SDE used by the diagnostics; model_class: 1d (default, the paper's) |
    oscillator (second-order Langevin, can carry a rhythm) | auto (both, keep per channel the
    better held-out one-step prediction).
    """

    estimator: str = "corrected"
    degree: int = 3
    threshold: float | None = None
    n_alphas: int = 100
    cv: int = 5
    test_size: float = 0.2
    regimes: bool = False
    diagnostic_paths: int = 20
    model_class: str = "1d"

    def __post_init__(self) -> None:
        check_option("identify.estimator", self.estimator, ESTIMATORS)
        check_option("identify.model_class", self.model_class, MODEL_CLASSES)


@dataclass(frozen=True)
class ControlConfig:
    """S-NGRC control of an identified channel model (METHOD.md sections 3, 4 and 6).

    The phases share one time axis, the "seizure-state data": the window's samples after the
    resting-state block (``window[target_samples:]``; paper: samples 501-1500, onset at 600).
    Phase A = its samples ``[0, train_steps)``, Phase B = the next ``validate_steps``, Phase C =
    ``[control_start, control_start + control_steps]`` (paper: 200 / 200 / from 400, 100 steps).
    See :mod:`eegctl.pipeline.control` for every choice.

    noise_mode: causal (O_n = 0, the only mode a device could run) | oracle (exact future noise,
    the paper's idealization); gain: k of K = k I, |k| < 1; u_max: bound on |u| (normalized
    units / s; the control enters the drift, dX = (f + u) dt), ``inf`` for none; trigger:
    event-trigger threshold on |e| (normalized units; 0 = update every step);
    perturbation_law / perturbation_amplitude A: the Phase A/B excitation, u ~ U(-A, A) or
    N(0, A^2) drawn per step and held over it; train_steps / validate_steps: Phase A / B lengths
    (steps); control_start: first Phase C sample of the seizure-state data (>= train_steps +
    validate_steps); control_steps: Phase C length (0 = to the end of the seizure within the
    window); target_samples: resting-state block at the start of the window (the target).
    """

    noise_mode: str = "causal"
    gain: float = 0.0
    u_max: float = 5.0
    trigger: float = 0.0
    perturbation_law: str = "uniform"
    perturbation_amplitude: float = 1.0
    train_steps: int = 200
    validate_steps: int = 200
    control_start: int = 400
    control_steps: int = 100
    target_samples: int = 500

    def __post_init__(self) -> None:
        check_option("control.noise_mode", self.noise_mode, NOISE_MODES)
        check_option("control.perturbation_law", self.perturbation_law, ("uniform", "gaussian"))
        if not abs(self.gain) < 1:
            raise ConfigError(f"control.gain must satisfy |k| < 1 (spectral radius), got {self.gain}.", key="control.gain")
        if not self.u_max > 0:
            raise ConfigError(f"control.u_max must be > 0 (inf for no bound), got {self.u_max}; e.g. 5.", key="control.u_max")
        if not (self.trigger >= 0 and self.trigger < float("inf")):
            raise ConfigError(f"control.trigger must be a finite number >= 0, got {self.trigger}.", key="control.trigger")
        if not (0 < self.perturbation_amplitude < float("inf")):
            raise ConfigError(
                f"control.perturbation_amplitude must be a finite number > 0, got {self.perturbation_amplitude}; "
                "e.g. 1.", key="control.perturbation_amplitude",
            )
        for name, low in (("train_steps", 1), ("validate_steps", 1), ("control_start", 1),
                          ("control_steps", 0), ("target_samples", 1)):
            if getattr(self, name) < low:
                raise ConfigError(f"control.{name} must be >= {low}, got {getattr(self, name)}.", key=f"control.{name}")
        if self.control_start < self.train_steps + self.validate_steps:
            raise ConfigError(
                f"control.control_start ({self.control_start}) must be >= train_steps + validate_steps "
                f"({self.train_steps} + {self.validate_steps}): the three phases follow each other on one "
                "time axis. Raise control_start or shorten the training/validation phases."
            )


@dataclass(frozen=True)
class EEGConfig:
    """The EEG pipeline: preprocess, identify, control, and the seed of every random draw."""

    seed: int = 0
    preprocess: PreprocessConfig = field(default_factory=PreprocessConfig)
    identify: IdentifyConfig = field(default_factory=IdentifyConfig)
    control: ControlConfig = field(default_factory=ControlConfig)
