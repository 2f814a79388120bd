"""``parameters`` (a preset's physical parameters: value, unit, provenance) and ``identify``
(fit named parameters to a measured force table; :func:`flapjax.identify`)."""

from __future__ import annotations

from pathlib import Path

from flapjax.cli.common import CLIError, add_plot_arg, output_file
from flapjax.text import dumps as strict_dumps
from flapjax.text import table
from flapjax.vehicles import registry


def register(sub):
    p = sub.add_parser("parameters", help="a preset's overridable physical parameters: value, "
                                          "unit and provenance (published or chosen here)")
    p.add_argument("vehicle", help="preset name")
    p.add_argument("--json", action="store_true", help="print a JSON document (SI)")
    p.set_defaults(func=cmd_parameters)

    p = sub.add_parser("identify", help="fit physical parameters to measured forces or a "
                                        "flight (Levenberg-Marquardt, exact Jacobians)")
    p.add_argument("vehicle", help="preset name")
    p.add_argument("--data", type=Path, required=True, metavar="FILE",
                   help="data: a zarr store or netCDF file (a force table as flapjax study "
                        "writes with analysis wrench, a force series over (design, phase), or "
                        "a trajectory over time), or a CSV with units in the header as "
                        "name[unit]: one column per control and Fx..Mz (a table; with a "
                        "phase[1] column a series), or time[s], x y z (m), yaw pitch roll "
                        "(rad) and the controls (a trajectory)")
    p.add_argument("--free", required=True, metavar="A,B",
                   help="comma-separated parameter names to fit (see flapjax parameters)")
    p.add_argument("--samples", type=int, default=None,
                   help="quadrature samples per wingbeat of a force table (default: the "
                        "data's n_samples)")
    p.add_argument("--json", action="store_true", help="print a JSON document (SI)")
    add_plot_arg(p, "the fit beside the data and the residuals")
    p.set_defaults(func=cmd_identify)


def cmd_parameters(args):
    registry.preset(args.vehicle)  # the one error for an unknown name
    from flapjax.vehicles.parameters import parameters

    params = parameters(args.vehicle)
    if args.json:
        print(strict_dumps({"vehicle": args.vehicle,
                            "parameters": [p.as_dict() for p in params.values()]}, indent=2))
        return 0
    rows = [(p.name, _fmt(p.value), p.unit or "-", p.provenance, p.source)
            for p in params.values()]
    print(table(["parameter", "value", "unit", "provenance", "source / reason"], rows))
    return 0


def _fmt(value) -> str:
    if isinstance(value, bool) or value is None or isinstance(value, tuple | str):
        return str(value)
    return f"{float(value):.6g}"


def cmd_identify(args):
    registry.preset(args.vehicle)
    free = tuple(n.strip() for n in args.free.split(",") if n.strip())
    if not free:
        raise CLIError(f"--free {args.free!r}: name at least one parameter")
    plot = output_file(args.plot, "--plot")
    if not args.data.exists():
        raise CLIError(f"--data {args.data}: no such file or store")
    from flapjax.study.identify import identify, load_forces

    data = load_forces(args.data)
    result = identify(registry.get(args.vehicle), data, free, n_samples=args.samples,
                      throw=False)
    if plot is not None:
        from flapjax.study.identify_figure import fit_figure

        fit_figure(result, data).savefig(plot)
    if args.json:
        print(strict_dumps({"vehicle": args.vehicle, **result.as_dict()}, indent=2))
    else:
        print(result.summary())
    return 0 if result.converged else 1
