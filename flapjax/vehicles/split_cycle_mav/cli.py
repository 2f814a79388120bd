"""The split-cycle MAV's command-line section: the manoeuvre ``simulate`` and its report section.

``flapjax simulate split_cycle_mav --manoeuvre [--voltage V] [--duration S] [--plot FILE] [--json]``
flies the reference manoeuvre (:mod:`~flapjax.vehicles.split_cycle_mav.manoeuvre`) under the
wingbeat PD controller on the within-wingbeat model: the simple model with the ideal drive,
or with ``--voltage`` its motors and four-bars at that supply limit (``inf``: unlimited).
Without ``--manoeuvre`` the generic hover simulation runs.  ``flapjax report split_cycle_mav``
adds the manoeuvre figure and the saturation table.  Heavy modules load inside the commands.
"""

from __future__ import annotations

import math

from flapjax import outputs
from flapjax.outputs import UsageError, option, output_file, progress_bar, time_progress
from flapjax.text import dumps as strict_dumps
from flapjax.text import table


def _voltage(value):
    """``(case, limit)`` from ``--voltage`` (``None``: ideal drive; ``inf``: unlimited motor)."""
    if value is None:
        return "simple", None
    if math.isinf(value) and value > 0:
        return "motor", None
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"--voltage must be a positive supply limit in volts (or inf), got {value:g}")
    return "motor", float(value)


def cmd_simulate(args):
    if not args.manoeuvre:
        if args.voltage is not None:
            raise UsageError("--voltage applies to the manoeuvre: add --manoeuvre")
        if args.controller == "pid":
            raise UsageError("--controller pid is the manoeuvre's wingbeat PD: add --manoeuvre "
                             "(hover takes none or lqr)")
        return NotImplemented  # hover: the generic simulate
    if args.controller not in (None, "pid"):
        raise UsageError(f"--controller {args.controller}: the manoeuvre flies the wingbeat PD "
                         "controller (SPEC gains)")
    case, limit = _voltage(args.voltage)
    plot = None if args.plot is None else output_file(args.plot, "--plot")
    from flapjax.vehicles.split_cycle_mav.closed_loop import fly, measures, model_for
    from flapjax.vehicles.split_cycle_mav.flight import flight_label, manoeuvre_figure, voltage_label
    from flapjax.vehicles.split_cycle_mav.manoeuvre import DURATION

    duration = DURATION if args.duration is None else float(args.duration)
    with progress_bar(round(duration * 1000), "split_cycle_mav manoeuvre", "ms") as bar:
        bar.stage("hover trim, effectiveness and allocation")
        model = model_for(case)
        bar.stage("tracing and compiling, first wingbeats")
        run = fly(model, duration, (limit,), progress=time_progress(bar))
    m = measures(run)
    label = "ideal drive" if case == "simple" else f"motor {voltage_label(limit)}"
    if plot is not None:
        outputs.save_figure(manoeuvre_figure({label: run}, title=f"split-cycle MAV ({label})"), plot)
    if args.json:
        print(strict_dumps({"vehicle": "split_cycle_mav", "case": case, "voltage_limit_V": limit,
                          "duration_s": duration, "measures": m,
                          "t_s": run["t_state"][0].tolist(),
                          "position_w_m": run["state"][0][:, :3].tolist(),
                          "u": run["u"][0].tolist()}))
        return 0
    print(f"split_cycle_mav: {duration:g} s manoeuvre, {label}, {len(run['t'])} wingbeats")
    print(table(["measure", "value", "unit"], [
        ("flight", flight_label(m), ""),
        ("rms position error", m["rms_error_m"] * 1e3, "mm"),
        ("max position error", m["max_error_m"] * 1e3, "mm"),
        ("max attitude error", math.degrees(m["max_attitude_error_rad"]), "deg"),
        ("voltage at the limit", 100 * m["saturated_fraction"], "%"),
        ("wingbeats with an input clipped", 100 * m["clipped_fraction"], "%")]))
    if plot is not None:
        print(f"figure: {plot}")
    return 0


def report_section(vehicle, out_dir, args):
    """Manoeuvre figure and saturation table for ``flapjax report split_cycle_mav``."""
    from flapjax.vehicles.split_cycle_mav.closed_loop import fly, measures, model_for
    from flapjax.vehicles.split_cycle_mav.flight import manoeuvre_figure, saturation_table
    from flapjax.vehicles.split_cycle_mav.manoeuvre import DURATION

    voltages = (5.0, 7.0, 12.0, None)
    with progress_bar(round(2 * DURATION * 1000), "split_cycle_mav manoeuvre", "ms") as bar:
        bar.stage("models")
        simple, motor = model_for("simple"), model_for("motor")
        progress = time_progress(bar)
        bar.stage("ideal drive")
        ideal = fly(simple, DURATION, progress=progress)
        bar.stage("motor at each supply limit (one batch)")
        study_run = fly(motor, DURATION, voltages,
                        progress=lambda d, t: progress(DURATION + d, 2 * DURATION))
    study = {v: measures(study_run, k) for k, v in enumerate(voltages)}
    runs = {"ideal drive": ideal}
    for k, v in enumerate(voltages):
        runs[f"motor {'unsaturated' if v is None else f'{v:g} V'}"] = {
            key: (val[k:k + 1] if key in ("state", "t_state", "u", "volts", "clipped", "status",
                                          "t_fail") else val)
            for key, val in study_run.items()}
    files = [outputs.save_figure(manoeuvre_figure(runs, study), out_dir / "manoeuvre.png")]
    doc = {"manoeuvre": {"ideal_drive": measures(ideal),
                         "saturation": {("unsaturated" if v is None else f"{v:g} V"): m
                                        for v, m in study.items()}}}
    files.append(outputs.write_json(out_dir / "manoeuvre_measures.json", doc))
    return doc, files, "manoeuvre, motor supply limits:\n" + saturation_table(study)


CONTROLLERS = ("none", "lqr", "pid")  # pid: the manoeuvre's wingbeat PD
SIMULATE_OPTIONS = (
    option("--manoeuvre", action="store_true", default=False,
           help="fly the 20 s reference manoeuvre under the wingbeat PD controller"),
    option("--voltage", type=float, default=None, metavar="VOLTS",
           help="with --manoeuvre: drive each wing by its motor and four-bar at this supply "
                "limit, V (inf: unlimited; default: ideal drive)"),
)
HANDLERS = {"simulate": cmd_simulate, "report": report_section}
