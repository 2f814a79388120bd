"""Benchmark: the samara's passive-stability map over (l_cp, Ω) by ``jax.vmap``.

``flapjax.vehicles.samara.stability_map`` (jitted and vmapped: per design the
6 × 6 reduced model and the 4 × 4 drag-dominated model built by ``jax.jacfwd``,
their eigenvalues, and the closed-form Routh–Hurwitz criterion) after a
warm-up call, so compile time is reported apart, against a straightforward
NumPy implementation of the same matrices and criterion measured in the same
run: batched ``numpy.linalg.eigvals`` on stacked matrices, and a Python loop of
``numpy.linalg.eigvals`` per design (timed on a subset, scaled to the grid).

    python benchmarks/samara.py [--grid 200] [--loop-points 2000]
"""

from __future__ import annotations

import argparse
import time

import jax
import numpy as np
from timing import best_of

from flapjax.vehicle import GRAVITY
from flapjax.vehicles import samara

I_CROSS = np.array([[0.0, 1.0], [-1.0, 0.0]])


def grid_points(base, xs, ys):
    """The designs of ``stability_map(base, "l_cp", xs, "Omega", ys)`` as flat NumPy arrays."""
    gx, gy = np.meshgrid(xs, ys, indexing="xy")
    p = {k: np.full(gx.size, float(v)) for k, v in base.items()}
    p["l_cp"], p["Omega"] = gx.ravel(), gy.ravel()
    k = np.abs(p["Omega"]) / abs(base["Omega"])  # b and c scale with |Ω| along the Ω axis
    p["b"], p["c"] = p["b"] * k, p["c"] * k
    return p


def numpy_matrices(p, gravity=GRAVITY):
    """Stacked ``A`` of the reduced model (n, 6, 6) and of its drag-dominated limit (n, 4, 4)."""
    n = p["m"].size
    ix, eye = I_CROSS, np.eye(2)
    s = lambda a: a[:, None, None]
    damp = -(s(p["I_z"] * p["Omega"]) * ix + s(p["c"]) * eye) / s(p["I_d"])  # on ξ̇
    couple = (s(p["l_cp"] * p["b"]) * ix - s(p["kappa"] * p["Omega"]) * eye) / s(p["I_d"])  # on ṗ
    mg = p["m"] * gravity
    full = np.zeros((n, 6, 6))
    full[:, 0:2, 2:4] = eye
    full[:, 2:4, 2:4] = damp
    full[:, 2:4, 4:6] = couple
    full[:, 4:6, 0:2] = s(mg / p["m"]) * ix
    full[:, 4:6, 4:6] = -s(p["b"] / p["m"]) * eye
    dd = np.zeros((n, 4, 4))
    dd[:, 0:2, 2:4] = eye
    dd[:, 2:4, 2:4] = damp
    dd[:, 2:4, 0:2] = couple @ (s(mg / p["b"]) * ix)  # ṗ = (mg/b) I× ξ
    return full, dd


def numpy_closed_form(p, gravity=GRAVITY):
    om2 = p["Omega"] ** 2
    mg = p["m"] * gravity
    h = (p["c"] ** 2 * p["l_cp"] + p["c"] * p["I_z"] * p["kappa"] * om2 / p["b"]
         - mg * p["I_d"] * p["kappa"] ** 2 * om2 / p["b"] ** 2)
    return (p["c"] / p["I_d"] > 0) & (h > 0)


def numpy_batched(p):
    full, dd = numpy_matrices(p)
    return (np.linalg.eigvals(full).real.max(axis=1), np.linalg.eigvals(dd).real.max(axis=1),
            numpy_closed_form(p))


def numpy_loop(p, idx):
    full, dd = numpy_matrices({k: v[idx] for k, v in p.items()})
    out = np.empty((len(idx), 2))
    for i in range(len(idx)):
        out[i, 0] = np.linalg.eigvals(full[i]).real.max()
        out[i, 1] = np.linalg.eigvals(dd[i]).real.max()
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--grid", type=int, default=200, help="points per axis")
    ap.add_argument("--loop-points", type=int, default=2000,
                    help="designs timed in the per-design NumPy loop (scaled to the grid)")
    args = ap.parse_args()
    if args.grid < 2 or args.loop_points < 1:
        raise SystemExit("--grid must be ≥ 2 and --loop-points ≥ 1")

    base = {k: float(v) for k, v in samara.flight_parameters().reduced().items()}
    xs = np.linspace(-0.02, 0.05, args.grid)
    ys = -np.linspace(10.0, 60.0, args.grid)
    n = xs.size * ys.size
    run = lambda: samara.stability_map(base, "l_cp", xs, "Omega", ys)["max_real"]

    print(f"jax {jax.__version__}, devices {jax.devices()}, float64")
    print(f"samara stability map over (l_cp, Omega): {args.grid} x {args.grid} = {n} designs")
    t0 = time.perf_counter()
    mp = samara.stability_map(base, "l_cp", xs, "Omega", ys)
    t_first = time.perf_counter() - t0
    t_fj = best_of(run)

    p = grid_points(base, xs, ys)
    t_np = best_of(lambda: numpy_batched(p), repeat=3)
    full_np, dd_np, closed_np = numpy_batched(p)
    k = min(args.loop_points, n)
    idx = np.random.default_rng(0).choice(n, size=k, replace=False)
    t_loop = best_of(lambda: numpy_loop(p, idx), repeat=2) * n / k
    loop = numpy_loop(p, idx)

    err = max(np.abs(mp["max_real"].ravel() - full_np).max(),
              np.abs(mp["max_real_drag_dominated"].ravel() - dd_np).max())
    err_loop = np.abs(loop - np.stack([full_np[idx], dd_np[idx]], 1)).max()
    same = np.array_equal(mp["closed_form"].ravel(), closed_np)
    print(f"NumPy agrees with flapjax: max |Δ max Re λ| = {err:.1e} 1/s (loop {err_loop:.1e}); "
          f"closed form identical: {same}")
    print(f"  flapjax compile + first call           {t_first * 1e3:10.1f} ms")
    print(f"  flapjax jitted vmap (public API)       {t_fj * 1e3:10.1f} ms")
    print(f"  NumPy batched eigvals                  {t_np * 1e3:10.1f} ms")
    print(f"  NumPy loop of eigvals (from {k} designs) {t_loop * 1e3:8.1f} ms")
    print(f"  ratio NumPy batched / flapjax          {t_np / t_fj:10.2f} x")
    print(f"  ratio NumPy loop / flapjax             {t_loop / t_fj:10.2f} x")


if __name__ == "__main__":
    main()
