"""Benchmark: the split-cycle MAV's 6 × 6 effectiveness matrix and averaged wrench.

flapjax's jitted path (after a warm-up call, so compile time is reported apart)
against a straightforward vectorised NumPy implementation of the same
blade-element model (split-cycle stroke, tanh pitch flip, ``dickinson1999``
with flat-plate symmetry and lift closure, Kramer force, quarter-chord centre
of pressure, body at rest) with central differences, in the same run, on the
same quadrature (Gauss on each half-stroke, mapped to the moving joins).

    python benchmarks/split_cycle.py [--samples 96] [--strips 8] [--loop-duration 20]
        [--loop-case motor|simple] [--no-loop] [--only-loop] [--batch-duration 1] [--only-batch]

The closed-loop part times the 20 s manoeuvre on the within-wingbeat model
(fixed-step Tsit5, ``lax.scan`` over wingbeats, jitted; after a warm-up run
that compiles it) against SciPy's ``solve_ivp`` (RK45, rtol 1e-8, atol 1e-10)
integrating the same jitted vector field wingbeat by wingbeat, with the same
controller and wingbeat-mean measurement, in the same run, and prints the
tracking measures of both.  The saturation study's four supply limits then fly as one
``vmap``-ped run and as a Python loop of single runs (``--batch-duration`` s each).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))

import jax  # noqa: E402
from numpy_baseline import central_differences  # noqa: E402
from timing import best_of  # noqa: E402

import flapjax  # noqa: E402
from flapjax.analysis.averaging import rule_for  # noqa: E402

DEG = np.pi / 180


def dickinson(alpha):
    """``dickinson1999`` with the flat-plate extension and the p = 12 lift closure."""
    fit_l = lambda a: 0.225 + 1.58 * np.sin((2.13 * a / DEG - 7.20) * DEG)
    fit_d = lambda a: 1.92 - 1.55 * np.cos((2.04 * a / DEG - 9.82) * DEG)
    mag = np.abs(alpha)
    obtuse = mag > np.pi / 2
    a = np.where(obtuse, np.pi - mag, mag)
    x = a / (np.pi / 2)
    f_l = fit_l(a) - fit_l(0.0) * (1 - x) ** 12 - fit_l(np.pi / 2) * x**12
    return np.sign(alpha) * np.where(obtuse, -f_l, f_l), fit_d(a)


class NumpySplitCycle:
    """The blade-element split-cycle wing pair on a (samples × strips) grid."""

    def __init__(self, v, ref_phase, ref_weight):
        w = v.wing
        self.r, self.c, self.dr = (np.asarray(x) for x in (w.r, w.chord, w.width))
        self.rho, self.h = float(v.aero.rho), np.asarray(v.hinge_b)
        self.u, self.w = np.asarray(ref_phase), np.asarray(ref_weight)
        self.a_l, self.b_l = np.asarray(v.controls.A_left), np.asarray(v.controls.b_left)
        self.a_r, self.b_r = np.asarray(v.controls.A_right), np.asarray(v.controls.b_right)
        self.sharp = float(v.kinematics.flip_sharpness)

    def wing(self, p):
        amp, omega, delta, eta, _, alpha0 = p
        first, second = omega - delta, omega * (omega - delta) / (omega - 2 * delta)
        du_dt = np.where(self.u < 0.5, first, second) / (2 * np.pi)
        weight = self.w * omega / (2 * np.pi) / du_dt
        x = 2 * np.pi * self.u
        dphi = -amp * 2 * np.pi * np.sin(x) * du_dt
        phi = amp * np.cos(x) + eta
        k, c = (np.pi / 2 - alpha0) / np.tanh(self.sharp), self.sharp
        th = np.tanh(c * np.sin(x))
        alpha, dalpha = k * th, k * (1 - th**2) * c * np.cos(x) * 2 * np.pi * du_dt
        beta = -alpha - np.pi / 2
        cb, sb = np.cos(beta), np.sin(beta)
        u_c, u_n = (dphi * cb)[:, None] * self.r, (dphi * sb)[:, None] * self.r
        speed = np.hypot(u_c, u_n)
        c_l, c_d = dickinson(np.arctan2(-u_n, u_c))
        q = 0.5 * self.rho * self.c * self.dr * speed
        f_c = q * (-c_l * u_n - c_d * u_c)
        f_n = q * (c_l * u_c - c_d * u_n) + np.pi / 2 * self.rho * dalpha[:, None] * speed \
            * self.c**2 * self.dr
        f_g = np.stack([f_c.sum(1), 0 * speed[:, 0], f_n.sum(1)], 1)
        m_g = np.stack([(self.r * f_n).sum(1), 0 * speed[:, 0], -(self.r * f_c).sum(1)], 1)
        cp, sp = np.cos(phi), np.sin(phi)
        rot = np.zeros((len(phi), 3, 3))  # R_sg = Rz(-φ) Ry(β)
        rot[:, 0] = np.stack([cp * cb, sp, cp * sb], 1)
        rot[:, 1] = np.stack([-sp * cb, cp, -sp * sb], 1)
        rot[:, 2] = np.stack([-sb, 0 * sb, cb], 1)
        f_s = weight @ np.einsum("nij,nj->ni", rot, f_g)
        m_s = weight @ np.einsum("nij,nj->ni", rot, m_g)
        return np.concatenate([f_s, np.cross(self.h, f_s) + m_s])

    def averaged_wrench(self, u):
        mirror = np.array([1, -1, 1, -1, 1, -1.0])
        return self.wing(self.a_l @ u + self.b_l) + mirror * self.wing(self.a_r @ u + self.b_r)

    def effectiveness(self, u, h):
        return central_differences(self.averaged_wrench, u, h)


def scipy_fly(model, duration):
    """The manoeuvre with ``solve_ivp`` on the jitted field, wingbeat by wingbeat (unsaturated)."""
    import jax.numpy as jnp
    from scipy.integrate import solve_ivp

    from flapjax.control.base import Blend
    from flapjax.vehicles.split_cycle_mav import closed_loop as cl

    field = jax.jit(lambda t, x, a: model(t, x, a))
    ctrl = jax.jit(lambda t, x: model.controller(t, x, cl.MANOEUVRE, None)[0])
    mean = jax.jit(cl.wingbeat_mean)
    T = model.period
    n = int(np.ceil(duration / T - 1e-9))
    y = np.asarray(model.initial_state())
    meas, t_meas = y[:13], 0.0
    u_prev = np.asarray(model.controller.u_trim)
    states, times, n_eval = [], [], 0
    for k in range(n):
        u = ctrl(t_meas, jnp.asarray(meas))  # the mean's time: half a wingbeat back
        args = Blend(jnp.asarray(u_prev), u, jnp.asarray(k * T), jnp.asarray(T))
        ts = np.linspace(k * T, (k + 1) * T, cl.SAVES + 1)
        sol = solve_ivp(lambda t, x, a=args: np.asarray(field(t, jnp.asarray(x), a)),
                        (ts[0], ts[-1]), y, method="RK45", t_eval=ts[1:], rtol=1e-8, atol=1e-10)
        n_eval += sol.nfev
        states.append(meas)
        times.append(t_meas)
        meas, t_meas = np.asarray(mean(jnp.asarray(y), jnp.asarray(sol.y.T))), (k + 0.5) * T
        y, u_prev = sol.y[:, -1], np.asarray(u)
    run = {"t": np.arange(n) * T, "t_state": np.asarray(times)[None], "state": np.asarray(states)[None],
           "voltages": [None], "volts": np.zeros((1, n, cl.SAVES, 2)), "clipped": np.zeros((1, n)),
           "status": ["successful"], "t_fail": np.array([np.inf])}
    return run, n_eval


def closed_loop(args):
    from flapjax.vehicles.split_cycle_mav import closed_loop as cl

    model = cl.model_for(args.loop_case)
    d = args.loop_duration
    t0 = time.perf_counter()
    cl.fly(model, cl.CHUNK * model.period)  # compiles the chunk every later run reuses
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    run = cl.fly(model, d)
    t_fj = time.perf_counter() - t0
    print(f"flapjax: first chunk {first:.2f} s, jitted run {t_fj:.2f} s", flush=True)
    t0 = time.perf_counter()
    run_sp, n_eval = scipy_fly(model, d)
    t_sp = time.perf_counter() - t0
    m_fj, m_sp = cl.measures(run), cl.measures(run_sp)
    beats = len(run["t"])
    print()
    print(f"closed-loop manoeuvre, case {args.loop_case}, {d:g} s = {beats} wingbeats "
          f"(unsaturated), {cl.STEPS} Tsit5 steps/beat")
    print(f"  flapjax first chunk (compiles) {first:9.2f} s")
    print(f"  flapjax jitted run             {t_fj:9.2f} s")
    print(f"  SciPy solve_ivp (RK45)         {t_sp:9.2f} s   ({n_eval} field calls)")
    print(f"  ratio SciPy / flapjax          {t_sp / t_fj:9.1f} x")
    for name, m in (("flapjax", m_fj), ("SciPy", m_sp)):
        print(f"  {name:8s} rms error {m['rms_error_m'] * 1e3:8.3f} mm, "
              f"max {m['max_error_m'] * 1e3:8.3f} mm, "
              f"max attitude error {np.degrees(m['max_attitude_error_rad']):6.3f} deg")


def saturation_batch(args):
    """The saturation study's limits as one vmapped run against a Python loop of single runs."""
    from flapjax.vehicles.split_cycle_mav import closed_loop as cl

    model = cl.model_for("motor")
    d, limits = args.batch_duration, (5.0, 7.0, 12.0, None)
    y0 = cl.periodic_start(model)
    t0 = time.perf_counter()
    cl.fly(model, d, limits, y0=y0)  # compiles the batched chunk
    first_batch = time.perf_counter() - t0
    t0 = time.perf_counter()
    batched = cl.fly(model, d, limits, y0=y0)
    t_batch = time.perf_counter() - t0
    t0 = time.perf_counter()
    cl.fly(model, d, limits[:1], y0=y0)  # compiles the single-limit chunk
    first_single = time.perf_counter() - t0
    t0 = time.perf_counter()
    singles = [cl.fly(model, d, (v,), y0=y0) for v in limits]
    t_loop = time.perf_counter() - t0
    diff = max(float(np.max(np.abs(batched["state"][k] - r["state"][0])))
               for k, r in enumerate(singles))
    print()
    print(f"saturation study, motor case, {len(limits)} supply limits, {d:g} s each "
          f"({len(batched['t'])} wingbeats)")
    print(f"  compile: batched {first_batch:.2f} s, single {first_single:.2f} s")
    print(f"  one vmapped run                {t_batch:9.2f} s")
    print(f"  Python loop of single runs     {t_loop:9.2f} s")
    print(f"  ratio loop / vmapped           {t_loop / t_batch:9.2f} x")
    print(f"  max |state difference|         {diff:9.1e}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=96)
    ap.add_argument("--strips", type=int, default=8)
    ap.add_argument("--loop-duration", type=float, default=20.0)
    ap.add_argument("--loop-case", choices=("simple", "motor"), default="motor")
    ap.add_argument("--no-loop", action="store_true")
    ap.add_argument("--only-loop", action="store_true")
    ap.add_argument("--batch-duration", type=float, default=1.0)
    ap.add_argument("--only-batch", action="store_true")
    args = ap.parse_args()
    if args.only_loop or args.only_batch:
        print(f"jax {jax.__version__}, devices {jax.devices()}, float64")
        return saturation_batch(args) if args.only_batch else closed_loop(args)
    v = flapjax.vehicle("split_cycle_mav", model="blade_element", n_strips=args.strips)
    w0 = float(v.controls.b_left[1])
    u = np.array([0.1, -0.15, 0.05, -0.05, 0.2, -0.1]) * np.array([w0, w0, 1, w0, w0, 1])
    phase, weight = rule_for(v, args.samples)
    base = NumpySplitCycle(v, phase, weight)
    w_np, w_fj = base.averaged_wrench(u), np.asarray(flapjax.averaged_wrench(v, u, args.samples))
    print(f"jax {jax.__version__}, devices {jax.devices()}, float64")
    print(f"split_cycle_mav (blade element), {args.samples} samples/beat (Gauss per half-stroke), "
          f"{v.wing.n_strips} strips/wing, off-hover controls")
    print(f"NumPy baseline agrees with flapjax to "
          f"{np.abs(w_np - w_fj).max() / np.abs(w_fj).max():.1e} (relative)")
    h = np.array([1e-5 * w0, 1e-5 * w0, 1e-6] * 2)
    t0 = time.perf_counter()
    eff = flapjax.control_effectiveness(v, u, args.samples).matrix
    first = time.perf_counter() - t0
    t_fj = best_of(lambda: flapjax.control_effectiveness(v, u, args.samples).matrix, 7, 20)
    t_np = best_of(lambda: base.effectiveness(u, h), 3)
    t_fj_w = best_of(lambda: flapjax.averaged_wrench(v, u, args.samples), 7, 50)
    t_np_w = best_of(lambda: base.averaged_wrench(u), 5, 5)
    err = np.abs(base.effectiveness(u, h) - eff).max() / np.abs(eff).max()
    print()
    print("6 x 6 effectiveness matrix")
    print(f"  flapjax compile+first call     {first * 1e3:9.1f} ms")
    print(f"  flapjax jitted (jvp per param) {t_fj * 1e3:9.3f} ms")
    print(f"  NumPy central differences      {t_np * 1e3:9.3f} ms")
    print(f"  ratio NumPy / flapjax          {t_np / t_fj:9.1f} x")
    print(f"  max |B_fd - B_jvp| / max|B|    {err:9.1e}")
    print("averaged wrench")
    print(f"  flapjax jitted                 {t_fj_w * 1e3:9.3f} ms")
    print(f"  NumPy                          {t_np_w * 1e3:9.3f} ms")
    print(f"  ratio NumPy / flapjax          {t_np_w / t_fj_w:9.1f} x")
    if not args.no_loop:
        closed_loop(args)
        saturation_batch(args)


if __name__ == "__main__":
    main()
