"""One-call identification of a series: both estimators, diagnostics of the chosen one."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits

from eegctl.errors import ConfigError, EegctlError, check_option
from eegctl.seeds import spawn

from .bootstrap import FitIntervals, check_intervals, resample_statistics, summarize_resamples
from .diagnostics import Diagnostics, default_horizon, diagnose, diagnose_many
from .km_batch import KMStatistics, fit_statistics, km_statistics
from .km_data import KMSeries, KMSettings
from .kramers_moyal import ESTIMATORS, KMTargets, KramersMoyal

__all__ = ["ChannelIdentification", "identify_series", "identify_many"]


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
    intervals : FitIntervals or None
        Block-bootstrap intervals and selection frequencies of ``model``'s coefficients
        (:mod:`eegctl.identify.bootstrap`; None unless ``intervals`` resamples were asked).
    """

    dt: float
    model: KramersMoyal
    other: KramersMoyal
    diagnostics: Diagnostics
    targets: KMTargets
    other_targets: KMTargets
    intervals: FitIntervals | None = None

    @property
    def simulated(self) -> np.ndarray:
        """Simulated paths of the chosen model, shape (horizon + 1, n_paths)."""
        return self.diagnostics.simulated

    def to_dict(self) -> dict:
        """JSON-ready ``{"dt", "basis", "estimator", "drift", "diffusion", "diagnostics",
        "other_estimator": {"estimator", "drift", "diffusion"}}``."""
        d = self.model.to_dict()
        o = self.other.to_dict()
        if self.intervals is not None:
            d["drift"].update(self.intervals.drift.to_dict())
            d["diffusion"].update(self.intervals.diffusion.to_dict())
        return {
            "dt": self.dt,
            "basis": d["basis"],
            "estimator": d["estimator"],
            "block_size": d["block_size"],
            "drift": d["drift"],
            "diffusion": d["diffusion"],
            "equations": self.model.equations(),
            "corrections": d["corrections"],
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
    substeps: int | str = "auto",
    intervals: int = 0,
    **km_kwargs,
) -> ChannelIdentification:
    """Fit both Kramers-Moyal estimators to ``x`` (shape (n_samples,), spacing ``dt`` s) and
    diagnose the chosen one.

    ``km_kwargs`` go to :class:`KramersMoyal` (threshold, n_alphas, cv, test_size, refit);
    ``n_paths`` / ``horizon`` / ``substeps`` to :func:`diagnose` (default "auto": the
    local-linearization scheme, one step per sample, stable for a stiff drift; default
    horizon ``min(n_samples - 1, 1500)`` steps, see
    :func:`eegctl.identify.diagnostics.default_horizon`). ``intervals``: block-bootstrap
    resamples of the chosen fit (0 = none, else at least
    :data:`eegctl.identify.bootstrap.MIN_RESAMPLES`; :attr:`ChannelIdentification.intervals`),
    drawn from a stream spawned from ``random_state`` (the diagnostics do not change). Raises
    :class:`eegctl.errors.InputError` for unusable series (see :meth:`KramersMoyal.fit`).
    """
    with threadpool_limits(limits=1, user_api="blas"):
        return _identify_series(
            x, dt, estimator, degree, block_size, random_state, n_paths, horizon, substeps,
            intervals, km_kwargs,
        )


def _identify_series(x, dt, estimator, degree, block_size, random_state, n_paths, horizon,
                     substeps, intervals, km_kwargs):
    rng = np.random.default_rng(random_state)  # a Generator is used as it is
    (res,) = _fit_pairs([x], dt, estimator, degree, block_size, km_kwargs, intervals,
                        _boot_rngs([rng], intervals))
    if isinstance(res, BaseException):
        raise res
    model, other, targets, other_targets, ci = res
    diag = diagnose(
        model.drift_coef_,
        model.diffusion_coef_,
        x,
        dt,
        random_state=rng,
        n_paths=n_paths,
        horizon=horizon,
        substeps=substeps,
    )
    return _assemble(x, dt, model, other, targets, other_targets, diag, ci)


def _boot_rngs(rngs: list[np.random.Generator], intervals: int) -> list[np.random.Generator] | None:
    """The bootstrap stream of each series (None without resamples): a child spawned from its
    generator (spawning does not advance the parent, so the diagnostics draw the same numbers
    with or without intervals)."""
    return [r.spawn(1)[0] for r in rngs] if intervals else None


