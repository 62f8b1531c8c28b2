"""One-call identification of a series: both estimators, diagnostics of the chosen one."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from eegctl.errors import check_option

from .diagnostics import Diagnostics, diagnose
from .kramers_moyal import ESTIMATORS, KMTargets, KramersMoyal

__all__ = ["ChannelIdentification", "identify_series"]


@dataclass(frozen=True)
class ChannelIdentification:
    """Result of :func:`identify_series` for one series.

    Attributes
    ----------
    dt : float
        Sampling interval, s.
    model : KramersMoyal
        Fitted chosen estimator.
    other : KramersMoyal
        Fitted other estimator (side-by-side comparison).
    diagnostics : Diagnostics
        Diagnostics of ``model`` (``diagnostics.simulated`` holds the simulated paths).
    targets : KMTargets
        Targets and fitted values of ``model`` on the series (for f/g^2 true vs pred plots).
    other_targets : KMTargets
        The same for ``other``.
    """

    dt: float
    model: KramersMoyal
    other: KramersMoyal
    diagnostics: Diagnostics
    targets: KMTargets
    other_targets: KMTargets

    @property
    def simulated(self) -> np.ndarray:
        """Simulated paths of the chosen model, shape (horizon + 1, n_paths)."""
        return self.diagnostics.simulated

    def to_dict(self) -> dict:
        """JSON-ready ``{"dt", "basis", "estimator", "drift", "diffusion", "diagnostics",
        "other_estimator": {"estimator", "drift", "diffusion"}}``."""
        d = self.model.to_dict()
        o = self.other.to_dict()
        return {
            "dt": self.dt,
            "basis": d["basis"],
            "estimator": d["estimator"],
            "block_size": d["block_size"],
            "drift": d["drift"],
            "diffusion": d["diffusion"],
            "equations": self.model.equations(),
            "diagnostics": self.diagnostics.to_dict(),
            "other_estimator": {
                "estimator": o["estimator"],
                "drift": o["drift"],
                "diffusion": o["diffusion"],
                "equations": self.other.equations(),
            },
        }


def identify_series(
    x,
    dt: float,
    *,
    estimator: str = "corrected",
    degree: int = 3,
    block_size: int = 1,
    random_state: int | np.random.Generator | None = None,
    n_paths: int = 16,
    horizon: int | None = None,
    **km_kwargs,
) -> ChannelIdentification:
    """Fit both Kramers-Moyal estimators to ``x`` (shape (n_samples,), spacing ``dt`` s) and
    diagnose the chosen one.

    ``km_kwargs`` go to :class:`KramersMoyal` (threshold, n_alphas, cv, test_size);
    ``n_paths`` / ``horizon`` to :func:`diagnose`. Raises :class:`eegctl.errors.InputError`
    for unusable series (see :meth:`KramersMoyal.fit`).
    """
    check_option("estimator", estimator, ESTIMATORS)
    other_name = next(e for e in ESTIMATORS if e != estimator)
    kw = dict(degree=degree, block_size=block_size, **km_kwargs)
    model = KramersMoyal(estimator=estimator, **kw).fit(x, dt)
    other = KramersMoyal(estimator=other_name, **kw).fit(x, dt)
    diag = diagnose(
        model.drift_coef_,
        model.diffusion_coef_,
        x,
        dt,
        random_state=random_state,
        n_paths=n_paths,
        horizon=horizon,
    )
    return ChannelIdentification(
        dt=float(dt),
        model=model,
        other=other,
        diagnostics=diag,
        targets=model.targets(x),
        other_targets=other.targets(x),
    )
