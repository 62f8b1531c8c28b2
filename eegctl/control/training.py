"""Training of an S-NGRC on a perturbed trajectory of a plant (METHOD.md sections 4 and 6).

Phase A: the plant ``dX = (f(X) + u) dt + g(X) dW`` is simulated under a random perturbation
u (:func:`perturbation`) and S-NGRC (noise feature ``g(X_i) dW_i`` and a constant feature) is
fitted on the first ``train_steps`` steps with the ridge alpha chosen on a validation tail
(:class:`eegctl.model.NGRC`). Phase B scores one-step prediction on the next
``validate_steps`` unseen steps, with the true noise feature and causally (noise feature 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from eegctl.errors import ModelError
from eegctl.model import NGRC
from eegctl.simulate import PolynomialSDE, euler_maruyama

__all__ = ["PERTURBATION_LAWS", "NGRCTraining", "TrainedNGRC", "perturbation", "train_ngrc"]

PERTURBATION_LAWS = ("uniform", "gaussian")
"""Laws of the training perturbation: ``uniform`` U(-A, A) or ``gaussian`` N(0, A^2)."""


def perturbation(
    law: str, amplitude: float, n: int, rng: np.random.Generator, *, n_dim: int = 1, hold: int = 1
) -> np.ndarray:
    """The random training perturbation u: i.i.d. draws, each held for ``hold`` steps.

    Parameters
    ----------
    law : {"uniform", "gaussian"}
        ``uniform``: U(-amplitude, amplitude); ``gaussian``: N(0, amplitude^2).
    amplitude : float
        A, in state units per second (u enters the drift: ``dX = (f(X) + u) dt + ...``).
    n : int
        Number of steps.
    rng : numpy.random.Generator
        Source of the draws: ``ceil(n / hold)`` rows of ``n_dim`` values, in that order.
    n_dim : int
        State dimension.
    hold : int
        Steps each draw is held for (1: a new draw every step).

    Returns
    -------
    ndarray, shape (n, n_dim)
    """
    n_draw = -(-n // hold)
    if law == "uniform":
        v = rng.uniform(-amplitude, amplitude, (n_draw, n_dim))
    elif law == "gaussian":
        v = rng.normal(0.0, amplitude, (n_draw, n_dim))
    else:
        raise ValueError(f"perturbation law must be one of {PERTURBATION_LAWS}, got {law!r}")
    return np.repeat(v, hold, axis=0)[:n] if hold > 1 else v


@dataclass(frozen=True)
class NGRCTraining:
    """What the S-NGRC training and its one-step test gave (the saved part of a training).

    Attributes
    ----------
    ridge_alpha : float
        Ridge penalty chosen on the validation tail of Phase A.
    one_step_rmse, one_step_rmse_causal : float
        Phase B one-step prediction RMSE (state units) with the true noise feature, and with
        the noise feature set to 0 (what a causal predictor gets).
    validation_rmse, train_rmse : float
        One-step RMSE on the validation tail and on the fitting rows at ``ridge_alpha``.
    alpha_min, alpha_max : float
        Ends of the ridge grid searched; ``n_alphas`` its size.
    alpha_at_grid_bottom : bool
        The smallest alpha of the grid was chosen (exact model: no penalty needed).
    alphas_continued : int or None
        Values the grid was continued by below its configured bottom, because that bottom was
        the best (:class:`eegctl.model.NGRC`); ``alpha_min`` is then the continued bottom. None:
        not recorded (results of earlier versions).
    W_u, W_n : float
        Learned weights of the control u and of the noise feature; ``W_u_exact`` (= dt) and
        ``W_n_exact`` (= 1) are their values for an Euler-Maruyama plant.
    n_features : int
        Length of the feature vector; ``features`` their names in column order.
    train_steps, validate_steps : int
        Phase A and Phase B lengths (steps).
    """

    ridge_alpha: float
    one_step_rmse: float
    one_step_rmse_causal: float
    validation_rmse: float
    train_rmse: float
    alpha_min: float
    alpha_max: float
    n_alphas: int
    alpha_at_grid_bottom: bool
    W_u: float
    W_u_exact: float
    W_n: float
    W_n_exact: float
    n_features: int
    features: tuple[str, ...]
    train_steps: int
    validate_steps: int
    alphas_continued: int | None = None


@dataclass(frozen=True)
class TrainedNGRC:
    """A trained S-NGRC with its summary and the Phase A/B series.

    Attributes
    ----------
    model : NGRC
        The fitted one-step model.
    summary : NGRCTraining
        Its scores and weights.
    x : ndarray, shape (train_steps + validate_steps + 1,)
        The perturbed trajectory of the plant.
    u, noise : ndarray, shape (train_steps + validate_steps,)
        The perturbation and the noise increments ``g(X_i) dW_i`` of each step.
    pred, pred_causal : ndarray, shape (validate_steps,)
        Phase B one-step predictions of ``x[train_steps + 1:]`` with the true noise feature
        and with noise feature 0.
    """

    model: NGRC
    summary: NGRCTraining
    x: np.ndarray
    u: np.ndarray
    noise: np.ndarray
    pred: np.ndarray
    pred_causal: np.ndarray


def train_ngrc(
    system: PolynomialSDE,
    x0: float,
    dt: float,
    *,
    train_steps: int,
    validate_steps: int,
    law: str,
    amplitude: float,
    rng_u: np.random.Generator,
    rng_w: np.random.Generator,
    bound: float,
) -> TrainedNGRC:
    """Train S-NGRC on a perturbed trajectory of a one-dimensional plant (Phases A and B).

    Parameters
    ----------
    system : PolynomialSDE
        The plant (one state dimension), e.g. an identified channel model.
    x0 : float
        Start state (normalized units).
    dt : float
        Time step in seconds.
    train_steps, validate_steps : int
        Phase A (fitting, with its validation tail) and Phase B (one-step test) lengths.
    law, amplitude : str, float
        The perturbation (:func:`perturbation`).
    rng_u, rng_w : numpy.random.Generator
        Streams of the perturbation and of the Wiener increments.
    bound : float
        ``|x|`` beyond this counts as divergence.

    Raises
    ------
    ModelError
        The perturbed trajectory diverged.
    """
    T, V = train_steps, validate_steps
    u = perturbation(law, amplitude, T + V, rng_u)
    paths = euler_maruyama(system, np.array([x0]), dt, T + V, u=u, rng=rng_w, bound=bound)
    if paths.diverged_at[0] >= 0:
        raise ModelError(
            f"the identified SDE diverged at step {paths.diverged_at[0]} of the perturbed training trajectory "
            f"(|x| > {bound:g}), so no S-NGRC can be trained on it. Identify the channel with another estimator "
            "or window, or lower --perturbation-amplitude."
        )
    X, noise = paths.x[:, 0, :], paths.noise[:, 0, :]
    model = NGRC(noise_feature=True, constant=True).fit(X[: T + 1], u[: T + 1], noise[: T + 1])
    seg = slice(T - 1, T + V + 1)
    pred = model.predict(X[seg], u[seg], noise[seg])[:, 0]
    pred_c = model.predict(X[seg], u[seg], np.zeros_like(noise[seg]))[:, 0]
    truth = X[T + 1 :, 0]
    W_n = model.W_n_
    assert W_n is not None  # noise_feature=True
    summary = NGRCTraining(
        ridge_alpha=model.alpha_,
        one_step_rmse=float(np.sqrt(np.mean((pred - truth) ** 2))),
        one_step_rmse_causal=float(np.sqrt(np.mean((pred_c - truth) ** 2))),
        validation_rmse=model.val_rmse_, train_rmse=model.train_rmse_,
        alpha_min=float(model.alphas_.min()), alpha_max=float(model.alphas_.max()), n_alphas=int(model.alphas_.size),
        alpha_at_grid_bottom=bool(model.alpha_ == model.alphas_.min()),
        W_u=float(model.W_u_[0, 0]), W_u_exact=dt, W_n=float(W_n[0, 0]), W_n_exact=1.0,
        n_features=int(model.n_features_), features=tuple(model.feature_names(["x"])),
        train_steps=T, validate_steps=V, alphas_continued=int(model.n_alphas_continued_),
    )
    return TrainedNGRC(model=model, summary=summary, x=X[:, 0], u=u[:, 0], noise=noise[:, 0], pred=pred, pred_causal=pred_c)
