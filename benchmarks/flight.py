"""Benchmark: 1 s of simulated hawkmoth flight (26 wingbeats) and one Floquet analysis.

Each timing follows a warm-up call (compilation reported separately).  The
baseline is SciPy's ``solve_ivp`` (RK45, same tolerances) on the *same*
vector field, called through its jitted JAX function once per evaluation —
the straightforward way to drive a JAX model from SciPy — measured in the
same run.  Usage: ``python benchmarks/flight.py [--wing-inertia/--no-wing-inertia]``.
"""

from __future__ import annotations

import argparse
import time

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from scipy.integrate import solve_ivp

import flapjax
from flapjax.dynamics import flight_dynamics
from flapjax.simulate import as_model, simulate, trim_state_vector


def timed(fn, repeat=3):
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-wing-inertia", action="store_true")
    ap.add_argument("--rtol", type=float, default=1e-7)
    ap.add_argument("--atol", type=float, default=1e-9)
    args = ap.parse_args(argv)
    wi = not args.no_wing_inertia
    moth = flapjax.vehicle("hawkmoth")
    trim = flapjax.hover_trim(moth)
    y0 = trim_state_vector(as_model(moth), trim.attitude_wb)
    u = jnp.asarray(trim.u)

    def run():
        return simulate(moth, y0, 1.0, u=u, wing_inertia=wi, rtol=args.rtol, atol=args.atol)

    t = time.perf_counter()
    tr = run()
    t_first = time.perf_counter() - t
    t_sim, tr = timed(run)

    dyn = flight_dynamics(moth, wing_inertia=wi)
    field = eqx.filter_jit(lambda d, t, y, u: d(t, y, u))
    np.asarray(field(dyn, 0.0, y0, u))  # warm-up

    def baseline():
        return solve_ivp(lambda t, y: np.asarray(field(dyn, t, jnp.asarray(y), u)), (0.0, 1.0),
                         np.asarray(y0), method="RK45", rtol=args.rtol, atol=args.atol)

    t_scipy, sol = timed(baseline, repeat=1)
    gap = np.linalg.norm(sol.y[:3, -1] - tr.final[:3])

    t = time.perf_counter()
    flapjax.periodic_orbit(moth, trim.u, free=trim.free, attitude_wb=trim.attitude_wb,
                           wing_inertia=wi)
    t_orbit_first = time.perf_counter() - t
    t_orbit, orbit = timed(lambda: flapjax.periodic_orbit(
        moth, trim.u, free=trim.free, attitude_wb=trim.attitude_wb, wing_inertia=wi), repeat=2)

    print(f"hawkmoth, wing inertia {'on' if wi else 'off'}, rtol {args.rtol:g}, atol {args.atol:g}")
    print(f"1 s of flight (26 wingbeats), flapjax.simulate: {t_sim * 1e3:8.1f} ms "
          f"({tr.num_steps} steps; first call incl. compile {t_first:.1f} s)")
    print(f"same, scipy solve_ivp RK45 on the jitted field: {t_scipy * 1e3:8.1f} ms "
          f"({sol.nfev} field evaluations); final positions differ by {gap * 1e3:.3g} mm")
    print(f"speed-up over the SciPy baseline: {t_scipy / t_sim:.1f}x")
    print(f"one Floquet analysis (shooting + monodromy, 256 steps/period): {t_orbit:.2f} s "
          f"({orbit.iterations} Newton iterations; first call incl. compile {t_orbit_first:.1f} s)")


if __name__ == "__main__":
    main()
