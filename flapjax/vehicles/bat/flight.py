"""The bat's articulated free flight: inverse dynamics, forward runs, Monte Carlo trajectories, CLI.

The 18-coordinate Lagrangian (:mod:`flapjax.dynamics.lagrangian`; the bat's model
from :func:`flapjax.dynamics.articulated.vehicle_lagrangian`): the trunk (6) and
each wing's bone cloud (6 each: a rigid displacement ``(d, φ)`` of the cloud
relative to the trunk, in B; the wings' own motion is the bones following the
segments).

:func:`inverse_dynamics`
    for a prescribed smooth body path ``path(t) -> (p_w, R_wb)`` (velocities and
    accelerations by ``jax.jvp``) and the wings' prescribed motion: the
    generalised forces the motion requires (``required``), the blade-element
    generalised forces of the segment loads by virtual work (``aerodynamic``),
    and their difference (``residual``): on the trunk's rows the force and moment
    the path lacks (zero for a path the bat can fly), on each wing's rows the
    force and moment (about O, B) the trunk must exert on that wing.
:func:`forward_run`
    one open-loop forward run (body free, wings prescribed; :func:`flapjax.fly`) from a state, saving
    ``n_save`` states; :func:`monte_carlo_runs` vmaps it over Monte Carlo draws
    (:func:`flapjax.vehicles.bat.studies.perturbed_vehicle`),
    :func:`monte_carlo_loop` runs the same jitted function draw by draw.
:func:`simulate_command`
    ``flapjax simulate bat``: level flight at the reference speed for
    ``--duration`` (default five wingbeats), table or ``--json``, ``--plot``.
"""

from __future__ import annotations

import time

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from flapjax import status as st
from flapjax.dynamics import articulated as ar
from flapjax.dynamics import lagrangian as lg
from flapjax.dynamics import rigid_body as rb
from flapjax.flight import fly
from flapjax.frames import vee
from flapjax.text import dumps as strict_dumps
from flapjax.text import table
from flapjax.vehicles.bat.loads import segment_loads
from flapjax.vehicles.bat.preset import flight_velocity

AXES = ("x", "y", "z")
FORCE_NAMES = (tuple(f"F_{a}_w" for a in AXES) + tuple(f"M_{a}_b" for a in AXES)
               + tuple(f"{w}.{c}_{a}_b" for w in ar.MEMBER_NAMES for c in ("F", "M") for a in AXES))
FORCE_UNITS = ("N",) * 3 + ("N·m",) * 3 + (("N",) * 3 + ("N·m",) * 3) * 2


class InverseDynamics(eqx.Module):
    """Generalised forces (n_t, 18) along a path; names and units in :data:`FORCE_NAMES`."""

    t: np.ndarray
    required: np.ndarray
    aerodynamic: np.ndarray
    names: tuple[str, ...] = eqx.field(static=True, default=FORCE_NAMES)
    units: tuple[str, ...] = eqx.field(static=True, default=FORCE_UNITS)

    @property
    def residual(self) -> np.ndarray:
        return self.required - self.aerodynamic

    def to_dict(self) -> dict:
        return {"t_s": np.asarray(self.t).tolist(), "units": dict(zip(self.names, self.units,
                                                                     strict=True)),
                **{k: {n: np.asarray(a)[:, i].tolist() for i, n in enumerate(self.names)}
                   for k, a in (("required", self.required), ("aerodynamic", self.aerodynamic),
                                ("residual", self.residual))}}


def _path_derivatives(path, t):
    """``(p, R, ṗ, ω_b, p̈, ω̇_b)`` of ``path(t) -> (p_w, R_wb)`` by nested ``jax.jvp``."""
    def rates(s):
        (p, R), (dp, dR) = jax.jvp(path, (s,), (jnp.ones_like(s),))
        return dp, vee(R.T @ dR)

    (p, R) = path(t)
    (dp, w), (ddp, dw) = jax.jvp(rates, (t,), (jnp.ones_like(t),))
    return p, R, dp, w, ddp, dw


def _inverse_at(vehicle, path, u, t):
    p, R, dp, w, ddp, dw = _path_derivatives(path, t)
    model = ar.vehicle_lagrangian(vehicle, u, frozen_at=t).centred(R)
    n = model.size
    q = jnp.zeros(n).at[0:3].set(p)
    qd = jnp.zeros(n).at[0:3].set(dp).at[3:6].set(w)
    qdd = jnp.zeros(n).at[0:3].set(ddp).at[3:6].set(dw)
    required = lg.inverse(model, q, qd, qdd, t)
    points, forces, moments = segment_loads(vehicle, t, u, R.T @ dp, w)
    aero = sum(model.load(q, t, lg.Load(k, points[k], forces[k], moments[k])) for k in range(2))
    return required, aero


