"""Benchmark: one channel (57,600 samples, OU-like at dt = 0.0625 s) identified by
eegctl's KramersMoyal vs scikit-learn LassoCV (defaults) on the same targets, and optionally
PyDaddy (GPL, benchmark only; run in a subprocess because its import silences warnings).
Second table: the double well f = x - x^3, g^2 = 0.5 + 0.2 x^2 (dt = 0.01, 1e5 samples per
path, independent paths): time per path and relative L2 error of f on the 5-95 % data range,
eegctl ``corrected`` vs PyDaddy on the same paths.

Run by hand: ``/work/venv/bin/python benchmarks/bench_identify.py``.
"""

import json
import subprocess
import sys
import time
import warnings

import numpy as np
from sklearn.linear_model import LassoCV

from eegctl.identify import KramersMoyal, monomials
from eegctl.simulate import PolynomialSDE, euler_maruyama

THETA, G2, DT, N, REPEATS = 5.89, 0.12, 0.0625, 57_600, 7


def series(seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    x0 = rng.normal(0, np.sqrt(G2 / (2 * THETA)), (64, 1))
    p = euler_maruyama(PolynomialSDE((0.0, -THETA), (G2,)), x0, DT, N // 64 - 1, rng=rng, substeps=16)
    return p.x[:, :, 0].T.reshape(-1)


def median_time(fn) -> tuple[float, object]:
    out, ts = None, []
    for _ in range(REPEATS):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts)), out


PYDADDY = r"""
import json, sys, time, numpy as np, pydaddy
x = np.load(sys.argv[1]); dt = float(sys.argv[2])
ts = []
for _ in range(3):
    t = time.perf_counter()
    ddsde = pydaddy.Characterize([x], t=dt, bins=50, show_summary=False)
    F = ddsde.fit("F", order=3, tune=True)
    ts.append(time.perf_counter() - t)
print(json.dumps({"time": float(np.median(ts)), "drift": str(F)}))
"""


PYDADDY_DW = r"""
import json, sys, time, numpy as np, pydaddy
xs = np.load(sys.argv[1]); dt = float(sys.argv[2])
out = []
for j in range(xs.shape[1]):
    t = time.perf_counter()
    ddsde = pydaddy.Characterize([xs[:, j]], t=dt, bins=50, show_summary=False)
    F = ddsde.fit("F", order=3, tune=True)
    out.append({"time": time.perf_counter() - t, "coef": np.asarray(F.coeffs, float).ravel().tolist()})
print(json.dumps(out))
"""
DW_DT, DW_N, DW_PATHS, DW_SEED = 0.01, 100_000, 8, 77


def double_well_paths() -> np.ndarray:
    """Independent paths (fine Euler step dt / 10, 1000 samples burn-in), shape (n, paths)."""
    system = PolynomialSDE((0.0, 1.0, 0.0, -1.0), (0.5, 0.0, 0.2))
    rng = np.random.default_rng(DW_SEED)
    x0 = rng.choice([-1.0, 1.0], (DW_PATHS, 1))
    p = euler_maruyama(system, x0, DW_DT, DW_N + 999, rng=rng, substeps=10)
    return p.x[1000:, :, 0]


def dw_error(x: np.ndarray, coef) -> float:
    lo, hi = np.quantile(x, [0.05, 0.95])
    grid = np.linspace(lo, hi, 400)
    f_true = grid - grid**3
    f = sum(c * grid**k for k, c in enumerate(coef))
    return float(np.linalg.norm(f - f_true) / np.linalg.norm(f_true))


