"""Speed of the Van der Pol validation, the closed loop and the NG-RC fit (run by hand).

    /work/venv/bin/python benchmarks/bench_validate.py [--repeats 3]

Targets (issue 4 item 10): whole validate suite (4 cases, 5 seeds, both models and modes,
report excluded) <= 60 s on 2 cores; closed-loop control step <= 5 us amortized and <= 1 us
per path-step vectorized; NG-RC fit with alpha selection (1000 x 38, >= 100 alphas) <= 50 ms.
References measured in the same run: scikit-learn RidgeCV (same grid, GCV), and optionally
reservoirpy NVAR + Ridge (one fixed ridge, no selection) on the same one-step task.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from eegctl.control import InverseController, run_closed_loop
from eegctl.model import NGRC, design_matrix
from eegctl.pipeline.validate import _run_tasks, load_case, run_setting
from eegctl.pipeline.validate_config import CASES
from eegctl.simulate import VanDerPol, euler_maruyama


def median_time(fn, repeats):
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def training_data(seed=0, n=1502, dt=0.02):
    system = VanDerPol(1.0, 2.0, 0.5)
    rng = np.random.default_rng(seed)
    u = rng.uniform(-5, 5, (n, 2))
    p = euler_maruyama(system, rng.uniform(-2, 2, 2), dt, n, u=u, rng=rng)
    return system, p.x[:, 0], u, p.noise[:, 0]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    rows = []

    # 1. the whole validate suite (report excluded)
    configs = [load_case(c) for c in CASES]
    t_suite = median_time(lambda: [run_setting(c, s) for c in configs for s in c.settings()], args.repeats)
    rows.append(("validate suite: 4 cases x 5 seeds, both models/modes", t_suite, "s", "<= 60 s"))
    tasks = [(c.name, i, c, s) for c in configs for i, s in enumerate(c.settings())]
    t_par = median_time(lambda: _run_tasks(tasks, 2, None), args.repeats)
    rows.append(("validate suite, 2 worker processes", t_par, "s", "<= 60 s"))

    # 2. NG-RC fit with alpha selection, 1000 training rows x 38 features, 141 alphas
    system, X, u, noise = training_data()
    Xtr, utr, ntr = X[:1002], u[:1002], noise[:1002]
    t_fit = median_time(lambda: NGRC().fit(Xtr, utr, ntr), 20 * args.repeats)
    m = NGRC().fit(Xtr, utr, ntr)
    rows.append((f"NGRC fit 1000 x {m.n_features_}, {m.alphas_.size} alphas (SVD path)", t_fit * 1e3, "ms", "<= 50 ms"))
    from sklearn.linear_model import RidgeCV

    A = design_matrix(Xtr, utr, ntr)
    Y = Xtr[2:] - Xtr[1:-1]
    t_sk = median_time(lambda: RidgeCV(alphas=m.alphas_, fit_intercept=False).fit(A, Y), 5 * args.repeats)
    rows.append(("reference: sklearn RidgeCV same grid (GCV)", t_sk * 1e3, "ms", ""))

    # 3. closed loop: one path, and vectorized paths
    ctrl = InverseController.from_models(m, gain=0.5, noise_mode="causal")
    n_steps = 2000
    for n_paths in (1, 100, 1000):
        rng = np.random.default_rng(1)
        dw = rng.standard_normal((n_steps, n_paths, 2)) * np.sqrt(0.02)
        xs = np.tile(X[1000], (n_paths, 1))
        xp = np.tile(X[999], (n_paths, 1))
        t = np.arange(n_steps + 1) * 0.02
        x_des = np.stack([2 * np.cos(t), 2 * np.sin(t)], axis=1)
        tl = median_time(
            lambda xs=xs, xp=xp, x_des=x_des, dw=dw: run_closed_loop(ctrl, system, xs, xp, x_des, 0.02, dw),
            args.repeats,
        )
        rows.append((f"closed loop, {n_paths} path(s): per step", tl / n_steps * 1e6, "us", "<= 5 us" if n_paths == 1 else ""))
        if n_paths > 1:
            rows.append((f"closed loop, {n_paths} paths: per path-step", tl / n_steps / n_paths * 1e6, "us", "<= 1 us"))
    t_em = median_time(lambda: euler_maruyama(system, X[1000], 0.02, n_steps, rng=0), args.repeats)
    rows.append(("reference: uncontrolled euler_maruyama, 1 path, per step", t_em / n_steps * 1e6, "us", ""))

    # 4. optional peer: reservoirpy NVAR + Ridge on the same one-step task
    try:
        from reservoirpy.nodes import NVAR, Ridge

        inp = np.concatenate([X[:-1], u[: X.shape[0] - 1], noise[: X.shape[0] - 1]], axis=1)
        tgt = X[1:] - X[:-1]

        def rpy_fit():
            model = NVAR(delay=2, order=3) >> Ridge(ridge=1e-10)
            model.fit(inp[:1001], tgt[:1001], warmup=2)
            return model

        t_rpy = median_time(rpy_fit, args.repeats)
        model = rpy_fit()
        pred = model.run(inp[1001:1501])
        rmse_rpy = float(np.sqrt(np.mean((pred[2:] - tgt[1003:1501]) ** 2)))
        err = m.one_step_errors(X[1000:1502], u[1000:1502], noise[1000:1502])
        rmse_ours = float(np.sqrt(np.mean(err**2)))
        rows.append(("peer: reservoirpy NVAR(2,3)+Ridge, one fixed ridge", t_rpy * 1e3, "ms", f"test RMSE {rmse_rpy:.2e}"))
        rows.append(("ours: NGRC fit incl. 141-alpha selection", t_fit * 1e3, "ms", f"test RMSE {rmse_ours:.2e}; {t_rpy / t_fit:.1f}x faster"))
    except ImportError:
        rows.append(("peer: reservoirpy not installed", float("nan"), "", "pip install reservoirpy"))

    w = max(len(r[0]) for r in rows)
    print(f"{'benchmark'.ljust(w)}  {'median':>10}  unit  target / note")
    for name, v, unit, note in rows:
        print(f"{name.ljust(w)}  {v:10.3f}  {unit:4s}  {note}")


if __name__ == "__main__":
    main()
