"""Analysis commands: ``trim`` and ``linearize``; the trim/stability section of ``report``.

Tables in degrees, mN and mN·mm; ``--json`` prints SI documents.  A trim that
fails prints one line (the equation left unbalanced) and exits with status 2
like every error; ``--json`` adds the full diagnosis (largest residual, inputs
at their bounds).  The analysis modules are imported inside the commands
(``flapjax --help`` does not load JAX).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from flapjax.cli.common import (
    CLIError,
    add_plot_arg,
    add_vehicle_arg,
    load_vehicle,
    output_file,
    progress_bar,
)
from flapjax.text import dumps as strict_dumps


def _add_trim_args(p):
    p.add_argument("--free", nargs="+", default=None, metavar="NAME",
                   help="free inputs (and pitch/roll); default: the preset's trim inputs")
    p.add_argument("--mass-g", type=float, default=None, metavar="GRAMS",
                   help="total mass in grams (default: the preset's)")
    p.add_argument("--ranges", action="store_true",
                   help="require the free inputs inside their published ranges")


def register(sub):
    p = sub.add_parser("trim", help="hover trim: free inputs that balance weight, zero moments")
    add_vehicle_arg(p)
    _add_trim_args(p)
    p.set_defaults(func=cmd_trim)

    p = sub.add_parser("linearize", help="linear cycle-averaged model about hover trim, modes, "
                                         "stability derivatives")
    add_vehicle_arg(p)
    _add_trim_args(p)
    add_plot_arg(p, "an eigenvalue figure")
    p.set_defaults(func=cmd_linearize)


def _trim(args, v):
    from flapjax.analysis.trim import hover_trim

    if args.mass_g is not None:
        if not (np.isfinite(args.mass_g) and args.mass_g > 0):
            raise ValueError(f"--mass-g must be positive, got {args.mass_g}")
        v = v.replace(mass=np.asarray(args.mass_g * 1e-3))
    with progress_bar(1, f"{v.name} trim", "step") as bar:
        bar.stage("hover trim (first run compiles)")
        r = hover_trim(v, free=args.free, n_samples=args.samples, throw=False,
                       bounds="ranges" if args.ranges else "limits")
        bar.update()
        if not bool(r.converged):
            bar.close(summary=False)  # the failure is the one line
    return v, r


def short_failure(args, v, r) -> str:
    """One line: the first input beyond its limits (or the equation left unbalanced)."""
    from flapjax.analysis.effectiveness import WRENCH_NAMES
    from flapjax.controls import display_unit

    beyond = [k for k, b in enumerate(np.asarray(r.outside_limits)) if b]
    if beyond and r.free[beyond[0]] not in ("pitch", "roll"):
        name = r.free[beyond[0]]
        c = v.controls
        unit, k = display_unit(c.units[c.index(name)])
        lo, hi = (float(x) * k for x in np.asarray(c.limits)[c.index(name)])
        why = (f"{name} went to {float(np.asarray(r.x)[beyond[0]]) * k:.3g} {unit}, beyond its "
               f"limits {lo:g} to {hi:g} {unit}")
        if len(beyond) > 1:
            why += f" (and {len(beyond) - 1} more free inputs)"
    else:
        scaled = np.asarray(r.scaled_residual)
        i = int(np.argmax(np.abs(scaled)))
        why = (f"{WRENCH_NAMES[i]} is left unbalanced by {abs(scaled[i]):.2g} of the weight"
               f"{'' if i < 3 else ' x wing length'}")
    line = f"hover trim of {v.name} did not converge: {why}"
    if args.mass_g is not None:
        line += f"; at --mass-g {args.mass_g:g} the weight is {float(v.weight):.3g} N"
    return line + " (--json for the full diagnosis)"


def _fail(args, v, r, command):
    from flapjax.analysis.trim import failure_message

    if args.json:
        print(strict_dumps({**trim_doc(v, r), "error": failure_message(r, v)}, indent=2))
    raise CLIError(short_failure(args, v, r))


def trim_text(v, r) -> str:
    """Human tables of a trim: free values, residual, world-frame force beside weight."""
    from flapjax import report as rp
    from flapjax.controls import display_unit

    rows = []
    for name, x, rng in zip(r.free, np.asarray(r.x), np.asarray(r.outside_range), strict=True):
        if name in ("pitch", "roll"):
            rows.append((name, float(np.degrees(x)), "deg", "-"))
        else:
            unit, k = display_unit(v.controls.units[v.controls.index(name)])
            rows.append((name, float(x * k), unit, "outside range" if rng else "in range"))
    f_w = np.asarray(r.attitude_wb) @ np.asarray(r.residual[:3] - _gravity_b(v, r))
    head = (f"{v.name}: hover trim {'converged' if bool(r.converged) else 'FAILED'} "
            f"({r.solver}, {int(r.iterations)} iterations; solved {', '.join(r.equations)})")
    return "\n".join([
        head, rp.table(["free", "value", "unit", "range"], rows), "",
        "residual (body frame, about the CoM):", rp.wrench_table(r.residual), "",
        rp.table(["quantity", "value", "unit"],
                 [("lift (vertical force at the hover attitude)", float(f_w[2]) * 1e3, "mN"),
                  ("weight", float(v.weight) * 1e3, "mN")]),
    ])


def trim_doc(v, r) -> dict:
    """The trim's SI document with the unit of each free variable."""
    doc = r.to_dict()
    doc["free_units"] = ["rad" if n in ("pitch", "roll") else v.controls.units[v.controls.index(n)]
                         for n in r.free]
    return doc


