"""Controller tuning by gradient through the full within-wingbeat flight (``flapjax.fly`` + optax).

    python benchmarks/tuning.py [--vehicle robobee|hawkmoth] [--iterations 10] [--duration 0.2]
                                 [--learning-rate 0.03]

The cost is a disturbance rejection: the flight starts 2 mm off the hover point
(x and z) and the cost is the mean squared position error over ``--duration``
seconds of the full model (wing states integrated, wing inertia on), plus a small
penalty on the control effort about the trim.  The gradient of that cost with
respect to the gains comes from reverse mode through every solver step of every
wingbeat (``eqx.filter_grad`` through :func:`flapjax.fly`).

* ``robobee``: the published cascade's eight gains (bandwidths, damping ratios,
  integral gain, filter rate), tuned in log space (so they stay positive)
  from the defaults of :class:`flapjax.control.cascaded.CascadedGains`.
* ``hawkmoth``: the sampled LQR's 12 × 12 gain matrix from its Riccati value.

Prints the cost at each Adam iteration, the compile time of the gradient and
the time per gradient, against a central-difference gradient of the same cost
(2 n flights, same jitted function) measured in the same run.
"""

from __future__ import annotations

import argparse
import time

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optax

import flapjax
from flapjax.simulate import as_model, trim_state_vector


def problem(name: str, quick: dict):
    """``(vehicle, controller, params, rebuild(params) -> controller, y0)``."""
    veh = flapjax.vehicle(name)
    trim = flapjax.hover_trim(veh, **quick)
    if name == "hawkmoth":
        y0 = trim_state_vector(as_model(veh), trim.attitude_wb)
        ctrl = flapjax.lqr_controller(veh, trim)
        return veh, ctrl, ctrl.K, lambda k: eqx.tree_at(lambda c: c.K, ctrl, k), y0
    y0 = flapjax.initial_state(veh, trim.u)
    ctrl = flapjax.vehicles.robobee.cascaded_controller(veh, trim)
    base = jax.tree.map(lambda g: jnp.asarray(g, dtype=float), ctrl.gains)
    leaves, tree = jax.tree.flatten(base)
    scale = jnp.stack(leaves)

    def rebuild(log_ratio):
        gains = jax.tree.unflatten(tree, list(scale * jnp.exp(log_ratio)))
        return eqx.tree_at(lambda c: c.gains, ctrl, gains)

    return veh, ctrl, jnp.zeros(scale.shape), rebuild, y0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicle", choices=("robobee", "hawkmoth"), default="robobee")
    ap.add_argument("--iterations", type=int, default=10)
    ap.add_argument("--duration", type=float, default=0.2)
    ap.add_argument("--learning-rate", type=float, default=0.03)
    args = ap.parse_args()
    quick = dict(n_samples=16, method="trapezoid") if args.vehicle == "robobee" else {}
    veh, ctrl, params, rebuild, y0 = problem(args.vehicle, quick)
    y0 = y0.at[0].add(2e-3).at[2].add(2e-3)
    u_ref = ctrl.u_trim
    u_scale = jnp.asarray(np.diff(np.asarray(veh.controls.limits), axis=1)[:, 0])

    @eqx.filter_jit
    def cost(p):
        f = flapjax.fly(veh, rebuild(p), y0, args.duration, rtol=1e-9, atol=1e-11)
        err = jnp.mean(jnp.sum(f.y[:, :3] ** 2, axis=1)) / 1e-6  # mm²
        effort = jnp.mean(jnp.sum(((f.u - u_ref) / u_scale) ** 2, axis=1))
        return err + 1e-2 * effort

    grad = eqx.filter_jit(eqx.filter_value_and_grad(cost))
    t0 = time.perf_counter()
    c0, g0 = jax.block_until_ready(grad(params))
    t_compile = time.perf_counter() - t0
    t0 = time.perf_counter()
    jax.block_until_ready(grad(params))
    t_grad = time.perf_counter() - t0
    jax.block_until_ready(cost(params))
    t0 = time.perf_counter()
    jax.block_until_ready(cost(params))
    t_cost = time.perf_counter() - t0
    n = int(np.size(params))
    print(f"{veh.name}: {n} gains, {args.duration:g} s of full-model flight per cost")
    print(f"gradient (reverse mode through fly): first call {t_compile:.1f} s, then "
          f"{t_grad * 1e3:.0f} ms; one cost {t_cost * 1e3:.0f} ms")
    print(f"central differences would take 2 × {n} costs = {2 * n * t_cost * 1e3:.0f} ms "
          f"({2 * n * t_cost / t_grad:.1f}x the gradient)")
    opt = optax.adam(args.learning_rate if args.vehicle == "robobee" else 1e-3)
    state = opt.init(params)
    history = [float(c0)]
    for _ in range(args.iterations):
        _, g = grad(params)
        updates, state = opt.update(g, state)
        params = optax.apply_updates(params, updates)
        history.append(float(cost(params)))
    print("cost (mean squared position error, mm², + effort) by Adam iteration:")
    print("  " + "  ".join(f"{c:.4g}" for c in history))
    print(f"fell from {history[0]:.4g} to {history[-1]:.4g} ({history[-1] / history[0]:.2f} of the "
          f"start) in {args.iterations} iterations")
    if args.vehicle == "robobee":
        tuned = rebuild(params).gains
        for name in ("attitude_bandwidth", "lateral_bandwidth", "altitude_bandwidth",
                     "attitude_damping", "filter_rate"):
            print(f"  {name}: {float(getattr(ctrl.gains, name)):.4g} → "
                  f"{float(getattr(tuned, name)):.4g}")


if __name__ == "__main__":
    main()
