"""Core commands: ``vehicles``, ``effectiveness``, ``sweep``, ``report``.

The analysis modules (and JAX with them) are imported inside the commands
that use them, so that ``flapjax --help`` and ``flapjax vehicles`` start fast.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from flapjax.cli.common import (
    CLIError,
    add_plot_arg,
    add_vehicle_arg,
    load_vehicle,
    output_dir,
    output_file,
    progress_bar,
)
from flapjax.text import dumps as strict_dumps
from flapjax.text import table
from flapjax.vehicles import registry


def register(sub):
    p = sub.add_parser("vehicles", help="list the vehicle presets")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_vehicles)

    p = sub.add_parser("effectiveness", help="control-effectiveness matrix at nominal controls, "
                                             "at the preset's operating point")
    add_vehicle_arg(p)
    add_plot_arg(p, "the heat map")
    p.set_defaults(func=cmd_effectiveness)

    p = sub.add_parser("sweep", help="averaged wrench as one input sweeps its range")
    add_vehicle_arg(p)
    p.add_argument("--input", required=True, help="input name (see `flapjax effectiveness`)")
    p.add_argument("--values", type=float, nargs="+", default=None,
                   help="values in the unit the tables show: deg for angles (rad inputs), deg/s "
                        "for rates (rad/s inputs), SI otherwise; checked against the model's "
                        "hard limits; default: the published range")
    add_plot_arg(p, "a figure of the sweep")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("report", help="effectiveness, sweeps, figures and lift vs weight")
    add_vehicle_arg(p)
    p.add_argument("--out", type=Path, default=Path("report"), metavar="FOLDER",
                   help="output folder (default ./report; created if missing, and said so)")
    p.set_defaults(func=cmd_report)


def cmd_vehicles(args):
    rows = [(p.name, p.title) for p in registry.presets()]
    if args.json:
        print(strict_dumps({"vehicles": [{"name": n, "title": t} for n, t in rows]}, indent=2))
    else:
        print(table(["vehicle", "description"], rows))
    return 0


def cmd_effectiveness(args):
    from flapjax import report as rp
    from flapjax.analysis.effectiveness import control_effectiveness

    output_file(args.plot, "--plot")
    v = load_vehicle(args)
    with progress_bar(1, f"{v.name} effectiveness", "step") as bar:
        bar.stage("averages and their derivatives (first run compiles)")
        eff = control_effectiveness(v, n_samples=args.samples, velocity_b=v.reference_velocity_b)
        bar.update()
    if args.plot is not None:
        rp.save_figure(rp.heatmap_figure(eff, _heatmap_title(v, args.samples), _floor(v, eff)),
                       args.plot)
    lw = lift_and_weight(v, eff.wrench0)
    if args.json:
        print(strict_dumps({"vehicle": v.name, "frame": v.body_axes, **_point_doc(v), **lw,
                            **eff.to_dict()}, indent=2))
        return 0
    print(f"{v.name}: control effectiveness at nominal controls, {v.operating_point} "
          f"({args.samples} samples/beat)")
    print(rp.effectiveness_table(eff, _floor(v, eff)))
    print()
    print(f"averaged wrench at nominal, {v.operating_point}, about the CoM, in {v.body_axes}:")
    print(rp.wrench_table(eff.wrench0))
    print(f"lift / weight {lw['lift_to_weight']:.4g} (vertical force {lw['lift_N'] * 1e3:.4g} mN, "
          f"weight {lw['weight_N'] * 1e3:.4g} mN), {v.operating_point}")
    if args.plot is not None:
        print(f"figure: {args.plot}")
    return 0


def _point_doc(v) -> dict:
    """The operating point a document was computed at."""
    vel = v.reference_velocity_b
    return {"operating_point": v.operating_point,
            "body_velocity_m_s": [0.0, 0.0, 0.0] if vel is None else np.asarray(vel).tolist()}


def _heatmap_title(v, samples):
    return (f"{v.name}: control effectiveness at nominal controls, {v.operating_point}, "
            f"{v.body_axes} ({samples} samples per wingbeat)")


def _sweep_values(v, name, values_display):
    from flapjax.analysis.sweep import default_values
    from flapjax.controls import display_unit

    j = v.controls.index(name)
    if values_display is None:
        return default_values(v, name)
    _, k = display_unit(v.controls.units[j])
    values = np.asarray(values_display, dtype=float) / k
    for shown, x in zip(values_display, values, strict=True):
        u = np.array(v.controls.nominal)
        u[j] = x
        try:
            v.controls.check(u)
        except ValueError as err:
            raise CLIError(f"--values {shown:g}: {err}") from None
    return values


def cmd_sweep(args):
    output_file(args.plot, "--plot")
    from flapjax import report as rp
    from flapjax.analysis.sweep import sweep
    from flapjax.controls import display_unit

    v = load_vehicle(args)
    name = args.input
    j = v.controls.index(name)
    values = _sweep_values(v, name, args.values)
    with progress_bar(1, f"{v.name} sweep", "step") as bar:
        bar.stage(f"{len(values)} averages (first run compiles)")
        w = sweep(v, name, values, n_samples=args.samples, velocity_b=v.reference_velocity_b)
        bar.update()
    unit = v.controls.units[j]
    if args.plot is not None:
        rp.save_figure(rp.sweep_figure(name, unit, values, w, title=_sweep_title(v, name),
                                       weight=float(v.weight), scale=_scale(v)), args.plot)
    if args.json:
        hu, k = display_unit(unit)
        print(strict_dumps({"vehicle": v.name, **_point_doc(v),
                            **rp.sweep_doc(name, unit, values, w),
                            "values_as_read": (values * k).tolist(),
                            "values_as_read_units": hu}, indent=2))
    else:
        print(f"{v.name}: averaged wrench against {name}, {v.operating_point}")
        print(rp.sweep_table(name, unit, values, w, scale=_scale(v)))
        if args.plot is not None:
            print(f"figure: {args.plot}")
    return 0


def _scale(v):
    """The physical floor of the round-off rule: weight (N) and weight × wing length (N·m)."""
    return (float(v.weight), float(v.weight * v.reference_length))


def _floor(v, eff):
    """The heat map's physical round-off floor: weight (× wing length) per published span."""
    from flapjax.figures import effectiveness_floor

    spans = np.diff(np.asarray(v.controls.ranges), axis=1)[:, 0]
    return effectiveness_floor(eff, _scale(v), np.where(spans > 0, spans, 1.0))


