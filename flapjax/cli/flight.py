"""Free-flight commands: ``simulate`` and ``floquet``.

``flapjax simulate hawkmoth --duration 1 [--controller none|lqr] [--plot FILE] [--json]``
starts at the averaged hover trim (open loop) or on the periodic hover orbit
(``lqr``: sampled LQR of the averaged model, once per wingbeat) and integrates
the full time-periodic model with the wings' inertia.
``flapjax floquet hawkmoth [--json]`` prints Floquet exponents of the hover
orbit beside the averaged model's eigenvalues, with wing inertia on and off.
"""

from __future__ import annotations

import math

import numpy as np

from flapjax.cli import presets
from flapjax.cli.common import (
    CLIError,
    add_plot_arg,
    add_vehicle_arg,
    load_vehicle,
    output_file,
    progress_bar,
    require_section,
    time_progress,
)
from flapjax.text import dumps as strict_dumps
from flapjax.vehicles import registry


def register(sub):
    p = sub.add_parser("simulate", help="time-accurate free flight from hover (open loop or LQR)")
    add_vehicle_arg(p)
    p.add_argument("--duration", type=float, default=None, metavar="SECONDS",
                   help="simulated time, s (default 1; samara 15)")
    p.add_argument("--controller", choices=presets.controllers(), default=None,
                   help="the feedback law: none (default) or lqr for every flapper; a preset "
                        "names its own (its default first)")
    for name, opt in presets.simulate_options():
        settings = {**opt.settings, "help": f"{name} only: {opt.settings.get('help', '')}"}
        p.add_argument(*opt.flags, **settings)
    p.add_argument("--no-wing-inertia", action="store_true",
                   help="flappers: lump the wings at the hinges")
    add_plot_arg(p, "a figure of the trajectory")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("floquet", help="Floquet exponents of hover vs averaged eigenvalues")
    add_vehicle_arg(p)
    p.set_defaults(func=cmd_floquet)


def _errors_as_value_errors(fn):
    from flapjax.status import ConvergenceError

    try:
        return fn()
    except ConvergenceError as err:
        raise ValueError(str(err)) from None


def progress_chunk(duration: float) -> float:
    """Simulated seconds between progress reports: 1/50 of the run (at least one control interval
    each, i.e. one wingbeat: ``simulate`` rounds up), so a 1 s hawkmoth run reports 26 times."""
    return duration / 50


def check_duration(duration) -> None:
    if duration is not None and not (np.isfinite(duration) and duration > 0):
        raise CLIError(f"--duration must be a positive number of seconds, got {duration:g}")


def cmd_simulate(args):
    check_duration(args.duration)
    output_file(args.plot, "--plot")
    if args.vehicle in registry.names():
        presets.check_simulate(args)
    own = presets.handler(args.vehicle, "simulate")
    if own is not None:  # a preset that simulates in its own way (the samara's NDI loop)
        result = own(args)
        if result is not NotImplemented:
            return result
    return generic_simulate(args)


