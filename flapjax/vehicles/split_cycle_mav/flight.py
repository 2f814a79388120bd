"""The split-cycle MAV's manoeuvre figure and the saturation table."""

from __future__ import annotations

import numpy as np

from flapjax.figures import pyplot, styled
from flapjax.frames import tilt_heading
from flapjax.text import table


def voltage_label(v) -> str:
    return "unsaturated" if v is None else f"{v:g} V"


def flight_label(m: dict, short: bool = False) -> str:
    """``flown`` or ``fails at 6.1 s (outside_envelope)`` (``short``: ``fails 6.1 s``) from a
    run's measures."""
    if m["t_fail_s"] is None:
        return "flown"
    if short:
        return f"fails {m['t_fail_s']:.2g} s"
    return f"fails at {m['t_fail_s']:.3g} s ({m['status']})"


def saturation_rows(study: dict, short: bool = False) -> list:
    """Rows ``(supply, flight, rms error mm, max error mm, max attitude error deg, saturated %)``
    (the errors over the wingbeats flown)."""
    rows = []
    for v, m in study.items():
        rows.append((voltage_label(v), flight_label(m, short), f"{m['rms_error_m'] * 1e3:.4g}",
                     f"{m['max_error_m'] * 1e3:.4g}",
                     f"{np.degrees(m['max_attitude_error_rad']):.3g}",
                     f"{100 * m['saturated_fraction']:.1f}"))
    return rows


HELD_M = 1.0  # a run whose position error stays below this (m) holds the manoeuvre

SATURATION_HEADER = ["supply", "flight", "rms position error (mm)", "max position error (mm)",
                     "max attitude error (deg)", "voltage at limit (%)"]


def saturation_table(study: dict) -> str:
    """The saturation study as a plain-text table."""
    return table(SATURATION_HEADER, saturation_rows(study))


@styled
def manoeuvre_figure(runs: dict, study: dict | None = None, title: str = "split-cycle MAV"):
    """Trajectory against the reference for each run (``{label: fly result}``, first batch
    entry each), the position error, and the saturation table (``study``) if given."""
    from flapjax.vehicles.split_cycle_mav.manoeuvre import reference

    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(11.0, 7.6))
    first = next(iter(runs.values()))
    t = np.linspace(0.0, first["t"][-1] + first["period"], 801)
    (p_ref, _, _), (yaw_ref, _, _) = reference(t)
    p_ref = np.asarray(p_ref)
    for k in range(3):
        axes[0, 0].plot(t, p_ref[:, k], "k--", lw=0.8, label="reference" if k == 0 else None)
    axes[0, 1].plot(t, np.degrees(np.asarray(yaw_ref)), "k--", lw=0.8, label="reference")
    shown = False
    for label, run in runs.items():
        ts, st = run["t_state"][0], run["state"][0]
        flown = ts < run.get("t_fail", [np.inf])[0]  # a failed run up to its last sample
        ts, st = ts[flown], st[flown]
        (pr, _, _), _ = reference(ts)
        err = np.linalg.norm(st[:, :3] - np.asarray(pr), axis=1)
        axes[1, 0].semilogy(ts, np.maximum(err * 1e3, 1e-3), lw=1.0, label=label)
        if not np.all(err < HELD_M):
            continue  # a run that loses the hover is shown by its error only
        if not shown:  # the first run that holds: its components against the reference
            for k, lab in enumerate("xyz"):
                axes[0, 0].plot(ts, st[:, k], lw=1.2, label=f"{label}: {lab}")
            shown = True
        heading = np.degrees(tilt_heading(st[:, 3:7], np.array([1.0, 0.0, 0.0, 0.0]))[1])
        axes[0, 1].plot(ts, heading, lw=1.0, label=label)  # from the quaternion: no gimbal lock
        if not study:
            axes[1, 1].plot(st[:, 0], st[:, 1], lw=1.0, label=label)
    axes[0, 0].set_ylabel("position, world axes (m)")
    axes[0, 0].set_ylim(-1.3, 1.3)
    axes[0, 1].set_ylabel("heading (deg), runs that hold")
    axes[1, 0].set_ylabel("position error |p − p_ref| (mm)")
    for ax in (axes[0, 0], axes[0, 1], axes[1, 0]):
        ax.set_xlabel("time t (s)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    if not study:  # the path seen from above, to equal scale, beside the reference
        axes[1, 1].plot(p_ref[:, 0], p_ref[:, 1], "k--", lw=0.8, label="reference")
        axes[1, 1].set_aspect("equal", adjustable="datalim")
        axes[1, 1].set(xlabel="x, world (m)", ylabel="y, world (m)",
                       title="path, top view (equal scale)")
        axes[1, 1].grid(alpha=0.3)
        axes[1, 1].legend(fontsize=7)
    else:
        axes[1, 1].axis("off")
    if study:
        cells = saturation_rows(study, short=True)
        tab = axes[1, 1].table(cellText=cells, colLabels=["supply", "flight", "rms err\n(mm)",
                                                          "max err\n(mm)", "max att.\nerr (deg)",
                                                          "at limit\n(%)"],
                               loc="center")
        tab.auto_set_font_size(False)
        tab.set_fontsize(8)
        tab.scale(1.0, 1.8)
        horizon = first["t"][-1] + first["period"]
        axes[1, 1].set_title(f"motor supply limit (wingbeat-mean states, {horizon:.3g} s)",
                             fontsize=9)
    fig.suptitle(f"{title}: the reference manoeuvre under the wingbeat PD controller "
                 "(states averaged over each wingbeat)")
    return fig
