"""The published NDI/INDI law flying the blade-element spinning samara.

The law (:class:`~flapjax.vehicles.samara.controller.NDIController`) is designed on,
and reads the state of, the publication's full model (lumped coefficients,
:mod:`flapjax.vehicles.samara.dynamics`).  :class:`OnSpinning` gives it the
blade-element vehicle's state in that layout
(:func:`~flapjax.vehicles.samara.spinning.full_state`) and turns its two tip
thrusts into the vehicle's controls
(:func:`~flapjax.vehicles.samara.spinning.thrust_controls`); the design model is
the same blade's lumped model (:func:`~flapjax.vehicles.samara.dynamics.flight_parameters`
with the component inertia, as :func:`~flapjax.vehicles.samara.closed_loop.simulate_doc`).
:func:`blade_element_step` is the lumped :func:`~flapjax.vehicles.samara.closed_loop.lateral_step`
on the blade-element vehicle: hover at ``altitude``, the horizontal set point stepping at
``t_step``, thrusts held over each control period, two classical RK4 steps per period.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from flapjax.control.base import AbstractController
from flapjax.dynamics import rigid_body as rb
from flapjax.dynamics.stepping import ClassicalRK4
from flapjax.dynamics.vehicle import FlightDynamics
from flapjax.simulate import simulate
from flapjax.vehicles.samara import spinning
from flapjax.vehicles.samara.controller import NDIController, NDIGains
from flapjax.vehicles.samara.dynamics import StepReference, flight_parameters
from flapjax.vehicles.samara.preset import spinning_inertia
from flapjax.vehicles.samara.preset import vehicle as samara_vehicle


class OnSpinning(AbstractController):
    """A law of the full model's layout flying the spinning vehicle (module docstring)."""

    law: NDIController

    def init(self, t0, y0, reference):
        return self.law.init(t0, spinning.full_state(y0[:rb.RIGID_SIZE]), reference)

    def __call__(self, t, y, reference, memory):
        thrusts, memory, info = self.law(t, spinning.full_state(y[:rb.RIGID_SIZE]), reference,
                                         memory)
        return spinning.thrust_controls(thrusts), memory, {**info, "thrusts": thrusts}


def blade_element_step(vehicle=None, gains: NDIGains | None = None, *, altitude=1.0,
                       step=(0.2, 0.0), t_step=1.0, t_final=4.0, design_strips: int = 20):
    """The lateral step on the blade-element spinning vehicle; a run dict like
    :func:`~flapjax.vehicles.samara.closed_loop.lateral_step`'s (states in the full model's
    layout, for :func:`~flapjax.vehicles.samara.closed_loop.step_metrics`)."""
    v = spinning.spinning_vehicle() if vehicle is None else vehicle
    gains = NDIGains() if gains is None else gains
    prm = flight_parameters(samara_vehicle(design_strips), J=spinning_inertia().diagonal())
    hover = spinning.spinning_hover(v)
    dyn = FlightDynamics(v)
    u0 = jnp.asarray([hover.thrust, 0.0])
    y0 = dyn.with_steady_aero(0.0, spinning.hover_state(hover.omega_z, (0.0, 0.0, altitude)), u0)
    n = int(round(t_final / gains.dt))
    t = np.arange(n) * gains.dt
    ref = StepReference(float(altitude), jnp.asarray(step, dtype=float), float(t_step))
    tr = simulate(dyn, y0, n * gains.dt, controller=OnSpinning(NDIController(prm, gains)),
                  reference=ref, control_dt=gains.dt, saves_per_interval=1,
                  solver=ClassicalRK4(), steps=2, chunk_time=min(1.0, n * gains.dt), throw=False)
    m = min(len(tr.y) - 1, len(np.asarray(tr.info["force"])))  # a failed run stops early
    ys = np.asarray(tr.y[:m])
    full = np.stack([np.asarray(spinning.full_state(jnp.asarray(y[:rb.RIGID_SIZE]))) for y in ys])
    t = t[:m]
    refs = np.zeros((m, 3))
    refs[:, 2] = altitude
    refs[t >= t_step, 0:2] = step
    return {"t": t, "y": full, "thrusts": np.asarray(tr.info["thrusts"])[:m],
            "force": np.asarray(tr.info["force"])[:m],
            "saturated": np.asarray(tr.info["saturated"])[:m], "reference": refs,
            "t_step": float(t_step), "hover": hover, "status": tr.status,
            "t_end": float(np.asarray(tr.t)[-1])}


__all__ = ["OnSpinning", "blade_element_step"]