def _gravity_b(v, r):
    return float(v.mass) * np.asarray(r.attitude_wb).T @ np.array([0.0, 0.0, -v.gravity])


def cmd_trim(args):
    v, r = _trim(args, load_vehicle(args))
    if not bool(r.converged):
        return _fail(args, v, r, "trim")
    if args.json:
        print(strict_dumps(trim_doc(v, r), indent=2))
    else:
        print(trim_text(v, r))
    return 0


def _linear_docs(v, r):
    from flapjax.analysis.linearize import linearize
    from flapjax.analysis.stability import stability_derivatives

    model = linearize(v, r)
    md = model.modes()
    sd = stability_derivatives(v, r, linear=model)
    return model, md, sd


def cmd_linearize(args):
    from flapjax import report as rp

    output_file(args.plot, "--plot")
    v, r = _trim(args, load_vehicle(args))
    if not bool(r.converged):
        return _fail(args, v, r, "linearize")
    with progress_bar(1, f"{v.name} linearize", "step") as bar:
        bar.stage("linear model and stability derivatives")
        model, md, sd = _linear_docs(v, r)
        bar.update()
    if args.plot is not None:
        rp.save_figure(eigenvalue_figure(md, _eig_title(v, r)), args.plot)
    if args.json:
        print(strict_dumps({"trim": trim_doc(v, r), "model": model.to_dict(), "modes": md.to_dict(),
                            "stability_verdict": {"model": "averaged", "description": AVERAGED_MODEL,
                                                  "verdict": md.verdict()},
                          "stability_derivatives": sd.to_dict()}, indent=2))
        return 0
    print(f"{v.name}: averaged model ({AVERAGED_MODEL}; {', '.join(f'{n}' for n in r.free)} "
          "free)")
    print(md.table())
    print(f"averaged model: {md.verdict()}")
    print()
    print("stability derivatives (SI):")
    print(sd.table())
    print()
    print(f"non-dimensional (U_ref = {sd.reference['U_ref_m_s']:.4g} m/s mean wingtip speed, "
          f"S = one wing, c_bar = {sd.reference['c_bar_m'] * 1e3:.4g} mm; rates by U/c_bar):")
    print(sd.table(nondimensional=True))
    if args.plot is not None:
        print(f"figure: {args.plot}")
    return 0


def eigenvalue_figure(md, title=""):
    """The averaged model's eigenvalues (:func:`flapjax.figures.eigenvalue_figure`)."""
    from flapjax.figures import eigenvalue_figure as draw

    return draw(md, title)


def _eig_title(v, r):
    return (f"{v.name}: eigenvalues of the cycle-averaged model about hover trim "
            f"({', '.join(r.free)} free)")


AVERAGED_MODEL = ("cycle-averaged blade-element 6-DOF model about hover trim, wings lumped at "
                  "their hinges")


def report_trim_section(vehicle, out_dir, n_samples):
    """Trim, stability derivatives, modes and an eigenvalue figure for ``flapjax report``.

    Returns ``(summary, files, text)``; raises ``TrimError`` if the trim fails.
    """
    from flapjax import report as rp
    from flapjax.analysis.trim import hover_trim

    out_dir = Path(out_dir)
    r = hover_trim(vehicle, n_samples=n_samples)
    model, md, sd = _linear_docs(vehicle, r)
    files = [
        rp.write_json(out_dir / "trim.json", trim_doc(vehicle, r)),
        rp.write_json(out_dir / "stability_derivatives.json", sd.to_dict()),
        rp.write_json(out_dir / "linear_model.json", {**model.to_dict(), "modes": md.to_dict()}),
        rp.save_figure(eigenvalue_figure(md, _eig_title(vehicle, r)),
                       out_dir / "eigenvalues.png"),
    ]
    verdict = {"model": "averaged", "description": AVERAGED_MODEL, "verdict": md.verdict(),
               "stable": md.stable, "max_real_1_s": md.max_real()}
    summary = {
        "trim_converged": True,
        "stability_verdicts": [verdict],
        "trim_free": dict(zip(r.free, np.asarray(r.x).tolist(), strict=True)),
        "trim_free_units": dict(zip(r.free, trim_doc(vehicle, r)["free_units"], strict=True)),
        "trim_residual_max": float(np.max(np.abs(np.asarray(r.residual)))),
        "eigenvalues": [[float(m.eigenvalue.real), float(m.eigenvalue.imag)] for m in md],
        "hover_stable": md.stable,
        "hover_stable_model": "averaged",
        "stability_derivatives": sd.as_dict(),
        "stability_derivatives_units": sd.units(),
        "eigenvalues_units": "1/s, [real, imag]",
        "trim_residual_max_units": "N or N*m (largest |component| of the body-axes residual)",
    }
    text = "\n".join([trim_text(vehicle, r), "",
                      f"hover modes of the averaged model ({AVERAGED_MODEL}):", md.table(),
                      f"averaged model: {md.verdict()}", "",
                      "stability derivatives (SI):", sd.table()])
    return summary, files, text