_inverse_batch = eqx.filter_jit(lambda vehicle, path, u, ts: jax.vmap(
    lambda t: _inverse_at(vehicle, path, u, t))(ts))


def inverse_dynamics(vehicle, trajectory, times=None, u=None) -> InverseDynamics:
    """Generalised forces along ``trajectory``: a traceable ``path(t) -> (p_w (3,), R_wb (3, 3))``.

    ``times`` (s, default 32 samples of the first wingbeat), ``u`` the controls
    (default nominal).  See the module docstring for the three results.
    """
    if not callable(trajectory):
        raise ValueError("trajectory must be a traceable body path t -> (position_w (3,), "
                         f"R_wb (3, 3)), got {type(trajectory).__name__}")
    u = vehicle.check_controls(vehicle.controls.nominal if u is None else u)
    period = float(vehicle.period(u))
    ts = np.linspace(0.0, period, 32, endpoint=False) if times is None else np.asarray(times, float)
    if ts.ndim != 1 or ts.size == 0 or not np.all(np.isfinite(ts)):
        raise ValueError(f"times must be a non-empty 1-D array of finite times (s), got {ts!r}")
    p0, R0 = trajectory(jnp.asarray(ts[0]))
    for name, a, shape in (("position_w", p0, (3,)), ("R_wb", R0, (3, 3))):
        a = np.asarray(a, float)
        if a.shape != shape or not np.all(np.isfinite(a)):
            raise ValueError(f"trajectory({ts[0]:g}) must give a finite {name} of shape {shape}, "
                             f"got {a.tolist()}")
    required, aero = _inverse_batch(vehicle, trajectory, jnp.asarray(u), jnp.asarray(ts))
    return InverseDynamics(ts, np.asarray(required), np.asarray(aero))


def level_flight_state(vehicle, speed=None):
    """Rigid state of level flight at ``speed`` (m/s, default the vehicle's flight speed)."""
    v = flight_velocity(vehicle) if speed is None else jnp.stack([speed, 0.0 * speed, 0.0 * speed])
    return rb.rigid_state(velocity_b=v)


def forward_run(vehicle, y0, t1, u, n_save: int = 16, rtol=1e-7, atol=1e-9, max_steps=8192):
    """One open-loop forward run on ``[0, t1]`` (:func:`flapjax.fly`, one control interval):
    ``(times (n_save,), states (n_save, 13), Status)``."""
    f = fly(vehicle, None, y0, t1, u=u, control_dt=t1, saves=n_save, rtol=rtol, atol=atol,
            max_steps=max_steps, throw=False)
    return f.t[1:], f.y[1:], f.status


def _draw_run(vehicle, key, t1, u, n_save, uncertainty):
    from flapjax.vehicles.bat.studies import perturbed_vehicle

    v, speed = perturbed_vehicle(vehicle, key, **uncertainty)
    _, ys, status = forward_run(v, level_flight_state(v, speed), t1, u, n_save)
    return ys[-1], status, speed


_draws = eqx.filter_jit(lambda vehicle, keys, t1, u, n_save, unc: jax.vmap(
    lambda k: _draw_run(vehicle, k, t1, u, n_save, unc))(keys))
_draw = eqx.filter_jit(_draw_run)


def _mc_result(finals, status, speeds):
    return {"final_states": np.asarray(finals), "status": st.name(status),
            "flight_speed": np.asarray(speeds), "state_names": rb.RIGID_NAMES}


def monte_carlo_runs(vehicle, keys, n_beats: float = 5.0, u=None, n_save: int = 4, **uncertainty):
    """Forward runs of ``n_beats`` wingbeats, one per Monte Carlo draw of ``keys``, by ``jax.vmap``.

    ``uncertainty``: keyword arguments of :func:`~flapjax.vehicles.bat.studies.perturbed_vehicle`.
    Returns ``final_states (n, 13)``, per-draw ``status`` names, ``flight_speed (n,)``.
    """
    u = jnp.asarray(vehicle.controls.nominal if u is None else u, float)
    t1 = n_beats * float(vehicle.period(u))
    return _mc_result(*_draws(vehicle, keys, t1, u, n_save, uncertainty))