def _sweep_title(v, what):
    return (f"{v.name}: cycle-averaged wrench about the CoM against {what},\n"
            f"the other inputs at nominal, {v.operating_point}; {v.body_axes}")


def lift_and_weight(v, wrench_b) -> dict:
    """World-frame vertical force at the reference attitude beside the weight, at the preset's
    operating point (named in the document)."""
    f_w = np.asarray(v.attitude_wb) @ np.asarray(wrench_b)[:3]
    return {
        "lift_operating_point": v.operating_point,
        "wrench_frame": v.body_axes,
        "lift_N": float(f_w[2]),
        "horizontal_force_N": float(np.hypot(f_w[0], f_w[1])),
        "weight_N": float(v.weight),
        "lift_to_weight": float(f_w[2] / v.weight),
    }


def _report_files(v, eff, sweeps, out, samples):
    from flapjax import report as rp

    return {
        "matrix_csv": rp.write_text(out / "effectiveness.csv", rp.effectiveness_csv(eff)),
        "matrix_json": rp.write_json(out / "effectiveness.json",
                                     {"vehicle": v.name, "frame": v.body_axes, **_point_doc(v),
                                      **eff.to_dict()}),
        "heatmap": rp.save_figure(rp.heatmap_figure(eff, _heatmap_title(v, samples),
                                                    _floor(v, eff)), out / "effectiveness.png"),
        "sweeps_figure": rp.save_figure(
            rp.sweep_grid_figure(sweeps, _sweep_title(v, "each input over its published range"),
                                 weight=float(v.weight), scale=_scale(v)),
            out / "sweeps.png"
        ),
        "sweeps_json": rp.write_json(
            out / "sweeps.json",
            {"vehicle": v.name, **_point_doc(v), "sweeps": [rp.sweep_doc(*s) for s in sweeps]},
        ),
    }