def _fit_pairs(xs, dt, estimator, degree, block_size, km_kwargs, intervals: int = 0,
               boot_rngs: list[np.random.Generator] | None = None) -> list:
    """Fit both estimators to each series; all Lasso problems of all fits (and of the
    ``intervals`` block-bootstrap resamples of each chosen fit, drawn with ``boot_rngs``, one
    generator per series) are solved in a few batched calls
    (:func:`eegctl.identify.km_batch.fit_statistics`). Returns per series
    ``(model, other, targets, other_targets, fit_intervals)`` (``fit_intervals`` None without
    resamples) or the :class:`eegctl.errors.EegctlError` that made it unusable; invalid
    options raise immediately."""
    check_option("estimator", estimator, ESTIMATORS)
    intervals = check_intervals(intervals)
    other_name = next(e for e in ESTIMATORS if e != estimator)
    kw = dict(degree=degree, block_size=block_size, **km_kwargs)
    pair = (KMSettings(estimator=estimator, **kw), KMSettings(estimator=other_name, **kw))
    out: list = []
    stats: list[KMStatistics] = []
    resampled: list[KMStatistics] = []
    for i, x in enumerate(xs):
        try:  # both estimators share the series' monomials
            series = KMSeries.from_array(x, dt, degree)
            both = [km_statistics(series, settings) for settings in pair]
        except EegctlError as exc:
            out.append(exc)
            continue
        stats += both
        if intervals:
            assert boot_rngs is not None
            resampled += resample_statistics(both[0], intervals, boot_rngs[i])
        out.append(None)
    fitted = fit_statistics(stats + resampled, targets=True)
    fits = iter(fitted[: len(stats)])
    boots = fitted[len(stats):]
    for i, res in enumerate(out):
        if res is None:
            model, other = next(fits), next(fits)
            ci = None
            if intervals:
                ci, boots = summarize_resamples(boots[:intervals], model.n_train), boots[intervals:]
            out[i] = (KramersMoyal.from_fit(model), KramersMoyal.from_fit(other),
                      model.targets, other.targets, ci)
    return out


def _assemble(x, dt, model, other, targets, other_targets, diag, ci=None) -> ChannelIdentification:
    return ChannelIdentification(
        dt=float(dt),
        model=model,
        other=other,
        diagnostics=diag,
        targets=targets,
        other_targets=other_targets,
        intervals=ci,
    )


def identify_many(
    series: Mapping[str, np.ndarray],
    dt: float,
    *,
    estimator: str = "corrected",
    degree: int = 3,
    block_size: int = 1,
    random_state=None,
    n_paths: int = 16,
    horizon: int | None = None,
    substeps: int | str = "auto",
    intervals: int = 0,
    **km_kwargs,
) -> dict[str, ChannelIdentification | EegctlError]:
    """:func:`identify_series` for many series (e.g. all channels), diagnostics batched.

    Every series is fitted as by :func:`identify_series`; the diagnostic simulations of all
    fitted models run in ONE vectorized Euler-Maruyama call
    (:func:`eegctl.identify.diagnostics.diagnose_many`), which is what makes a 23-channel
    hour fast.

    Parameters
    ----------
    series : mapping of name -> array_like, shape (n_samples,)
        The series, all sampled every ``dt`` seconds.
    dt : float
        Sampling interval, s.
    random_state : int, Generator, None, or mapping name -> int/Generator
        A mapping gives each series its own generator; series ``name`` then gets exactly the
        result of ``identify_series(x, dt, random_state=random_state[name], ...)``. A single
        seed or Generator is split into one generator per series (SeedSequence spawning, in
        the order of ``series``).
    estimator, degree, block_size, n_paths, horizon, substeps, intervals, km_kwargs
        As in :func:`identify_series` (the resamples of all series are fitted in the same
        batched calls as the series). ``horizon`` defaults per series to
        ``min(n_samples - 1, 1500)``; series of different lengths are simulated in one
        batch per horizon.

    Returns
    -------
    dict name -> ChannelIdentification, or the :class:`eegctl.errors.EegctlError` that made
    the series unusable (too short, flat, non-finite, degenerate fit ...), in input order.
    Invalid options (e.g. an unknown estimator) raise immediately.
    """
    check_option("estimator", estimator, ESTIMATORS)
    # BLAS threads: the regressions are tall-skinny (n x 4); multithreaded BLAS gains nothing
    # there and thrashes on a shared machine (measured: 4x slower at load 5 on 2 cores)
    with threadpool_limits(limits=1, user_api="blas"):
        return _identify_many(
            series, dt, estimator, degree, block_size, random_state, n_paths, horizon,
            substeps, intervals, km_kwargs,
        )


def _identify_many(series, dt, estimator, degree, block_size, random_state, n_paths, horizon,
                   substeps, intervals, km_kwargs):
    names = list(series)
    if isinstance(random_state, Mapping):
        missing = [n for n in names if n not in random_state]
        if missing:
            raise ConfigError(f"random_state has no generator for series {missing}.")
        streams = spawn([random_state[n] for n in names], len(names))
    else:
        streams = spawn(random_state, len(names))
    rngs = dict(zip(names, streams, strict=True))
    out: dict = {}
    fitted: dict = {}
    fits = _fit_pairs([series[n] for n in names], dt, estimator, degree, block_size, km_kwargs,
                      intervals, _boot_rngs(streams, intervals))
    for name, res in zip(names, fits, strict=True):
        if isinstance(res, BaseException):
            out[name] = res
        else:
            fitted[name] = res
    groups: dict[int, list[str]] = {}
    for name in fitted:
        n = np.asarray(series[name]).size
        h = default_horizon(n) if horizon is None else int(horizon)
        groups.setdefault(h, []).append(name)
    diags: dict = {}
    for h, group in groups.items():
        models = [
            (fitted[n][0].drift_coef_, fitted[n][0].diffusion_coef_, series[n]) for n in group
        ]
        res = diagnose_many(
            models, dt, random_state=[rngs[n] for n in group], n_paths=n_paths, horizon=h,
            substeps=substeps,
        )
        diags.update(zip(group, res, strict=True))
    result: dict = {}
    for name in names:
        if name in out:
            result[name] = out[name]
            continue
        x = np.asarray(series[name], dtype=float)
        model, other, targets, other_targets, ci = fitted[name]
        result[name] = _assemble(x, dt, model, other, targets, other_targets, diags[name], ci)
    return result