def double_well_table() -> None:
    import tempfile

    xs = double_well_paths()
    ts, errs = [], []
    for j in range(xs.shape[1]):
        t, m = median_time(lambda j=j: KramersMoyal().fit(xs[:, j], DW_DT))
        ts.append(t)
        errs.append(dw_error(xs[:, j], m.drift_coef_))
    print(f"\ndouble well, {DW_PATHS} paths of {DW_N} samples (dt = {DW_DT} s, seed {DW_SEED})")
    print(f"{'method':40s} {'ms/path':>9s} {'median err':>11s} {'errors per path':s}")
    print(f"{'eegctl KramersMoyal corrected':40s} {np.median(ts) * 1e3:9.2f} {np.median(errs):11.3f} "
          f"{np.round(errs, 3).tolist()}")
    try:
        with tempfile.NamedTemporaryFile(suffix=".npy", delete=False) as fh:
            np.save(fh, xs)
        res = subprocess.run([sys.executable, "-c", PYDADDY_DW, fh.name, str(DW_DT)],
                             capture_output=True, text=True, timeout=1800)
        if res.returncode != 0:
            print("PyDaddy: not available or failed:", res.stderr.strip().splitlines()[-1:])
            return
        d = json.loads(res.stdout.strip().splitlines()[-1])
        pt = [r["time"] for r in d]
        pe = [dw_error(xs[:, j], r["coef"][:4]) for j, r in enumerate(d)]
        print(f"{'PyDaddy Characterize + fit F (order 3)':40s} {np.median(pt) * 1e3:9.2f} "
              f"{np.median(pe):11.3f} {np.round(pe, 3).tolist()}")
        print(f"eegctl is {np.median(pt) / np.median(ts):.0f}x faster; lower error on "
              f"{sum(a <= b for a, b in zip(errs, pe, strict=True))}/{DW_PATHS} paths")
    except Exception as exc:  # noqa: BLE001 - optional peer
        print(f"PyDaddy: not run ({exc})")


def main() -> None:
    x = series()
    rows = []
    for est in ("paper", "corrected"):
        t, m = median_time(lambda est=est: KramersMoyal(estimator=est).fit(x, DT))
        rows.append((f"eegctl KramersMoyal {est} (drift+diffusion)", t, m.drift_coef_[1]))
    phi = monomials(x[:-1], 3)
    y1 = np.diff(x) / DT
    y2 = np.diff(x) ** 2 / DT
    n_tr = int(0.8 * phi.shape[0])

    def sk():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            a = LassoCV(fit_intercept=False, cv=5).fit(phi[:n_tr], y1[:n_tr])
            LassoCV(fit_intercept=False, cv=5).fit(phi[:n_tr], y2[:n_tr])
        return a

    t_sk, a = median_time(sk)
    rows.append(("sklearn LassoCV defaults (drift+diffusion, naive)", t_sk, a.coef_[1]))
    print(f"one channel, {N} samples, dt = {DT} s, median of {REPEATS} runs; true slope {-THETA}")
    print(f"{'method':55s} {'ms':>9s} {'x sklearn':>10s} {'slope':>9s} {'rel.err':>8s}")
    for name, t, slope in rows:
        err = slope / -THETA - 1
        print(f"{name:55s} {t * 1e3:9.2f} {t / t_sk:10.3f} {slope:9.4f} {err:+8.4f}")
    try:
        import tempfile

        with tempfile.NamedTemporaryFile(suffix=".npy", delete=False) as fh:
            np.save(fh, x)
        res = subprocess.run(
            [sys.executable, "-c", PYDADDY, fh.name, str(DT)],
            capture_output=True, text=True, timeout=600,
        )
        if res.returncode != 0:
            print("PyDaddy: not available or failed:", res.stderr.strip().splitlines()[-1:])
        else:
            d = json.loads(res.stdout.strip().splitlines()[-1])
            print(f"{'PyDaddy Characterize + fit F (order 3, tune)':55s} {d['time'] * 1e3:9.2f} "
                  f"{d['time'] / t_sk:10.3f}   drift: {d['drift']}")
    except Exception as exc:  # noqa: BLE001 - optional peer
        print(f"PyDaddy: not run ({exc})")
    double_well_table()


if __name__ == "__main__":
    main()
