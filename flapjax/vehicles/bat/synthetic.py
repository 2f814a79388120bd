"""Synthetic, bat-like segment kinematics (no measured data ships with flapjax).

:func:`synthetic_kinematics` builds a left wing of ``n_segments`` strips hinged
at the shoulder and samples a simple articulated motion on one wingbeat, then
fits the Fourier series of :mod:`flapjax.kinematics.segments` to it (the same
least-squares fit :func:`flapjax.vehicles.bat.load_kinematics` applies to data):

* flapping: the whole wing rolls about the body x axis,
  ``roll(s) = roll_mean + flap_amplitude · cos 2πs`` (``s = f t``; the
  downstroke is the first half-cycle, from the top);
* sweep: ``yaw(s) = −sweep_amplitude · sin 2πs`` (tips forward in the downstroke);
* upstroke folding: the segment at span fraction ``η`` sits at
  ``r = L η (1 − fold · w(s) · η)`` from the shoulder, ``w(s) = ½(1 − cos 2π(s − ¼))``
  (0 mid-downstroke, 1 mid-upstroke); its width and chord shrink with it
  (``Δr = (L/N)(1 − 2 fold w η)``, ``c = c_η (1 − ½ fold w η)``);
* twist: ``pitch = pitch_mean − twist · η · sin 2πs`` (the distal wing noses
  down in the downstroke, where it moves down fastest);
* camber: ``α₀ = −camber · 4η(1 − η)·(0.75 + 0.25 sin 2πs)`` (deepest mid-span,
  in the downstroke).

The chord tapers linearly from ``root_chord`` to ``tip_chord``.  Bones: the
wing's mass (21 % of the body's in total) as one point per segment at its
quarter chord, proximal heavier (``∝ (1 − η)² + 0.1``).  Angles in degrees,
lengths in m, frequency in Hz at this edge.
"""

from __future__ import annotations

import numpy as np

from flapjax.kinematics.segments import CHANNELS, fit_series
from flapjax.vehicles.bat.data import WingKinematics
from flapjax.vehicles.parameters import with_defaults

DEFAULTS = {
    "n_segments": 10,
    "frequency_hz": 9.57,
    "wing_length_m": 0.16,  # shoulder to tip; with the body, a span of about 0.36 m
    # left shoulder relative to the body origin (the trunk's CoM), B; 8.5 mm aft, where the
    # cycle-averaged pitching moment in level flight at 4.75 m/s is nearly zero (6e-5 N·m)
    "shoulder_m": (-0.0085, 0.02, 0.01),
    "root_chord_m": 0.075,
    "tip_chord_m": 0.045,  # mean chord 6 cm
    "flap_amplitude_deg": 45.0,  # tip excursion about 0.2 m peak to peak
    "roll_mean_deg": 5.0,
    "sweep_amplitude_deg": 10.0,
    "upstroke_fold": 0.35,
    "pitch_mean_deg": 14.0,
    "twist_deg": 28.0,
    "camber_deg": 7.0,  # about 6 % membrane camber (thin-aerofoil zero-lift angle)
    "harmonics": 5,
    "samples": 64,
}


def _check(p):
    q = with_defaults(DEFAULTS, p, "synthetic kinematics")
    for name, value in q.items():
        if name == "shoulder_m":
            if not np.all(np.isfinite(np.asarray(value, dtype=float))):
                raise ValueError(f"synthetic kinematics: shoulder_m must be finite, got {value}")
            continue
        if not np.isfinite(float(value)):
            raise ValueError(f"synthetic kinematics: {name} must be finite, got {value}")
    for name in ("n_segments", "frequency_hz", "wing_length_m", "root_chord_m", "tip_chord_m",
                 "harmonics", "samples"):
        if not float(q[name]) > 0:
            raise ValueError(f"synthetic kinematics: {name} must be positive, got {q[name]}")
    if not 0.0 <= q["upstroke_fold"] < 0.5:
        raise ValueError(f"synthetic kinematics: upstroke_fold must lie in [0, 0.5), "
                         f"got {q['upstroke_fold']}")
    return q


def sample_channels(phase, **params):
    """The synthetic channels ``(N, 9, len(phase))`` at ``phase`` (cycles); left wing, SI."""
    q = _check(params)
    n = int(q["n_segments"])
    eta = (np.arange(n) + 0.5) / n
    s = np.asarray(phase, dtype=float)[None, :]
    e = eta[:, None]
    deg = np.pi / 180.0
    two_pi_s = 2 * np.pi * s
    fold = q["upstroke_fold"] * 0.5 * (1.0 - np.cos(two_pi_s - 0.5 * np.pi))
    length = q["wing_length_m"]
    r = length * e * (1.0 - fold * e)
    roll = (q["roll_mean_deg"] + q["flap_amplitude_deg"] * np.cos(two_pi_s)) * deg + 0.0 * e
    yaw = -q["sweep_amplitude_deg"] * deg * np.sin(two_pi_s) + 0.0 * e
    pitch = (q["pitch_mean_deg"] - q["twist_deg"] * e * np.sin(two_pi_s)) * deg
    chord0 = q["root_chord_m"] + (q["tip_chord_m"] - q["root_chord_m"]) * e
    chord = chord0 * (1.0 - 0.5 * fold * e)
    width = length / n * (1.0 - 2.0 * fold * e)
    alpha0 = -q["camber_deg"] * deg * 4 * e * (1 - e) * (0.75 + 0.25 * np.sin(two_pi_s))
    # quarter-chord point: shoulder + Rz(yaw) Rx(roll) (0, r, 0)
    x = -np.sin(yaw) * np.cos(roll) * r
    y = np.cos(yaw) * np.cos(roll) * r
    z = np.sin(roll) * r
    shoulder = np.asarray(q["shoulder_m"], dtype=float)
    out = np.stack([x + shoulder[0], y + shoulder[1], z + shoulder[2], yaw, roll, pitch,
                    chord, width, alpha0], axis=1)
    assert out.shape[1] == len(CHANNELS)
    return out


def bone_masses(n_segments: int, wing_mass: float):
    """Point masses of one wing's bones (kg), proximal heavier, summing to ``wing_mass``."""
    eta = (np.arange(n_segments) + 0.5) / n_segments
    w = (1.0 - eta) ** 2 + 0.1
    return wing_mass * w / w.sum()


def synthetic_kinematics(**params):
    """Bat-like segment kinematics as a :class:`~flapjax.vehicles.bat.data.WingKinematics`.

    ``params`` replace any key of :data:`DEFAULTS` (module docstring).  The
    motion is sampled at ``samples`` phases and fitted with ``harmonics``
    harmonics; the fit residual is kept on the result.
    """
    q = _check(params)
    phase = np.arange(int(q["samples"])) / int(q["samples"])
    values = sample_channels(phase, **params)
    coef, rms = fit_series(phase, values, int(q["harmonics"]))
    return WingKinematics(coefficients=coef, frequency_hz=float(q["frequency_hz"]),
                          residual_rms=rms, source="synthetic")