def cmd_report(args):
    out = output_dir(args.out, "--out")
    from flapjax import report as rp
    from flapjax.analysis.effectiveness import control_effectiveness
    from flapjax.analysis.sweep import default_values, one_at_a_time, sweep_batch
    from flapjax.analysis.trim import TrimError
    from flapjax.cli.analysis import report_trim_section

    v = load_vehicle(args)
    grids = [(n, default_values(v, n)) for n in v.controls.names]
    total = 3 + sum(len(g) for _, g in grids)  # effectiveness, each sweep point, figures, trim
    with progress_bar(total, f"{v.name} report", "step") as bar:
        bar.stage("control effectiveness")
        eff = control_effectiveness(v, n_samples=args.samples, velocity_b=v.reference_velocity_b)
        bar.update()
        bar.stage("sweeps")
        sweeps = []
        for name, values in grids:
            w = sweep_batch(v, one_at_a_time(v, name, values), args.samples,
                            velocity_b=v.reference_velocity_b)
            sweeps.append((name, v.controls.units[v.controls.index(name)], values, w))
            bar.update(len(values))
        bar.stage("files and figures")
        files = _report_files(v, eff, sweeps, out, args.samples)
        bar.update()
        bar.stage("hover trim, linear model, stability derivatives")
        if "trim" not in registry.preset(args.vehicle).sections:
            trim_doc, trim_files, trim_text = (
                {"trim_converged": None, "trim_error": "not a section of this vehicle"}, [],
                f"hover trim: not a section of {args.vehicle}")
        else:
            try:
                trim_doc, trim_files, trim_text = report_trim_section(v, out, args.samples)
            except TrimError as err:
                trim_doc, trim_files, trim_text = (
                    {"trim_converged": False, "trim_error": str(err)}, [],
                    f"hover trim failed: {err}")
        bar.update()
    lw = lift_and_weight(v, eff.wrench0)
    files.update({pth.stem: pth for pth in trim_files})
    from flapjax.cli import presets

    own = presets.handler(v.name, "report")  # a preset's own section (the RoboBee's flights)
    extra_doc, extra_text = {}, ""
    if own is not None:
        extra_doc, extra_files, extra_text = own(v, out, args)
        files.update({pth.stem: pth for pth in extra_files})
    verdicts = trim_doc.get("stability_verdicts", []) + extra_doc.pop("stability_verdicts", [])
    why = extra_doc.pop("stability_verdicts_why", None)
    summary = {"vehicle": v.name, "samples_per_beat": args.samples, **_point_doc(v), **lw,
               **extra_doc, "stability_verdicts": verdicts,
               **({"stability_verdicts_why": why} if why else {}),
               "wrench_nominal": eff.wrench0.tolist(),
               "wrench_nominal_units": ["N", "N", "N", "N*m", "N*m", "N*m"],
               "wrench_nominal_names": list(eff.outputs), "trim": trim_doc,
               "files": {k: str(p) for k, p in files.items()}}
    files["summary"] = rp.write_json(out / "summary.json", summary)
    if args.json:
        summary["files"]["summary"] = str(files["summary"])
        print(strict_dumps(summary, indent=2))
        return 0
    print(f"{v.name}: report in {out}/, computed at {v.operating_point}")
    print(f"control effectiveness at nominal controls, {v.operating_point}, wrench about the CoM "
          f"in {v.body_axes}:")
    print(rp.effectiveness_table(eff, _floor(v, eff)))
    print()
    print(table(
        ["quantity", "value", "unit"],
        [(f"nominal lift (vertical force), {v.operating_point}", lw["lift_N"] * 1e3, "mN"),
         ("weight", lw["weight_N"] * 1e3, "mN"),
         ("lift / weight", lw["lift_to_weight"], "-"),
         ("horizontal force", lw["horizontal_force_N"] * 1e3, "mN")],
    ))
    print()
    print(trim_text)
    if len(verdicts) > 1:
        print()
        print("hover stability, one verdict per model (side by side):")
        print(table(["model", "verdict", "max Re λ (1/s)"],
                    [(d["model"], d["verdict"].split(" (")[0],
                      "-" if d["max_real_1_s"] is None else f"{d['max_real_1_s']:+.3g}")
                     for d in verdicts]))
        for d in verdicts:
            print(f"  {d['model']}: {d['description']}")
        if why:
            print(f"why they can differ: {why}")
    if extra_text:
        print(extra_text)
    for k, pth in files.items():
        print(f"  {k}: {pth}")
    return 0
