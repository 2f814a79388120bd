"""Summaries and the figure of RoboBee flights (any :class:`~flapjax.simulate.Trajectory`)."""

from __future__ import annotations

import numpy as np

from flapjax.figures import pyplot, styled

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
def flight_figure(flights: dict, name: str):
    """Position (mm) and tilt (deg) against time for each flight (``{controller: trajectory}``)."""
    fig, axes = pyplot().subplots(1, 2, figsize=(9.0, 3.6))
    for controller, tr in flights.items():
        label = LABELS.get(controller, controller)
        pos = np.asarray(tr.position_w)
        axes[0].plot(tr.t, np.linalg.norm(pos - pos[0], axis=1) * 1e3, lw=0.8, label=label)
        axes[1].plot(tr.t, tilt_deg(tr), lw=0.6, label=label)
    axes[0].set_ylabel("distance from the start (mm)")
    axes[1].set_ylabel("tilt of body z from vertical (deg)")
    for ax in axes:
        ax.set_xlabel("time t (s)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"{name}: flight from hover at the trim (full model, wing states integrated; "
                 "the tilt includes the in-wingbeat oscillation)")
    return fig
