"""The RoboBee wing's forced response across drive frequency: a Bode sweep by ``vmap``.

At each drive frequency ``f`` (Hz) the tethered wing states settle on their
periodic steady state (:mod:`flapjax.analysis.steady_state`, solved for every
frequency at once under ``jax.vmap``).  Reported per frequency, for the left
wing: the first-harmonic amplitude (rad) and phase (rad, relative to the
command ``sin 2πft``) of the stroke and of the passive pitch, the pitch's peak
``max |ψ|`` (rad), and the shooting residual.  The stroke follows the
actuator's linear filter exactly, so its amplitude is ``|H(f)| A``; the pitch
is driven by the stroke's air load and inertia through the hinge.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from flapjax.analysis import dispatch, steady_state
from flapjax.dynamics import coupled
from flapjax.figures import pyplot, styled
from flapjax.vehicles.robobee.preset import PARAM_NAMES

N_PHASE = 64


def with_drive_frequency(vehicle, frequency):
    """``vehicle`` driven (and averaged) at ``frequency`` (Hz; may be traced)."""
    idx = [PARAM_NAMES.index("frequency"), PARAM_NAMES.index("drive_frequency")]
    c = vehicle.controls
    return eqx.tree_at(lambda v: (v.controls.b_left, v.controls.b_right), vehicle,
                       (c.b_left.at[jnp.asarray(idx)].set(frequency),
                        c.b_right.at[jnp.asarray(idx)].set(frequency)))


def _harmonic(x):
    """First-harmonic amplitude and phase of samples ``x`` (N,) on a uniform phase grid."""
    k = jnp.exp(-2j * jnp.pi * jnp.arange(x.shape[0]) / x.shape[0])
    c = 2.0 * jnp.sum(x * k) / x.shape[0]
    return jnp.abs(c), jnp.angle(c * 1j)  # phase of sin: x = a sin(2πs + φ)


def _responses(vehicle, u, freqs):
    """The module docstring's quantities at each of ``freqs`` (Hz), one vmap."""
    phase = np.arange(N_PHASE) / N_PHASE
    names = coupled.state_names(vehicle)
    stroke, pitch = names.index("wing_stroke_angle_left"), names.index("wing_pitch_angle_left")

    def one(f):
        v = with_drive_frequency(vehicle, f)
        ss = steady_state.solve_steady_state(v, u)
        zs = steady_state.states_at(v, ss.z0, u, phase)
        a_s, p_s = _harmonic(zs[:, stroke])
        a_p, p_p = _harmonic(zs[:, pitch])
        return dict(stroke_amplitude=a_s, stroke_phase=p_s, pitch_amplitude=a_p,
                    pitch_phase=p_p, pitch_peak=jnp.max(jnp.abs(zs[:, pitch])),
                    residual=ss.scaled_residual)

    return jax.vmap(one)(freqs)


def forced_response(vehicle, frequencies, u=None):
    """Dict of arrays over ``frequencies`` (Hz): ``stroke_amplitude``, ``stroke_phase``,
    ``pitch_amplitude``, ``pitch_phase``, ``pitch_peak`` (rad) and ``residual`` (module docstring).

    One compiled sweep per vehicle structure and number of frequencies
    (:func:`flapjax.analysis.dispatch.call`), reused by later calls."""
    u = vehicle.controls.nominal if u is None else jnp.asarray(u, dtype=float)
    freqs = jnp.asarray(frequencies, dtype=float)
    if freqs.ndim != 1 or not np.all(np.asarray(freqs) > 0):
        raise ValueError(f"drive frequencies must be a 1-D array of positive Hz, got {frequencies!r}")
    out = dispatch.call(_responses, vehicle, u, freqs)
    return {k: np.asarray(x) for k, x in out.items()}


@styled
def response_figure(freqs, response, stroke_analytic=None, title="robobee: forced response"):
    """Stroke and pitch amplitude (deg) against drive frequency (Hz), the filter's |H|A dashed."""
    fig, ax = pyplot().subplots(figsize=(6.4, 4.0))
    deg = 180.0 / np.pi
    ax.plot(freqs, response["stroke_amplitude"] * deg, "o-", ms=3, label="stroke φ (first harmonic)")
    ax.plot(freqs, response["pitch_amplitude"] * deg, "s-", ms=3, label="passive pitch ψ (first harmonic)")
    ax.plot(freqs, response["pitch_peak"] * deg, ":", label="pitch peak |ψ|")
    if stroke_analytic is not None:
        ax.plot(freqs, stroke_analytic * deg, "--", color="grey", label="actuator |H| A (analytic)")
    ax.set_xlabel("drive frequency f (Hz)")
    ax.set_ylabel("amplitude (deg)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig
