"""The split-cycle MAV in free flight with the wingbeat controller: the within-wingbeat model.

The body flies in 6 DOF with the wings' forces (and, with mass, their
inertial reaction) at each instant (:class:`flapjax.dynamics.vehicle.FlightDynamics`
on the preset's wing, its angles given as jets: :mod:`flapjax.kinematics.jet`).
The states behind the wing angles are integrated here, after the flight states:

* each wing's *wingbeat phase* ``s`` (cycles), ``ṡ = ω/2π``, and through it the
  reference phase ``u = u(s; ω, δ)`` of the split cycle
  (:meth:`~flapjax.kinematics.split_cycle.SplitCycleKinematics.reference_phase`, whose
  rate ``u̇`` jumps at the joins).  The state's own rate is smooth, so the fixed steps
  integrate it without the first-order error a jumping rate would leave; the jets of
  ``u`` and of the pitch flip (smooth in time,
  :func:`~flapjax.kinematics.split_cycle.feathering`) come from nested ``jax.jvp``
  (:func:`flapjax.kinematics.jet.time_jet`) with the blended parameters moving;
* the controller's command reaches the wing over the wingbeat: the model takes its
  controls as a function of time (``control_path``; the command path of
  :class:`flapjax.control.base.CosineHold`, ``p = p₋ + (p − p₋)(1 − cos πτ)/2``,
  ``τ = (t − t_k)/T₀``), and the jets of the wing's parameters ``(ω, δ, η)`` are those of
  that path (nested ``jax.jvp``), so stroke angle and rate stay continuous (a jump of the
  rate would be an impulse the body never feels);
* *ideal drive*: ``φ = A cos 2πu + η``;
* *motor drive* (``voltage`` given; ``inf``: unsaturated): per wing the crank
  ``(θ_l, θ̇_l)`` of :class:`flapjax.actuators.motor.MotorLinkage`
  (:mod:`~flapjax.vehicles.split_cycle_mav.drive`'s motor, gear and four-bar),
  whose inner loop tracks the reference crank ``θ_ref = θ_front + s 2π h(u)`` —
  the controller's commanded waveform through the linkage's inverse kinematics
  (``h``: :func:`~flapjax.vehicles.split_cycle_mav.drive.crank_phase_map`; motor ``LOOP_MOTOR``) —
  under the supply limit, with the wing's
  inertia and air moment acting back on it (:class:`~flapjax.actuators.motor.WingLoad`);
  the stroke is then ``φ = g(θ_l) + η`` (the bias turns the linkage's mount), and the
  pitch flips with the crank's own phase.  The motor does not feel the body's
  rotation (the body's rates are far below the crank's);
* *flexible wing* (``flexible=True``): the pitch is a passive hinge
  (:class:`flapjax.actuators.hinge.PassiveHinge`) about the rigid flip
  ``α(s)``, natural frequency ``PITCH_FREQUENCY_RATIO`` wingbeats and the damping
  ratio of :func:`~flapjax.vehicles.split_cycle_mav.flexible.pitch_spring`; the body
  and hinge accelerations are solved together.

The model is ``model(t, Y, u_path) -> Ẏ``, flown by :func:`flapjax.fly` under
:class:`~flapjax.vehicles.split_cycle_mav.manoeuvre.WingbeatPD`, sampled once per hover
wingbeat ``T₀`` (:mod:`~flapjax.vehicles.split_cycle_mav.closed_loop`).  The supply limit
``voltage_limit`` (V, ``inf``: unlimited) is an array leaf, so a study of limits is one
``vmap`` over it.
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from flapjax.actuators.hinge import PassiveHinge
from flapjax.actuators.motor import MotorLinkage, WingLoad
from flapjax.controls import ControlSpace
from flapjax.dynamics.vehicle import FlightDynamics
from flapjax.kinematics.jet import JET_SIZE, JetKinematics, path_jet, time_jet
from flapjax.kinematics.split_cycle import feathering
from flapjax.vehicle import as_array
from flapjax.vehicles.split_cycle_mav.drive import (
    crank_frame,
    crank_phase,
    crank_phase_map,
    drive,
    wing_load,
)
from flapjax.vehicles.split_cycle_mav.flexible import pitch_spring
from flapjax.vehicles.split_cycle_mav.manoeuvre import WingbeatPD
from flapjax.vehicles.split_cycle_mav.preset import WING_MASS

TWO_PI = 2.0 * np.pi
PITCH_FREQUENCY_RATIO = 3.0  # flexible wing: pitch natural frequency / hover wingbeat frequency
#: the free-flight drive's motor (overrides of drive.MOTOR): the harmonic crank reference
#: ``h(u)`` speeds and slows the crank within each half-stroke, and with the tethered
#: study's armature (1e-8 kg·m²) its inertia alone would ask 19 V at the peak; with
#: these the unlimited inner loop asks 10.3 V at most (mean 6.4 V) on the hover wingbeat
LOOP_MOTOR = dict(armature_inertia=2.0e-9, gear_inertia=1.0e-9)


def jet_vehicle(vehicle, flexible: bool = False):
    """``vehicle`` with its wing's angles taken from jets (and a passive pitch hinge if ``flexible``)."""
    n = JET_SIZE + (1 if flexible else 0)
    eye, zero = np.eye(n), np.zeros((n, n))
    names = tuple(f"{k}_{side}" for side in ("left", "right") for k in
                  (*JetKinematics.param_names, "pitch_rest")[:n])
    big = np.full((2 * n, 2), 1e9) * np.array([-1.0, 1.0])
    controls = ControlSpace(names=names, units=("rad",) * 2 * n, nominal=as_array(np.zeros(2 * n)),
                            ranges=as_array(big), limits=as_array(big),
                            A_left=as_array(np.hstack([eye, zero])), b_left=as_array(np.zeros(n)),
                            A_right=as_array(np.hstack([zero, eye])), b_right=as_array(np.zeros(n)))
    surface = eqx.tree_at(lambda s: s.kinematics, vehicle.surface, JetKinematics())
    actuators = ()
    if flexible:
        k, c = pitch_spring(vehicle, PITCH_FREQUENCY_RATIO)
        actuators = (PassiveHinge(stiffness=k, damping=c, surface=0, coordinate="pitch",
                                  params=(JET_SIZE, JET_SIZE + 1)),)
    return dataclasses.replace(vehicle, surfaces=(surface,), controls=controls, actuators=actuators)


