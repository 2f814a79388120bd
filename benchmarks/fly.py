"""Benchmark: batched closed loops with ``flapjax.fly`` — one vmapped call against a Python loop.

    python benchmarks/fly.py [--flights 8] [--duration 0.2] [--bat-draws 4] [--no-bat]

* hawkmoth under the sampled LQR: ``--flights`` flights of ``--duration`` s from
  perturbed hover states, as one ``jax.vmap`` of :func:`flapjax.fly`, as a Python
  loop over the same jitted single flight, and as SciPy's ``solve_ivp`` (RK45,
  same tolerances) on the jitted vector field, control interval by control
  interval (the straightforward host loop), all in this run;
* the bat's Monte Carlo of free flights (five wingbeats of the articulated
  model per draw): :func:`flapjax.vehicles.bat.monte_carlo_runs` (one vmapped
  call) against :func:`~flapjax.vehicles.bat.monte_carlo_loop` (draw by draw).

Every timing follows a warm-up call; compile times are printed apart.
"""

from __future__ import annotations

import argparse
import time

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from scipy.integrate import solve_ivp
from timing import best_of, timed_first

import flapjax
from flapjax.simulate import as_model, trim_state_vector


def hawkmoth(args):
    moth = flapjax.vehicle("hawkmoth")
    trim = flapjax.hover_trim(moth)
    ctrl = flapjax.lqr_controller(moth, trim)
    y_trim = trim_state_vector(as_model(moth), trim.attitude_wb)
    rng = np.random.default_rng(0)
    offsets = np.zeros((args.flights, y_trim.shape[0]))
    offsets[:, :3] = rng.normal(0.0, 2e-3, (args.flights, 3))
    Y0 = jnp.asarray(np.asarray(y_trim) + offsets)
    d = args.duration
    one = eqx.filter_jit(lambda y: flapjax.fly(moth, ctrl, y, d).y[-1])
    many = eqx.filter_jit(jax.vmap(lambda y: flapjax.fly(moth, ctrl, y, d).y[-1]))
    t_many0, y_many = timed_first(lambda: many(Y0))
    t_one0, _ = timed_first(lambda: one(Y0[0]))
    loop = lambda: jnp.stack([one(y) for y in Y0])  # noqa: E731
    t_many = best_of(lambda: many(Y0), repeat=3)
    t_loop = best_of(loop, repeat=2)
    err = float(jnp.max(jnp.abs(y_many - loop())))

    dyn = as_model(moth)
    field = eqx.filter_jit(lambda t, y, u: dyn(t, y, u))
    law = eqx.filter_jit(lambda t, y: ctrl(t, y, None, None)[0])
    dt = float(moth.period(moth.controls.nominal))
    n = int(np.ceil(d / dt - 1e-9))
    np.asarray(field(0.0, Y0[0], ctrl.u_trim))
    np.asarray(law(0.0, Y0[0]))

    def scipy_flight(y):
        y = np.asarray(y)
        for k in range(n):
            u = law(k * dt, jnp.asarray(y))
            sol = solve_ivp(lambda t, x, u=u: np.asarray(field(t, jnp.asarray(x), u)),
                            (k * dt, min((k + 1) * dt, d)), y, rtol=1e-7, atol=1e-9)
            y = sol.y[:, -1]
        return y

    t0 = time.perf_counter()
    y_sp = np.stack([scipy_flight(y) for y in Y0[:2]])
    t_scipy = (time.perf_counter() - t0) / 2 * args.flights
    gap = float(np.max(np.abs(y_sp[:, :3] - np.asarray(y_many[:2, :3]))))
    print(f"hawkmoth, sampled LQR, {args.flights} flights of {d:g} s ({n} wingbeats each)")
    print(f"  compile: vmapped {t_many0:.1f} s, one flight {t_one0:.1f} s")
    print(f"  vmapped, one call     : {t_many * 1e3:9.1f} ms")
    print(f"  Python loop of flights: {t_loop * 1e3:9.1f} ms  (vmapped is {t_loop / t_many:.2f}x "
          f"faster; max |difference| {err:.1e})")
    print(f"  SciPy solve_ivp per interval on the jitted field (2 flights, scaled to "
          f"{args.flights}): {t_scipy * 1e3:9.1f} ms; ratio {t_scipy / t_many:.1f}x; final "
          f"positions differ by {gap * 1e3:.2g} mm")


def bat(args):
    from flapjax.vehicles import bat as b

    veh = flapjax.vehicle("bat")
    keys = jax.random.split(jax.random.PRNGKey(0), args.bat_draws)
    t_v0, r_v = timed_first(lambda: b.monte_carlo_runs(veh, keys)["final_states"])
    t_l0, _ = timed_first(lambda: b.monte_carlo_loop(veh, keys[:1])["final_states"])
    t_v = best_of(lambda: b.monte_carlo_runs(veh, keys)["final_states"], repeat=2)
    t_l = best_of(lambda: b.monte_carlo_loop(veh, keys)["final_states"], repeat=1)
    r_l = b.monte_carlo_loop(veh, keys)["final_states"]
    err = float(np.max(np.abs(np.asarray(r_v) - np.asarray(r_l))))
    print(f"bat, Monte Carlo of {args.bat_draws} articulated free flights (5 wingbeats each)")
    print(f"  compile: vmapped {t_v0:.1f} s, one draw {t_l0:.1f} s")
    print(f"  vmapped, one call : {t_v * 1e3:9.1f} ms")
    print(f"  Python loop       : {t_l * 1e3:9.1f} ms  (ratio {t_l / t_v:.2f}x; max |difference| "
          f"{err:.1e})")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flights", type=int, default=8)
    ap.add_argument("--duration", type=float, default=0.2)
    ap.add_argument("--bat-draws", type=int, default=4)
    ap.add_argument("--no-bat", action="store_true")
    args = ap.parse_args()
    hawkmoth(args)
    if not args.no_bat:
        bat(args)


if __name__ == "__main__":
    main()
