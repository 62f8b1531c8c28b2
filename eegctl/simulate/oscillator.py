"""Second-order Langevin model of one observed coordinate (the oscillator model class).

``dx = v dt,  dv = (F(x, v) + b u) dt + G(x, v) dW``: noise only in the velocity equation,
which is what makes the model identifiable from ``x`` alone (issue 13, item 5). ``F`` and
``G^2`` are polynomials in ``(x, v)`` over explicit monomial lists ``(px, pv)``.

Integration inside each output step ``dt`` uses ``substeps`` semi-implicit (symplectic)
Euler-Maruyama steps: ``v <- v + (F + b u) h + G dW``, then ``x <- x + v h``. The symplectic
update keeps a lightly damped oscillator on its orbit (explicit Euler spirals outwards and,
at ``omega h > 2``, diverges with a spurious Nyquist peak). The Wiener increment of every
output step is ``sqrt(dt) * noise[i]`` exactly, so the realized noise is known to a caller
that passes ``noise`` (S-NGRC noise feature, control); within a step the fine increments
are a Brownian bridge between those values, drawn from ``rng`` (in blocks of 64 steps, the
same numbers in the same order as step by step).

Speed: the loop over paths, steps and substeps is compiled by numba
(:mod:`eegctl.simulate.oscillator_kernel`, imported on first simulation only, cached on
disk), one call per chunk of 64 output steps; :func:`simulate_many` runs several models (e.g.
every channel of a recording, each with its own substeps and random stream) in one call.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

__all__ = ["OscillatorSDE", "monomials_2d", "eval_monomials", "simulate_many"]


def monomials_2d(max_degree: int) -> tuple[tuple[int, int], ...]:
    """All monomials ``x^px v^pv`` with ``px + pv <= max_degree``, by degree then by ``pv``.

    Degree 3 gives 10 terms: 1, x, v, x^2, x v, v^2, x^3, x^2 v, x v^2, v^3.
    """
    return tuple((d - j, j) for d in range(max_degree + 1) for j in range(d + 1))


def _term_name(term: tuple[int, int]) -> str:
    parts = [f"{s}^{p}" if p > 1 else s for s, p in zip(("x", "v"), term, strict=True) if p]
    return " ".join(parts) if parts else "1"


def eval_monomials(
    coef: np.ndarray, terms: tuple[tuple[int, int], ...], x: np.ndarray, v: np.ndarray
) -> np.ndarray:
    """``sum_k coef[..., k] x^px_k v^pv_k``.

    ``coef`` of shape (n_terms,) is shared; of shape (n_paths, n_terms) it gives each path
    (the LAST axis of ``x`` and ``v``) its own polynomial.
    """
    x = np.asarray(x, dtype=float)
    v = np.asarray(v, dtype=float)
    coef = np.asarray(coef, dtype=float)
    out = np.zeros(np.broadcast_shapes(x.shape, v.shape), dtype=float)
    top = max((max(t) for t in terms), default=0)
    xp = [np.ones_like(x), x]
    vp = [np.ones_like(v), v]
    for _ in range(2, top + 1):
        xp.append(xp[-1] * x)
        vp.append(vp[-1] * v)
    for k, (px, pv) in enumerate(terms):
        c = coef[..., k]
        if np.ndim(c) == 0 and c == 0.0:
            continue
        out += c * (xp[px] * vp[pv])
    return out


@dataclass(frozen=True)
class OscillatorSDE:
    """Second-order Langevin model of an observed x.

    ``dx = v dt,  dv = (F(x, v) + b*u) dt + G(x, v) dW`` (noise only in the velocity
    equation). ``F = sum_k force_coef[k] * x**px_k * v**pv_k`` over
    ``force_terms[k] = (px_k, pv_k)``; ``G^2`` likewise over ``diff2_terms`` (clipped at 0
    when evaluated for simulation).

    Attributes
    ----------
    force_coef : ndarray, shape (n_force,) or (n_paths, n_force)
        Coefficients of F [x-units / s^2]. A 2-D array gives each simulated path its own
        model (e.g. every channel of a recording in one vectorized run).
    force_terms : tuple of (int, int)
        Monomial exponents (px, pv) of F.
    diff2_coef : ndarray, shape (n_diff,) or (n_paths, n_diff)
        Coefficients of G^2 [x-units^2 / s^3].
    diff2_terms : tuple of (int, int)
        Monomial exponents of G^2.
    input_gain : float
        b: how the stimulator input u enters dv.

    Notes
    -----
    ``v`` is a coordinate of a delay/derivative embedding of the observed x, not a
    physiological quantity: F's coefficients in v are embedding coordinates.
    """

    force_coef: np.ndarray
    force_terms: tuple[tuple[int, int], ...]
    diff2_coef: np.ndarray
    diff2_terms: tuple[tuple[int, int], ...]
    input_gain: float = 1.0

    def __post_init__(self) -> None:
        for name, terms in (("force", self.force_terms), ("diff2", self.diff2_terms)):
            coef = np.array(getattr(self, f"{name}_coef"), dtype=float)
            terms = tuple((int(a), int(b)) for a, b in terms)
            if coef.ndim not in (1, 2) or coef.shape[-1] != len(terms):
                raise ValueError(
                    f"{name}_coef must have shape ({len(terms)},) or (n_paths, {len(terms)}) "
                    f"to match {name}_terms, got {coef.shape}"
                )
            if any(a < 0 or b < 0 for a, b in terms):
                raise ValueError(f"{name}_terms exponents must be >= 0, got {terms}")
            coef.setflags(write=False)
            object.__setattr__(self, f"{name}_coef", coef)
            object.__setattr__(self, f"{name}_terms", terms)

    @property
    def n_paths(self) -> int | None:
        """Number of per-path models, or None when one model is shared by all paths."""
        for c in (self.force_coef, self.diff2_coef):
            if c.ndim == 2:
                return int(c.shape[0])
        return None

    def force(self, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        """F(x, v), elementwise (paths on the last axis for per-path models)."""
        return eval_monomials(self.force_coef, self.force_terms, x, v)

    def diff2(self, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Unclipped G^2(x, v), elementwise (may be negative)."""
        return eval_monomials(self.diff2_coef, self.diff2_terms, x, v)

    def term_names(self) -> tuple[list[str], list[str]]:
        """Names of the force and diff2 monomials, e.g. ``["x", "v", "x^2 v"]``."""
        return [_term_name(t) for t in self.force_terms], [_term_name(t) for t in self.diff2_terms]

    def equations(self, precision: int = 4) -> tuple[str, str]:
        """``F(x, v) = ...`` and ``G^2(x, v) = ...`` with the non-zero terms."""
        out = []
        for label, coef, names in zip(
            ("F(x, v)", "G^2(x, v)"),
            (self.force_coef, self.diff2_coef),
            self.term_names(),
            strict=True,
        ):
            c = coef if coef.ndim == 1 else np.median(coef, axis=0)
            parts = [
                f"{ck:+.{precision}g}" + ("" if n == "1" else f" {n}")
                for ck, n in zip(c, names, strict=True)
                if ck != 0.0
            ]
            out.append(f"{label} = " + (" ".join(parts) if parts else "0"))
        return out[0], out[1]

    def linear_rates(self) -> tuple[np.ndarray, np.ndarray]:
        """Stiffness ``-dF/dx`` and damping ``-dF/dv`` at the origin (per path if 2-D)."""
        idx = {t: k for k, t in enumerate(self.force_terms)}
        zero = np.zeros(self.force_coef.shape[:-1])
        kx = -self.force_coef[..., idx[(1, 0)]] if (1, 0) in idx else zero
        cv = -self.force_coef[..., idx[(0, 1)]] if (0, 1) in idx else zero
        return np.asarray(kx, dtype=float), np.asarray(cv, dtype=float)

    def default_substeps(self, dt: float, max_phase: float = 0.2) -> int:
        """Substeps so that the linear rates (``sqrt|k| + |c|/2``: rotation and decay) move at
        most ``max_phase`` rad per substep (at least 4, at most 512)."""
        kx, cv = self.linear_rates()
        rate = float(np.max(np.sqrt(np.abs(kx)) + np.abs(cv) / 2, initial=0.0))
        return int(min(max(4, math.ceil(dt * rate / max_phase)), 512))

    def _degree(self) -> int:
        """Highest total degree among the non-zero terms of F and G^2 (at least 1)."""
        deg = 1
        for coef, terms in ((self.force_coef, self.force_terms), (self.diff2_coef, self.diff2_terms)):
            for k, (px, pv) in enumerate(terms):
                if np.any(coef[..., k] != 0.0):
                    deg = max(deg, px + pv)
        return deg

    def _coef_grid(self, degree: int, h: float, n_paths: int | None = None) -> np.ndarray:
        """``h^2 F`` and ``h^2 G^2`` as polynomials in ``(x, w = h v)``: coefficients over the
        rows of :func:`_monomial_rows` of ``degree``, shape (2, n_rows), or (2, n_rows, n_paths)
        for per-path models (or when ``n_paths`` asks for per-path columns)."""
        rows = _monomial_rows(degree)
        width = self.n_paths if self.n_paths is not None else n_paths
        grid = np.zeros((2, len(rows)) if width is None else (2, len(rows), width))
        for r, coef, terms in ((0, self.force_coef, self.force_terms), (1, self.diff2_coef, self.diff2_terms)):
            for k, t in enumerate(terms):
                if t in rows:
                    grid[r, rows[t]] += h ** (2 - t[1]) * coef[..., k]
        return grid

    def simulate(
        self,
        x0: float | np.ndarray,
        v0: float | np.ndarray,
        n_steps: int,
        dt: float,
        rng: int | np.random.Generator | None,
        *,
        n_paths: int = 1,
        substeps: int | None = None,
        u: np.ndarray | None = None,
        noise: np.ndarray | None = None,
        bound: float = 1e6,
        mean_x: bool = False,
    ) -> tuple[np.ndarray, np.ndarray]:
        """(x, v), each shape (n_steps + 1, n_paths), at step dt.

        Parameters
        ----------
        x0, v0 : float or ndarray of shape (n_paths,)
            Initial state.
        n_steps : int
            Output steps.
        dt : float
            Output step [s].
        rng : int or numpy.random.Generator or None
            Source of the noise draws (``noise`` when not given, and the Brownian bridge
            inside each step when ``substeps > 1``).
        n_paths : int
            Paths (taken from the per-path coefficients when those are 2-D).
        substeps : int, optional
            Semi-implicit Euler steps per ``dt``; default :meth:`default_substeps`.
        u : ndarray, shape (n_steps,) or (n_steps, n_paths), optional
            Input held constant over each output step; enters dv with gain ``input_gain``.
        noise : ndarray, shape (n_steps, n_paths) or (n_steps, substeps, n_paths), optional
            Standard normal draws per output step: the Wiener increment of step i is exactly
            ``sqrt(dt) * noise[i]``. With 3 axes, per substep: the increment of substep j of
            step i is ``sqrt(dt / substeps) * noise[i, j]`` (no bridge draws).
        bound : float
            A path leaving ``|x|, |v| <= bound`` (or becoming non-finite) is NaN from then on.
        mean_x : bool
            Return as ``x[i + 1]`` the mean of x at the ``substeps`` substep ends of step i
            (block averaging by the integrator) instead of x at the end of the step.
        """
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
        if self.n_paths is not None:
            n_paths = self.n_paths
        m = self.default_substeps(dt) if substeps is None else int(substeps)
        if m < 1:
            raise ValueError(f"substeps must be >= 1, got {substeps!r}")
        gen = np.random.default_rng(rng)
        if noise is None:
            noise = gen.standard_normal((n_steps, n_paths))
        noise = np.asarray(noise, dtype=float)
        if noise.shape not in ((n_steps, n_paths), (n_steps, m, n_paths)):
            raise ValueError(f"noise must have shape {(n_steps, n_paths)} or {(n_steps, m, n_paths)}, got {noise.shape}")
        push = None
        if u is not None:
            u = np.asarray(u, dtype=float)
            push = np.broadcast_to(u[:, None] if u.ndim == 1 else u, (n_steps, n_paths)) * (self.input_gain * (dt / m) ** 2)
        deg, h, sq = self._degree(), dt / m, math.sqrt(dt)

        def increments(i: int, k: int) -> np.ndarray:
            if noise.ndim == 3:
                return noise[i:i + k] * math.sqrt(h)
            total = noise[i:i + k] * sq
            return total[:, None, :] if m == 1 else _bridge(total, gen.standard_normal((k, m, n_paths)), h)

        return _integrate(self._coef_grid(deg, h), deg, _start(x0, n_paths), _start(v0, n_paths), n_steps, m,
                          increments, push, bound, mean_x, h=h)

    def drift_flow(self, dt: float, substeps: int | None = None) -> Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
        """The deterministic flow Phi_dt of ``dx = v dt, dv = F dt`` (G = 0, no input), set up once.

        Returns ``flow(x, v) -> (x, v)`` for arrays of states (n,): one output step of :meth:`simulate`
        with ``noise = 0`` (same scheme, substeps and bound; NaN for a state that leaves it), without
        its per-call set-up, for callers that step many single states (a control loop's observer).
        A model with one F for all states only (not per-path coefficients).
        """
        if self.n_paths is not None:
            raise ValueError("drift_flow needs a model with one F for all states, not per-path coefficients")
        m = self.default_substeps(dt) if substeps is None else int(substeps)
        if m < 1:
            raise ValueError(f"substeps must be >= 1, got {substeps!r}")
        from .oscillator_kernel import integrate_chunk

        drift = replace(self, diff2_coef=np.zeros_like(self.diff2_coef))
        deg, h = drift._degree(), dt / m
        grid = drift._coef_grid(deg, h)[..., None]
        px, pw = _row_powers(deg)

        def flow(x: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            n = x.size
            state = np.stack([np.asarray(x, dtype=float), h * np.asarray(v, dtype=float)])
            dead = ~np.isfinite(state).all(axis=0)
            state[:, dead] = 0.0
            died = np.where(dead, 1, 2).astype(np.int64)
            xs, ws = np.full((1, n), np.nan), np.full((1, n), np.nan)
            with np.errstate(over="ignore", invalid="ignore"):
                integrate_chunk(np.repeat(grid, n, axis=2), px, pw, state, np.zeros((1, m, n)), np.full(n, m, np.int64),
                                np.zeros((1, n)), np.full((2, n), [[1e6], [1e6 * h]]), False, died, 0, xs, ws)
            lost = died <= 1
            xs[0, lost], ws[0, lost] = np.nan, np.nan
            return xs[0], ws[0] / h

        return flow

    @staticmethod
    def _step_increments(
        total: np.ndarray, m: int, h: float, gen: np.random.Generator
    ) -> np.ndarray:
        """Fine Wiener increments (m, n_paths) of variance h that sum exactly to ``total``."""
        if m == 1:
            return total[None, :]
        return _bridge(total[None, :], gen.standard_normal((1, m, total.shape[0])), h)[0]


def simulate_many(
    models: Sequence[OscillatorSDE],
    x0: Sequence[float | np.ndarray],
    v0: Sequence[float | np.ndarray],
    n_steps: int,
    dt: float,
    rngs: Sequence[int | np.random.Generator | None],
    *,
    n_paths: int = 1,
    substeps: Sequence[int] | None = None,
    bound: float = 1e6,
    mean_x: bool = False,
) -> list[tuple[np.ndarray, np.ndarray]]:
    """:meth:`OscillatorSDE.simulate` of several models in one vectorized run: model k gets
    exactly its own ``models[k].simulate(x0[k], v0[k], n_steps, dt, rngs[k], n_paths=n_paths,
    substeps=substeps[k], mean_x=mean_x)`` (its draws come from ``rngs[k]`` in the same order),
    up to the rounding of a sum. Models with fewer substeps than the most sit out the
    remaining substeps of each step (their coefficients, increments and moves masked to 0).

    Returns
    -------
    list of (x, v), each of shape (n_steps + 1, n_paths of model k).
    """
    if not (dt > 0 and math.isfinite(dt)):
        raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
    ms = [md.default_substeps(dt) if substeps is None else int(substeps[k]) for k, md in enumerate(models)]
    if any(m < 1 for m in ms):
        raise ValueError(f"substeps must be >= 1, got {ms!r}")
    widths = [md.n_paths or n_paths for md in models]
    cuts = np.cumsum([0] + widths)
    gens = [np.random.default_rng(r) for r in rngs]
    noises = [g.standard_normal((n_steps, w)) for g, w in zip(gens, widths, strict=True)]
    deg = max(md._degree() for md in models)
    grid = np.concatenate([md._coef_grid(deg, dt / m, w) for md, m, w in zip(models, ms, widths, strict=True)], axis=2)
    m_paths = np.repeat(ms, widths)
    sq = math.sqrt(dt)

    def increments(i: int, k: int) -> np.ndarray:
        out = np.zeros((k, max(ms), int(cuts[-1])))
        for j, (g, m, nz) in enumerate(zip(gens, ms, noises, strict=True)):
            total = nz[i:i + k] * sq
            out[:, :m, cuts[j]:cuts[j + 1]] = (total[:, None, :] if m == 1 else
                                               _bridge(total, g.standard_normal((k, m, widths[j])), dt / m))
        return out

    xs, vs = _integrate(grid, deg, np.concatenate([_start(x, w) for x, w in zip(x0, widths, strict=True)]),
                        np.concatenate([_start(v, w) for v, w in zip(v0, widths, strict=True)]), n_steps, m_paths,
                        increments, None, bound, mean_x, h=dt / m_paths)
    return [(xs[:, cuts[j]:cuts[j + 1]], vs[:, cuts[j]:cuts[j + 1]]) for j in range(len(models))]


def _start(x0: float | np.ndarray, n_paths: int) -> np.ndarray:
    return np.broadcast_to(np.asarray(x0, dtype=float), (n_paths,)).copy()


def _bridge(total: np.ndarray, z: np.ndarray, h: float) -> np.ndarray:
    """Fine increments (k, m, n_paths) of variance h from standard normals ``z`` (k, m, n_paths),
    each step's m summing exactly to ``total`` (k, n_paths) (a Brownian bridge)."""
    z = z * math.sqrt(h)
    z -= z.mean(axis=1, keepdims=True)
    z += (total / z.shape[1])[:, None, :]
    return z


def _monomial_rows(degree: int) -> dict[tuple[int, int], int]:
    """Row of each monomial ``x^px v^pv`` (``px + pv <= degree``) in the integrator's monomial
    matrix: 1; then x^k, v^k in pairs (k = 1..degree); then, per power j of v, x^i v^j for
    i = 1..degree-j (so that every block is one product of earlier rows)."""
    rows = {(0, 0): 0}
    for k in range(1, degree + 1):
        rows[(k, 0)], rows[(0, k)] = 2 * k - 1, 2 * k
    for j in range(1, degree):
        for i in range(1, degree - j + 1):
            rows[(i, j)] = len(rows)
    return rows


def _row_powers(degree: int) -> tuple[np.ndarray, np.ndarray]:
    """Powers of x and of v (int64) of the rows of :func:`_monomial_rows`, in row order."""
    rows = sorted(_monomial_rows(degree).items(), key=lambda kv: kv[1])
    return np.array([t[0] for t, _ in rows], dtype=np.int64), np.array([t[1] for t, _ in rows], dtype=np.int64)


_CHUNK = 64  # output steps whose fine increments are drawn at once


def _integrate(grid: np.ndarray, degree: int, x: np.ndarray, v: np.ndarray, n_steps: int, m: int | np.ndarray,
               increments, push: np.ndarray | None, bound: float, mean_x: bool, *,
               h: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The semi-implicit Euler-Maruyama loop of :meth:`OscillatorSDE.simulate` (module
    docstring), on the state ``(x, w = h v)``: ``w <- w + h^2 (F + b u) + h G dW``, then
    ``x <- x + w``. ``grid``: the coefficients of ``h^2 F`` and ``h^2 G^2`` over the monomial
    rows of ``(x, w)`` (:meth:`OscillatorSDE._coef_grid`); ``m`` and ``h``: substeps and
    substep [s], per path or shared; ``increments(i, k)`` the fine Wiener increments
    (k, max m, n_paths) of steps i..i+k-1 (0 past a path's own m); ``push`` (n_steps, n_paths)
    the input's ``h^2 b u`` per substep. The loop itself is compiled
    (:func:`eegctl.simulate.oscillator_kernel.integrate_chunk`), one call per chunk of
    :data:`_CHUNK` output steps (the draws of one chunk at a time)."""
    from .oscillator_kernel import integrate_chunk

    n_paths = x.size
    px, pw = _row_powers(degree)
    rows = px.size
    def own(a: np.ndarray, dtype: type = float) -> np.ndarray:  # C-contiguous and writable: one compiled signature
        return np.require(a, dtype=dtype, requirements=["C", "W"])

    grid = own(np.broadcast_to(grid[..., None] if grid.ndim == 2 else grid, (2, rows, n_paths)))
    m_paths = own(np.broadcast_to(np.asarray(m, dtype=np.int64), (n_paths,)), np.int64)
    h_paths = np.broadcast_to(np.asarray(h, dtype=float), (n_paths,))
    limit = np.stack([np.full(n_paths, float(bound)), bound * h_paths])
    xs = np.full((n_steps + 1, n_paths), np.nan)
    ws = np.full((n_steps + 1, n_paths), np.nan)
    xs[0], ws[0] = x, v * h_paths
    state = np.stack([x, v * h_paths])
    dead = ~np.all(np.isfinite(state), axis=0)
    state[:, dead] = 0.0
    died = np.where(dead, 1, n_steps + 1).astype(np.int64)
    no_push = np.zeros((_CHUNK, n_paths))
    with np.errstate(over="ignore", invalid="ignore"):
        for i in range(0, n_steps if np.any(~dead) else 0, _CHUNK):
            k = min(_CHUNK, n_steps - i)
            pk = no_push[:k] if push is None else push[i:i + k]
            integrate_chunk(grid, px, pw, state, own(increments(i, k)), m_paths, own(pk), limit, mean_x, died, i,
                            xs[i + 1:i + 1 + k], ws[i + 1:i + 1 + k])
            if not np.any(died > i + k):  # every path has left
                break
    lost = np.arange(n_steps + 1)[:, None] >= died[None, :]
    xs[lost] = np.nan
    ws[lost] = np.nan
    return xs, ws / h_paths