class ClosedLoopModel(eqx.Module):
    """Flight states + wing phases (+ cranks): ``model(t, Y, u_path) -> Ẏ``, ``u_path(t)`` the
    controls as a function of time (:func:`flapjax.fly` passes it: ``control_path``)."""

    vehicle: eqx.Module  # the preset (its control map and kinematics)
    dyn: FlightDynamics  # the jet vehicle in free flight
    controller: WingbeatPD
    period: float  # T₀, s
    drive: MotorLinkage | None
    load: WingLoad | None
    front: float
    turn: float
    phase_map: tuple = (jnp.zeros((2, 1)), 0.0)  # crank phase map (drive.crank_phase_map)
    rtol: float | None = eqx.field(static=True, default=None)  # adaptive steps' tolerance (None: fixed)
    voltage_limit: jnp.ndarray = eqx.field(default_factory=lambda: jnp.asarray(jnp.inf))  # V
    control_path: ClassVar[bool] = True

    @property
    def state_names(self) -> tuple[str, ...]:
        names = self.dyn.state_names + ("phase_left", "phase_right")
        if self.motor:
            names += ("crank_left", "crank_rate_left", "crank_right", "crank_rate_right")
        return names

    @property
    def n_flight(self) -> int:
        return self.dyn.size

    @property
    def motor(self) -> bool:
        return self.drive is not None

    def _wing_params(self, u):
        p_l, p_r = self.vehicle.controls.wing_params(u)
        return (p_l, p_r)

    def _pitch(self, phase, params):
        """Rigid pitch ``(α, α̇, α̈)`` from the jets of a wingbeat phase and the parameters:
        the preset's flip (:func:`flapjax.kinematics.split_cycle.feathering`), smooth in time."""
        c = self.vehicle.kinematics.flip_sharpness
        return time_jet(lambda x, q: feathering(x, q, c), phase, params)

    def crank_reference(self, u, du, ddu):
        """``(θ_ref, θ̇_ref, θ̈_ref)``: the crank phase ``h(u)`` that makes the stroke ``A cos 2πu``."""
        k = self.turn * TWO_PI
        a, b = self.phase_map
        h, dh, ddh = time_jet(lambda x: crank_phase(x, a, b), (jnp.asarray(u, float), du, ddu))
        return self.front + k * h, k * dh, k * ddh

    def params_at(self, t, u_path, side):
        """Wing ``side``'s parameters at ``t`` and their first two time derivatives."""
        return path_jet(lambda tt: self._wing_params(u_path(tt))[side], t)

    def phases(self, t, Y, u_path, side):
        """Jets ``(s, ṡ, s̈)`` of wing ``side``'s wingbeat phase, ``(u, u̇, ü)`` of its reference
        phase (:meth:`~flapjax.kinematics.split_cycle.SplitCycleKinematics.reference_phase`
        with the blended parameters) and ``(p, ṗ, p̈)`` of those parameters."""
        pt, dpt, ddpt = self.params_at(t, u_path, side)
        s = (Y[self.n_flight + side], pt[1] / TWO_PI, dpt[1] / TWO_PI)
        u = time_jet(self.vehicle.kinematics.reference_phase, s, (pt, dpt, ddpt))
        return s, u, (pt, dpt, ddpt)

    def wing(self, t, Y, u_path, side):
        """``(jet (9,), pitch rest, ṡ, crank ż)`` of wing ``side`` (0 left, 1 right)."""
        phase, (u, du, ddu), params = self.phases(t, Y, u_path, side)
        (pt, dpt, ddpt) = params
        eta, deta, ddeta = pt[3], dpt[3], ddpt[3]
        if not self.motor:
            c, s = jnp.cos(TWO_PI * u), jnp.sin(TWO_PI * u)
            amp = pt[0]
            phi = amp * c + eta
            dphi = -TWO_PI * amp * s * du + deta
            ddphi = -(TWO_PI**2) * amp * c * du * du - TWO_PI * amp * s * ddu + ddeta
            a, da, dda = self._pitch(phase, params)
            jet = jnp.stack([phi, 0.0, a, dphi, 0.0, da, ddphi, 0.0, dda])
            return jet, a, phase[1], jnp.zeros(0)
        z = jax.lax.dynamic_slice(Y, (self.n_flight + 2 + 2 * side,), (2,))
        ref = self.crank_reference(u, du, ddu)
        dz = self.drive.field(t, z, lambda _: ref, self.load, self.voltage_limit)
        crank, rate, acc = z[0], z[1], dz[1]
        phi, dphi, ddphi = self.drive.linkage.stroke_rates(crank, rate, acc)
        # the crank turns at its own (continuous) rate: its phase is the flip's time phase
        k = self.turn / TWO_PI
        still = jnp.zeros_like(pt)
        a, da, dda = self._pitch((k * (crank - self.front), k * rate, k * acc),
                                 (pt.at[2].set(0.0), still, still))
        jet = jnp.stack([phi + eta, 0.0, a, dphi + deta, 0.0, da, ddphi + ddeta, 0.0, dda])
        return jet, a, phase[1], dz

    def voltage(self, t, Y, u_path, side):
        """Voltage (V) the inner loop applies to wing ``side`` (motor drive only)."""
        _, (u, du, ddu), _ = self.phases(t, Y, u_path, side)
        z = jax.lax.dynamic_slice(Y, (self.n_flight + 2 + 2 * side,), (2,))
        return self.drive.voltage(z[0], z[1], self.crank_reference(u, du, ddu), self.load,
                                  self.voltage_limit)

    def __call__(self, t, Y, u_path):
        wings = [self.wing(t, Y, u_path, side) for side in (0, 1)]
        flexible = bool(self.dyn.vehicle.actuators)
        params = [jnp.concatenate([w[0], w[1][None]]) if flexible else w[0] for w in wings]
        dy = self.dyn(jnp.zeros(()), Y[:self.n_flight], jnp.concatenate(params))
        return jnp.concatenate([dy, jnp.stack([wings[0][2], wings[1][2]]), wings[0][3], wings[1][3]])

    def initial_state(self):
        """Hover at the origin, level; phases 0 (forward extreme), cranks on their reference."""
        p = self._wing_params(self.controller.u_trim)
        flexible = bool(self.dyn.vehicle.actuators)
        still = jnp.zeros(6)
        starts = [((jnp.zeros(()), q[1] / TWO_PI, jnp.zeros(())), (q, still, still)) for q in p]
        z0 = None
        if flexible:
            z0 = jnp.concatenate([jnp.stack(self._pitch(*start)[:2]) for start in starts])
        y = self.dyn.hover_state(z0)
        extra = [jnp.zeros(2)]
        if self.motor:
            for phase, params in starts:
                u = time_jet(self.vehicle.kinematics.reference_phase, phase, params)
                ref = self.crank_reference(*u)
                extra.append(jnp.stack([ref[0], ref[1]]))
        return jnp.concatenate([y, *extra])


