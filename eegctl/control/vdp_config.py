"""Settings of the Van der Pol validation of S-NGRC control (METHOD.md section 5).

Frozen dataclasses holding every science setting with its default (documented in
``pipelines/vdp.toml``); :mod:`eegctl.pipeline.validate_config` adds the case names, the
execution settings and the paper's reported values.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Literal

__all__ = [
    "SystemSection",
    "SweepSection",
    "DataSection",
    "PerturbationSection",
    "ModelSection",
    "ControlSection",
    "VdPConfig",
]


@dataclass(frozen=True)
class SystemSection:
    """Van der Pol parameters: noise amplitudes s1, s2 (1/sqrt(s)), time-scale ratio eps,
    ``noise`` "additive" (s1 dW1, s2/sqrt(eps) dW2) or "multiplicative" (x s1 dW1, ...)."""

    s1: float = 0.1
    s2: float = 0.1
    eps: float = 1.0
    noise: Literal["additive", "multiplicative"] = "additive"


@dataclass(frozen=True)
class SweepSection:
    """Grid of settings: when both lists are non-empty, every (sigma, eps) pair is run with
    s1 = s2 = sigma (the robustness case); otherwise the single [system] setting."""

    sigma: tuple[float, ...] = ()
    eps: tuple[float, ...] = ()


@dataclass(frozen=True)
class DataSection:
    """Training trajectory: samples simulated, discarded, used for training and testing;
    initial state range (uniform, both components)."""

    n_samples: int = 2000
    n_discard: int = 500
    n_train: int = 1000
    n_test: int = 500
    x0_low: float = -2.0
    x0_high: float = 2.0


@dataclass(frozen=True)
class PerturbationSection:
    """Training perturbation u (the paper does not give its law): i.i.d. draws held for
    ``hold`` steps, "uniform" on [-amplitude, amplitude] or "gaussian" with std amplitude."""

    law: Literal["uniform", "gaussian"] = "uniform"
    amplitude: float = 5.0
    hold: int = 1


@dataclass(frozen=True)
class ModelSection:
    """Ridge grid (log-spaced, ``n_alphas`` values), validation tail fraction, constant."""

    alpha_min: float = 1e-12
    alpha_max: float = 1e2
    n_alphas: int = 141
    val_fraction: float = 0.2
    constant: bool = False


@dataclass(frozen=True)
class ControlSection:
    """Control run timeline (step indices from the run start), desired trajectory scales on
    [start, switches[0]), [switches[0], switches[1]), ... , gain k (K = k I), saturation
    u_max, event trigger, noise modes, divergence bound (|x| beyond it = diverged)."""

    start: int = 700
    switches: tuple[int, ...] = (1100, 1500)
    end: int = 2000
    scales: tuple[float, ...] = (1.2, 0.8, 0.5)
    gain: float = 0.0
    u_max: float = float("inf")
    trigger: float = 0.0
    noise_modes: tuple[Literal["oracle", "causal"], ...] = ("oracle", "causal")
    bound: float = 1e3


@dataclass(frozen=True)
class VdPConfig:
    """One Van der Pol validation case (science settings only).

    ``dt`` in seconds; ``seed`` is the base seed (seed j of ``n_seeds`` is
    ``eegctl.seeds.spawn(seed, n_seeds)[j]``, i.e. ``SeedSequence(seed).spawn(n_seeds)[j]``,
    fixed before any result was seen).
    """

    name: str = "vdp"
    dt: float = 0.02
    seed: int = 20250514
    n_seeds: int = 5
    system: SystemSection = field(default_factory=SystemSection)
    sweep: SweepSection = field(default_factory=SweepSection)
    data: DataSection = field(default_factory=DataSection)
    perturbation: PerturbationSection = field(default_factory=PerturbationSection)
    model: ModelSection = field(default_factory=ModelSection)
    control: ControlSection = field(default_factory=ControlSection)

    def __post_init__(self) -> None:
        from eegctl.errors import ConfigError

        if not (self.dt > 0):
            raise ConfigError(f"dt must be > 0 seconds, got {self.dt!r}; e.g. 0.02.", key="dt")
        if self.n_seeds < 1:
            raise ConfigError(f"n_seeds must be >= 1, got {self.n_seeds!r}.", key="n_seeds")
        d, c = self.data, self.control
        if d.n_discard + d.n_train + d.n_test > d.n_samples:
            raise ConfigError(
                f"data: n_discard + n_train + n_test = {d.n_discard + d.n_train + d.n_test} "
                f"exceeds n_samples = {d.n_samples}."
            )
        marks = (c.start, *c.switches, c.end)
        if c.start < 1 or any(b <= a for a, b in zip(marks, marks[1:], strict=False)):
            raise ConfigError(
                f"control: need 1 <= start < switches... < end, got start={c.start}, "
                f"switches={list(c.switches)}, end={c.end}."
            )
        if len(c.scales) != len(c.switches) + 1:
            raise ConfigError(
                f"control.scales needs len(switches) + 1 = {len(c.switches) + 1} values, "
                f"got {list(c.scales)}."
            )
        if not c.noise_modes:
            raise ConfigError("control.noise_modes must name at least one of 'oracle', 'causal'.")
        from .inverse import check_gain

        try:
            check_gain(c.gain, 2)
        except ConfigError as exc:
            raise ConfigError(f"control.gain: {exc}", key="control.gain") from None
        if not (c.u_max > 0) or not (c.trigger >= 0) or not (c.bound > 0):
            raise ConfigError(
                f"control: need u_max > 0, trigger >= 0, bound > 0; got u_max={c.u_max}, "
                f"trigger={c.trigger}, bound={c.bound}."
            )
        if self.perturbation.amplitude < 0 or self.perturbation.hold < 1:
            raise ConfigError(
                f"perturbation: need amplitude >= 0 and hold >= 1, got "
                f"{self.perturbation.amplitude} and {self.perturbation.hold}."
            )
        if bool(self.sweep.sigma) != bool(self.sweep.eps):
            raise ConfigError("sweep.sigma and sweep.eps must both be set (or both empty).")

    def settings(self) -> list[SystemSection]:
        """The system settings this case runs (one, or the sweep grid, sigma-major)."""
        if self.sweep.sigma:
            return [
                replace(self.system, s1=s, s2=s, eps=e) for s in self.sweep.sigma for e in self.sweep.eps
            ]
        return [self.system]
