"""Summaries and the figure of RoboBee flights (any :class:`~flapjax.simulate.Trajectory`)."""

from __future__ import annotations

import numpy as np

from flapjax.figures import beat_curve, pyplot, styled

LABELS = {"none": "open loop", "pid": "cascaded PID", "lqr": "LQR"}


def tilt_deg(traj) -> np.ndarray:
    """Angle (deg) between the body z axis and the vertical at each saved state."""
    w, x, y, z = np.asarray(traj.quat_wb).T  # unit, scalar first: R_zz = w² − x² − y² + z²
    return np.degrees(np.arccos(np.clip(w * w - x * x - y * y + z * z, -1.0, 1.0)))


def flight_summary(vehicle, traj) -> dict:
    """Distances (m), tilt (deg) and how often an input sat at its limit."""
    pos = np.asarray(traj.position_w)
    dist = np.linalg.norm(pos - pos[0], axis=1)
    lim = np.asarray(vehicle.controls.limits)
    span = lim[:, 1] - lim[:, 0]
    at_limit = np.any((traj.u - lim[:, 0] < 1e-6 * span) | (lim[:, 1] - traj.u < 1e-6 * span),
                      axis=1)
    return {"duration_s": float(traj.t[-1] - traj.t[0]), "max_distance_m": float(dist.max()),
            "final_distance_m": float(dist[-1]), "max_tilt_deg": float(tilt_deg(traj).max()),
            "saturated_intervals": int(np.count_nonzero(at_limit)),
            "converged": bool(traj.converged)}


@styled
def flight_figure(flights: dict, name: str, period: float | None = None):
    """Distance from the start (mm) and tilt (deg) against time for each flight
    (``{controller: trajectory}``); with the wingbeat ``period`` (s), wingbeat means over a
    light band of the in-beat range (the 120 Hz oscillation would otherwise fill the panel)."""
    fig, axes = pyplot().subplots(1, 2, figsize=(9.0, 3.6))
    banded = False
    for k, (controller, tr) in enumerate(flights.items()):
        label = LABELS.get(controller, controller)
        pos = np.asarray(tr.position_w)
        dist = np.linalg.norm(pos - pos[0], axis=1) * 1e3
        banded |= beat_curve(axes[0], tr.t, dist, period, label, f"C{k}")
        beat_curve(axes[1], tr.t, tilt_deg(tr), period, label, f"C{k}")
    axes[0].set_ylabel("distance from the start (mm)")
    axes[1].set_ylabel("tilt of body z from vertical (deg)")
    for ax in axes:
        ax.set_xlabel("time t (s)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    how = ("lines: wingbeat means, bands: the range within each beat" if banded
           else "the tilt includes the in-wingbeat oscillation")
    fig.suptitle(f"{name}: flight from hover at the trim (full model, wing states integrated;\n"
                 f"{how})")
    return fig