def monte_carlo_loop(vehicle, keys, n_beats: float = 5.0, u=None, n_save: int = 4, **uncertainty):
    """:func:`monte_carlo_runs` draw by draw: a Python loop over one jitted run (for timing)."""
    u = jnp.asarray(vehicle.controls.nominal if u is None else u, float)
    t1 = n_beats * float(vehicle.period(u))
    out = [_draw(vehicle, k, t1, u, n_save, uncertainty) for k in keys]
    return _mc_result(jnp.stack([f for f, _, _ in out]),
                      jax.tree.map(lambda *a: jnp.stack(a), *[s for _, s, _ in out]),
                      jnp.stack([v for _, _, v in out]))


def flight_summary(vehicle, traj) -> dict:
    """Distance flown, height change, speed and attitude changes of a forward run (SI, deg)."""
    p, euler = np.asarray(traj.position_w), np.degrees(np.asarray(traj.euler_zyx))
    speed = np.linalg.norm(np.asarray(traj.velocity_b), axis=1)
    d_euler = euler - euler[0]
    return {"duration_s": float(traj.t[-1] - traj.t[0]), "wingbeats": float(
                (traj.t[-1] - traj.t[0]) / vehicle.period(vehicle.controls.nominal)),
            "distance_x_m": float(p[-1, 0] - p[0, 0]), "height_change_m": float(p[-1, 2] - p[0, 2]),
            "lateral_m": float(p[-1, 1] - p[0, 1]), "final_speed_m_s": float(speed[-1]),
            "max_pitch_change_deg": float(np.abs(d_euler[:, 1]).max()),
            "max_roll_change_deg": float(np.abs(d_euler[:, 2]).max()),
            "solver_steps": int(traj.num_steps), "status": st.name(traj.status)}


def simulate_command(args, vehicle, save_figure) -> int:
    """``flapjax simulate bat``: level flight from the reference speed, open loop (module docstring)."""
    from flapjax.figures import trajectory_figure
    from flapjax.simulate import simulate

    for opt in ("controller", "step"):
        if getattr(args, opt, None) not in (None, "none"):
            raise ValueError(f"--{opt} {getattr(args, opt)}: the bat flies open loop (no controller, "
                             "no reference step)")
    period = float(vehicle.period(vehicle.controls.nominal))
    duration = 5 * period if getattr(args, "duration", None) is None else float(args.duration)
    if not (np.isfinite(duration) and 0 < duration <= 10):
        raise ValueError(f"--duration must lie in (0, 10] s, got {duration}")
    inertia = not getattr(args, "no_wing_inertia", False)
    start = time.perf_counter()
    traj = simulate(vehicle, level_flight_state(vehicle), duration, wing_inertia=inertia)
    wall = time.perf_counter() - start
    summary = flight_summary(vehicle, traj)
    model = "Lagrangian body + bone clouds" if inertia else "wings lumped in the body"
    if getattr(args, "plot", None) is not None:
        save_figure(trajectory_figure(traj, f"{vehicle.name}: level flight at "
                                            f"{float(vehicle.flight_speed):.2f} m/s, open loop "
                                            f"({model})", period=period,
                                      reference_velocity_w=np.asarray(flight_velocity(vehicle))),
                    args.plot)
    if getattr(args, "json", False):
        print(strict_dumps({"vehicle": vehicle.name, "model": model, "summary": summary,
                          **traj.to_dict()}))
        return 0
    print(f"{vehicle.name}: {duration:g} s ({summary['wingbeats']:.3g} wingbeats) of open-loop "
          f"flight from {float(vehicle.flight_speed):.2f} m/s, {model}; {summary['solver_steps']} "
          f"solver steps in {wall:.1f} s (compile included)")
    print(table(["quantity", "value", "unit"], [
        ("distance along x_w", summary["distance_x_m"], "m"),
        ("height change", summary["height_change_m"] * 1e3, "mm"),
        ("lateral drift", summary["lateral_m"] * 1e3, "mm"),
        ("final speed", summary["final_speed_m_s"], "m/s"),
        ("max pitch change", summary["max_pitch_change_deg"], "deg"),
        ("max roll change", summary["max_roll_change_deg"], "deg")]))
    if getattr(args, "plot", None) is not None:
        print(f"figure: {args.plot}")
    return 0
