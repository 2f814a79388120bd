"""The RoboBee's flight controllers: the published cascade, and the LQR alternative.

:func:`cascaded_controller` is Ma et al.'s structure
(:class:`flapjax.control.cascaded.CascadedHover`: altitude PID → lift, lateral
PD → tilt, attitude PD with the high-pass-filtered Euler-angle rate →
torques, mapped onto ``(φ₀, φ_p, φ_r)`` through the inverse of the
effectiveness rows ``(Fz, Mx, My)`` at the trim).  The source gives no gains;
the defaults (:class:`~flapjax.control.cascaded.CascadedGains`: attitude
bandwidth 40 rad/s, lateral and altitude 10 rad/s, damping ratios 0.7 / 0.8,
filter rate 150 rad/s) were tuned on the preset's cycle-averaged model
linearised at its trim (16-sample trapezoid rule):
:func:`~flapjax.control.cascaded.tune_attitude_bandwidth` picks, over
10 … 150 rad/s, the attitude bandwidth minimising the spectral radius of the
loop sampled once per wingbeat, with the commands reaching the averaged wrench
after the stroke actuator's settling time ``1/(ζ ω_n)`` (4.4 ms;
:func:`settling_time`), which the averaged model lacks.  Spectral radius 0.979
at 40 rad/s; the sampled loop is unstable at 10 rad/s and from 45 rad/s on.
Without that delay the optimum would be 60 rad/s (0.947); the full model, whose
actuators do take that time to settle, already drifts off at 55 rad/s (9° of
tilt in 2 s) and holds best near 40 (3.4 mm, 3.7° in 2 s).  Pass
``linear_model`` to retune for another vehicle.

The LQR alternative is the generic :func:`flapjax.lqr_controller`.
"""

from __future__ import annotations

from flapjax.analysis.effectiveness import control_effectiveness
from flapjax.analysis.trim import hover_trim
from flapjax.control.cascaded import CascadedHover, cascaded_hover, tune_attitude_bandwidth


def cascaded_controller(vehicle, trim=None, *, effectiveness=None, gains=None,
                        linear_model=None, position_ref=(0.0, 0.0, 0.0)) -> CascadedHover:
    """The cascaded hover controller about ``trim`` (default: :func:`flapjax.hover_trim`).

    ``effectiveness`` (at the trim; computed if not given) sets the allocation;
    ``linear_model`` (:func:`flapjax.linearize` at the trim), if given, retunes
    the gains (module docstring), otherwise ``gains`` or the defaults are used.
    A controller for ``flapjax.simulate(vehicle, None, t1, controller=...)``.
    """
    trim = hover_trim(vehicle) if trim is None else trim
    if effectiveness is None:
        effectiveness = control_effectiveness(vehicle, trim.u, n_samples=trim.n_samples,
                                              method=trim.method)
    ctrl = cascaded_hover(vehicle, trim, effectiveness, gains=gains, position_ref=position_ref)
    if linear_model is not None:
        ctrl, _ = tune_attitude_bandwidth(ctrl, linear_model, delay=settling_time(vehicle))
    return ctrl


def settling_time(vehicle) -> float:
    """Slowest stroke-actuator settling time constant ``1/(ζ ω_n)`` (s)."""
    taus = [1.0 / (float(a.zeta) * float(a.omega_n)) for a in vehicle.actuators
            if hasattr(a, "omega_n")]
    return max(taus) if taus else 0.0
