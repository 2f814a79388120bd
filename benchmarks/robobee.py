"""Benchmark: RoboBee periodic steady state + effectiveness, and 1 s of closed-loop hover.

Each flapjax timing follows a warm-up call (compilation reported separately).
Baselines, measured in the same run on the *same* jitted JAX vector fields —
the straightforward way to drive a JAX model from SciPy:

* steady state: ``scipy.optimize.root`` (hybr) on the one-period flow map
  integrated by ``solve_ivp`` (RK45) on the jitted tethered wing-state field;
  effectiveness: central differences of that SciPy pipeline's cycle average
  (the wrench by the jitted tethered-wrench function at the same phases);
* closed loop: ``solve_ivp`` per control interval on the jitted free-flight
  field, the same cascaded controller (jitted) choosing the controls in a
  Python loop.

Usage: ``python benchmarks/robobee.py [--duration 1.0]``.
"""

from __future__ import annotations

import argparse
import functools
import os
import sys
import time

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import root

sys.path.insert(0, os.path.dirname(__file__))

from numpy_baseline import central_differences  # noqa: E402

import flapjax  # noqa: E402
from flapjax.analysis import steady_state
from flapjax.dynamics import coupled, flight_dynamics
from flapjax.vehicles import robobee

QUAD = dict(n_samples=16, method="trapezoid")
print = functools.partial(print, flush=True)  # each result as soon as it is measured


def timed(fn, repeat=3):
    best, out = np.inf, None
    for _ in range(repeat):
        t = time.perf_counter()
        out = jax.block_until_ready(fn())
        best = min(best, time.perf_counter() - t)
    return best, out


def scipy_average(bee, u, rates, wrench, rtol=1e-8):
    """SciPy steady state (root on the RK45 flow map) and the trapezoid cycle average."""
    period = float(bee.period(jnp.asarray(u)))
    f = lambda t, z: np.asarray(rates(bee, t, jnp.asarray(z), jnp.asarray(u)))

    def flow(z0, ts=None):
        return solve_ivp(f, (0.0, period), z0, rtol=rtol, atol=1e-12, t_eval=ts)

    z0 = np.asarray(steady_state.initial_guess(bee, jnp.asarray(u)))
    sol = root(lambda z: flow(z).y[:, -1] - z, z0, method="hybr")
    phase = np.arange(QUAD["n_samples"]) / QUAD["n_samples"]
    traj = flow(sol.x, phase * period)
    w = [np.asarray(wrench(bee, t, jnp.asarray(z), jnp.asarray(u)))
         for t, z in zip(traj.t, traj.y.T, strict=True)]
    return np.mean(w, axis=0), sol


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=1.0, help="closed-loop flight, s")
    args = ap.parse_args(argv)
    bee = flapjax.vehicle("robobee")
    trim = flapjax.hover_trim(bee, **QUAD)
    u = np.asarray(trim.u)

    t0 = time.perf_counter()
    flapjax.periodic_steady_state(bee, u)
    t_ss_first = time.perf_counter() - t0
    t_ss, _ = timed(lambda: flapjax.periodic_steady_state(bee, u).z0)
    t0 = time.perf_counter()
    eff = flapjax.control_effectiveness(bee, u, **QUAD)
    t_eff_first = time.perf_counter() - t0
    t_eff, eff = timed(lambda: flapjax.control_effectiveness(bee, u, **QUAD).matrix)

    print(f"periodic steady state, flapjax (Newton shooting, jacfwd): {t_ss * 1e3:8.1f} ms "
          f"(first call incl. compile {t_ss_first:.1f} s)")
    print(f"effectiveness 6 x 3, flapjax jacfwd through the steady state: {t_eff * 1e3:8.1f} ms "
          f"(first call {t_eff_first:.1f} s)")
    rates = eqx.filter_jit(coupled.tethered_rates)
    wrench = eqx.filter_jit(coupled.tethered_wrench)
    scipy_average(bee, u, rates, wrench)  # warm-up of the jitted fields
    t_sp_avg, (w_sp, _) = timed(lambda: scipy_average(bee, u, rates, wrench), repeat=1)
    w_fj = np.asarray(flapjax.averaged_wrench(bee, u, **QUAD))
    gap_avg = float(np.max(np.abs(w_sp - w_fj)) / np.max(np.abs(w_fj)))

    def scipy_effectiveness(h=1e-5):
        return central_differences(lambda x: scipy_average(bee, x, rates, wrench)[0], u,
                                   np.full(u.size, h))

    t_sp_eff, fd = timed(scipy_effectiveness, repeat=1)
    row = np.abs(fd).max(axis=1, keepdims=True) + 1e-30
    gap_eff = float(np.max(np.abs(np.asarray(eff) - fd) / row))

    ctrl = robobee.cascaded_controller(bee, trim)
    run = lambda: flapjax.simulate(bee, None, args.duration, controller=ctrl)
    t0 = time.perf_counter()
    tr = run()
    t_cl_first = time.perf_counter() - t0
    t_cl, tr = timed(run, repeat=2)

    dyn = flight_dynamics(bee)
    field = eqx.filter_jit(lambda d, t, y, uu: d(t, y, uu))
    law = eqx.filter_jit(lambda c, y, m: c(0.0, y, None, m)[:2])
    y = np.asarray(tr.y[0])
    np.asarray(field(dyn, 0.0, jnp.asarray(y), jnp.asarray(u)))  # warm-up
    law(ctrl, jnp.asarray(y), ctrl.init(0.0, jnp.asarray(y), None))

    def baseline():
        yk, mem, dt = y.copy(), ctrl.init(0.0, jnp.asarray(y), None), ctrl.dt
        n = int(round(args.duration / dt))
        for k in range(n):
            uk, mem = law(ctrl, jnp.asarray(yk), mem)
            uk = jnp.asarray(uk)
            sol = solve_ivp(lambda t, x, uk=uk: np.asarray(field(dyn, t, jnp.asarray(x), uk)),
                            (k * dt, (k + 1) * dt), yk, rtol=1e-7, atol=1e-9)
            yk = sol.y[:, -1]
        return yk

    t_sp_cl, y_sp = timed(baseline, repeat=1)
    gap = float(np.linalg.norm(y_sp[:3] - tr.final[:3]))

    print(f"robobee at its hover trim, {QUAD['n_samples']}-sample trapezoid average")
    print(f"cycle average, SciPy root + solve_ivp on the jitted field: {t_sp_avg * 1e3:8.1f} ms "
          f"(differs from flapjax by {gap_avg:.1e} of the largest component)")
    print(f"effectiveness by SciPy central differences: {t_sp_eff * 1e3:8.1f} ms; "
          f"max row-relative difference {gap_eff:.1e}")
    print(f"speed-up (effectiveness): {t_sp_eff / t_eff:.1f}x")
    print(f"{args.duration:g} s closed-loop hover, flapjax.simulate: {t_cl * 1e3:8.1f} ms "
          f"({tr.num_steps} steps; first call {t_cl_first:.1f} s)")
    print(f"same, SciPy solve_ivp per interval on the jitted field: {t_sp_cl * 1e3:8.1f} ms; "
          f"final positions differ by {gap * 1e3:.3g} mm")
    print(f"speed-up (closed loop): {t_sp_cl / t_cl:.1f}x")


if __name__ == "__main__":
    main()