def closed_loop_model(vehicle, controller: WingbeatPD, *, motor: bool = False,
                      flexible: bool = False, wing_inertia: bool = True,
                      body_airflow: bool = True, rtol: float | None = None,
                      voltage_limit: float | None = None) -> ClosedLoopModel:
    """The within-wingbeat closed loop of ``vehicle`` (a split-cycle preset) under ``controller``."""
    omega0 = float(vehicle.controls.b_left[1])
    dyn = FlightDynamics(jet_vehicle(vehicle, flexible), bool(wing_inertia),
                         body_airflow=bool(body_airflow))
    act = load = None
    front = turn = 0.0
    phase_map = (jnp.zeros((2, 1)), 0.0)
    if motor:
        act = drive(**LOOP_MOTOR)
        load = wing_load(vehicle, WING_MASS)
        front, turn = crank_frame(act)
        coefficients, mean = crank_phase_map(act, float(vehicle.controls.b_left[0]))
        phase_map = (jnp.asarray(coefficients), mean)
    return ClosedLoopModel(vehicle=vehicle, dyn=dyn, controller=controller,
                           period=TWO_PI / omega0, drive=act, load=load, front=front, turn=turn,
                           phase_map=phase_map, rtol=None if rtol is None else float(rtol),
                           voltage_limit=jnp.asarray(np.inf if voltage_limit is None
                                                     else float(voltage_limit)))