def generic_simulate(args):
    """``simulate`` of a flapper from hover: open loop or the sampled LQR."""
    args.duration = 1.0 if args.duration is None else args.duration
    args.controller = "none" if args.controller is None else args.controller
    from flapjax import report as rp
    from flapjax.analysis.periodic import periodic_orbit
    from flapjax.analysis.trim import hover_trim
    from flapjax.simulate import (
        HorizonTooLong,
        as_model,
        check_horizon,
        lqr_controller,
        simulate,
        trim_state_vector,
    )

    v = load_vehicle(args)
    wi = not args.no_wing_inertia
    model = as_model(v, wing_inertia=wi)
    period = float(model.period(v.controls.nominal))
    try:  # before the trim: a horizon too long for memory fails at once
        check_horizon(math.ceil(args.duration / period), period, 8 * model.size)
    except HorizonTooLong as err:
        raise CLIError(f"--duration {args.duration:g} s: {err}") from None

    def run():
        chunk = progress_chunk(args.duration)
        with progress_bar(round(args.duration * 1000), f"{v.name} simulate", "ms") as bar:
            bar.stage("hover trim")
            trim = hover_trim(v, n_samples=args.samples)

            progress = time_progress(bar)
            if args.controller == "lqr":
                bar.stage("periodic orbit and LQR gains")
                orbit = periodic_orbit(v, trim.u, free=trim.free,
                                       attitude_wb=trim.attitude_wb, wing_inertia=wi)
                ctrl = lqr_controller(v, trim, reference=orbit)
                bar.stage("tracing and compiling, first wingbeats")
                return simulate(v, orbit.y0, args.duration, controller=ctrl, wing_inertia=wi,
                                progress=progress, chunk_time=chunk)
            y0 = trim_state_vector(as_model(v), trim.attitude_wb)
            bar.stage("tracing and compiling, first wingbeats")
            return simulate(v, y0, args.duration, u=trim.u, wing_inertia=wi, progress=progress,
                            chunk_time=chunk)

    tr = _errors_as_value_errors(run)
    if args.plot:
        rp.save_figure(_figure(tr, v.name, args.controller, wi, period), args.plot)
    if args.json:
        print(strict_dumps({"vehicle": v.name, "controller": args.controller,
                          "wing_inertia": wi, **tr.to_dict(),
                          "control_names": list(v.controls.names),
                          "controls_units": list(v.controls.units)}))
        return 0
    pos = tr.position_w
    print(f"{v.name}: {args.duration:g} s, controller {args.controller}, wing inertia "
          f"{'on' if wi else 'off'}, {tr.num_steps} solver steps")
    print(rp.table(["t (s)", "x (mm)", "y (mm)", "z (mm)", "tilt (deg)", "heading (deg)"],
                   flight_rows(tr, period)))
    print("(rows at whole wingbeats, the same phase each; tilt and heading from the quaternion)")
    print(f"max distance from start: {np.max(np.linalg.norm(pos - pos[0], axis=1)) * 1e3:.3f} mm")
    if args.plot:
        print(f"figure: {args.plot}")
    return 0


def beat_rows(t, period, n_rows: int = 10) -> np.ndarray:
    """Indices of about ``n_rows`` samples at whole wingbeats (nearest sample to t0 + k·period),
    so that every row shows the same phase of the beat."""
    t = np.asarray(t)
    beats = int(np.floor((t[-1] - t[0]) / period + 1e-9))
    ks = np.unique(np.round(np.linspace(0, beats, min(n_rows, beats + 1))).astype(int))
    return np.unique([int(np.argmin(np.abs(t - (t[0] + k * period)))) for k in ks])


def flight_rows(tr, period):
    """Table rows of a flight: time, position (mm), tilt and heading change (deg)."""
    from flapjax.frames import tilt_heading

    pos = np.asarray(tr.position_w)
    tilt, heading = tilt_heading(tr.quat_wb)
    return [(f"{tr.t[i]:.4f}", *(f"{x * 1e3:.3f}" for x in pos[i]),
             f"{np.degrees(tilt[i]):.2f}", f"{np.degrees(heading[i]):.2f}")
            for i in beat_rows(tr.t, period)]


def _figure(tr, name, controller, wing_inertia, period=None):
    from flapjax.figures import trajectory_figure

    how = "open loop at the hover-trim inputs" if controller == "none" else (
        "sampled LQR of the averaged model, once per wingbeat")
    return trajectory_figure(tr, f"{name}: {tr.t[-1]:g} s of free flight from hover\n{how}, "
                                 f"wing inertia {'on' if wing_inertia else 'off'}", period=period)


def cmd_floquet(args):
    require_section(args.vehicle, "floquet")
    from flapjax.analysis.periodic import compare_averaging
    from flapjax.analysis.trim import hover_trim

    v = load_vehicle(args)

    def run():
        with progress_bar(100, f"{v.name} floquet", "%") as bar:
            bar.stage("hover trim")
            trim = hover_trim(v, n_samples=args.samples)
            bar.stage("two periodic orbits by shooting, wings lumped then with inertia")
            return compare_averaging(v, trim, progress=lambda f: bar.set(round(100 * f)))

    cmp = _errors_as_value_errors(run)
    if args.json:
        print(strict_dumps({"vehicle": v.name, **cmp.to_dict()}, indent=2))
        return 0
    print(f"{v.name}: Floquet exponents of the hover orbit vs averaged eigenvalues (1/s)")
    print(cmp.table())
    print(f"(exponents are defined up to multiples of i 2π/T = {2 * np.pi / cmp.orbit_rigid.period:.4g}"
          "j 1/s; the principal branch is shown)")
    print(f"orbit closure ‖x(T) − x(0)‖: wings lumped {cmp.orbit_rigid.residual_norm:.2e}, "
          f"wing inertia {cmp.orbit_inertia.residual_norm:.2e}")
    return 0
