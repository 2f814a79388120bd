"""Benchmark: hawkmoth hover trim, linearisation, and a vmapped batch of trims.

flapjax (jitted, after a warm-up call so compile time is reported apart)
against straightforward SciPy baselines run in the same process at the same
discretisation (5 strips, 128-point Gauss rule per wingbeat):

* trim: ``scipy.optimize.root`` (MINPACK ``hybr``, finite-difference
  Jacobian) on (a) the NumPy implementation of the model in
  ``numpy_baseline.py`` and (b) flapjax's jitted residual;
* linearisation: central differences of the jitted averaged vector field
  (24 columns);
* batch: the SciPy loop (b) over ``--baseline-points`` masses, per trim,
  against one vmapped flapjax solve of ``--points`` masses (1.0–2.5 g).

    python benchmarks/trim.py [--points 1000] [--baseline-points 100]
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import scipy.optimize  # noqa: E402
from numpy_baseline import NumpyHawkmoth  # noqa: E402
from timing import best_of, timed_first  # noqa: E402

import flapjax  # noqa: E402
from flapjax.analysis.averaging import rule_for  # noqa: E402
from flapjax.analysis.linearize import averaged_vector_field  # noqa: E402
from flapjax.analysis.trim import make_problem, trim_batch, trim_residual  # noqa: E402


def scipy_trim(residual, x0, weight, length):
    scale = np.array([weight, weight, length * weight])
    sol = scipy.optimize.root(lambda x: residual(x) / scale, x0, method="hybr", tol=1e-13)
    return sol


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=1000)
    ap.add_argument("--baseline-points", type=int, default=100)
    args = ap.parse_args()

    v = flapjax.vehicle("hawkmoth")
    n = 128
    u0 = np.asarray(v.controls.nominal)
    problem = make_problem(v, None, v.controls.nominal, n_samples=n)
    idx = np.asarray(problem.input_index)
    rows = np.asarray(problem.equations)
    g_b = np.asarray(v.attitude_wb).T @ np.array([0.0, 0.0, -v.gravity])
    length = float(v.wing.tip_radius)

    # --- flapjax -------------------------------------------------------------------------
    t_compile, trim = timed_first(lambda: flapjax.hover_trim(v, n_samples=n).u)
    t_trim = best_of(lambda: flapjax.hover_trim(v, n_samples=n).u, repeat=20)
    r = flapjax.hover_trim(v, n_samples=n)
    t_lin_compile, _ = timed_first(lambda: flapjax.linearize(v, r).A)
    t_lin = best_of(lambda: flapjax.linearize(v, r).A)
    masses = jnp.linspace(1.0e-3, 2.5e-3, args.points)
    t_batch_compile, b = timed_first(lambda: trim_batch(v, masses).x)
    t_batch = best_of(lambda: trim_batch(v, masses).x, repeat=3)
    b = trim_batch(v, masses)
    n_ok = int(np.sum(np.asarray(b.converged)))

    # --- SciPy baselines -----------------------------------------------------------------
    phase, weight = rule_for(v, n)
    npm = NumpyHawkmoth(v, phase, weight)

    def numpy_residual(x, mass=float(v.mass)):
        u = u0.copy()
        u[idx] = x
        w = npm.averaged_wrench(u)
        return (w + np.concatenate([mass * g_b, np.zeros(3)]))[rows]

    res_jit = jax.jit(lambda x, m: trim_residual(problem, v.replace(mass=m), v.controls.nominal, x))

    def jit_residual(x, mass=float(v.mass)):
        return np.asarray(res_jit(jnp.asarray(x), jnp.asarray(mass)))[rows]

    x0 = u0[idx]
    w0 = float(v.weight)
    jit_residual(x0)
    sol_np = scipy_trim(numpy_residual, x0, w0, length)
    t_np = best_of(lambda: scipy_trim(numpy_residual, x0, w0, length).x)
    sol_jit = scipy_trim(jit_residual, x0, w0, length)
    t_sj = best_of(lambda: scipy_trim(jit_residual, x0, w0, length).x)
    agree = max(np.max(np.abs(sol_np.x - np.asarray(r.x))), np.max(np.abs(sol_jit.x - np.asarray(r.x))))

    f = jax.jit(lambda x, u: averaged_vector_field(v, x, u, n_samples=n))
    model = flapjax.linearize(v, r)
    xt, ut = jnp.asarray(model.x_trim), jnp.asarray(model.u_trim)
    f(xt, ut)

    def fd_linearise():
        cols = []
        for k, (base, h) in enumerate([(xt, 1e-6 * model.state_scale), (ut, 1e-6 * model.input_scale)]):
            for j in range(base.shape[0]):
                e = jnp.zeros(base.shape[0]).at[j].set(h[j])
                args_p = (xt + e, ut) if k == 0 else (xt, ut + e)
                args_m = (xt - e, ut) if k == 0 else (xt, ut - e)
                cols.append((np.asarray(f(*args_p)) - np.asarray(f(*args_m))) / (2 * h[j]))
        return np.stack(cols, axis=1)

    t_fd_lin = best_of(fd_linearise)

    ms = np.linspace(1.0e-3, 2.5e-3, args.baseline_points)

    def scipy_loop():
        out = []
        for m in ms:
            scale = m * v.gravity * np.array([1.0, 1.0, length])
            s = scipy.optimize.root(lambda z, m=m, scale=scale: jit_residual(z, m) / scale, x0,
                                    method="hybr", tol=1e-13)
            out.append(s.x)
        return np.asarray(out)

    t_loop = best_of(scipy_loop, repeat=1) / len(ms)

    dev = jax.devices()[0].platform
    print(f"hawkmoth hover trim ({problem.solver_name}, free {', '.join(problem.free)}; "
          f"{n} Gauss samples, {v.wing.n_strips} strips; device {dev})")
    print(f"  agreement flapjax vs SciPy trims: {agree:.2e} rad")
    print(f"  one trim     flapjax {t_trim * 1e3:8.2f} ms (compile {t_compile:.1f} s)   "
          f"SciPy+NumPy {t_np * 1e3:8.2f} ms  ratio {t_np / t_trim:6.1f}x   "
          f"SciPy+jit-residual {t_sj * 1e3:8.2f} ms  ratio {t_sj / t_trim:6.1f}x")
    print(f"  linearise    flapjax {t_lin * 1e3:8.2f} ms (compile {t_lin_compile:.1f} s)   "
          f"central differences of jitted field {t_fd_lin * 1e3:8.2f} ms  ratio {t_fd_lin / t_lin:6.1f}x")
    per = t_batch / args.points * 1e3
    print(f"  batch        flapjax {args.points} trims in {t_batch:.3f} s = {per:.3f} ms/trim "
          f"(compile {t_batch_compile:.1f} s, {n_ok}/{args.points} converged)   "
          f"SciPy loop {t_loop * 1e3:.2f} ms/trim  ratio {t_loop * args.points / t_batch:6.1f}x")
    print(f"  target one trim <= 50 ms: {'met' if t_trim <= 0.05 else 'NOT met'}")


if __name__ == "__main__":
    main()
