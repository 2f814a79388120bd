"""The RoboBee's command-line section: its ``simulate`` handler and its report section.

``flapjax simulate robobee [--controller pid|lqr|none] [--duration S] [--plot FILE] [--json]``
trims the vehicle (through the periodic steady state of its wing states),
starts at rest in hover with the wings on their steady state and flies the
full model: open loop (``none``), the published cascade (``pid``, default) or
the sampled LQR (``lqr``).  ``flapjax report robobee`` adds the forced
response and the open- and closed-loop flights to the generic report
(:data:`HANDLERS`).  The vehicle's modules are imported inside the commands, so
that registering them loads no JAX.
"""

from __future__ import annotations

import numpy as np

from flapjax import outputs
from flapjax.outputs import output_file, progress_bar, time_progress
from flapjax.text import dumps as strict_dumps
from flapjax.text import table
from flapjax.vehicles.registry import from_args as load_vehicle

CONTROLLERS = ("pid", "lqr", "none")


def fly(vehicle, trim, controller, duration, effectiveness=None, progress=None):
    """Trajectory of ``duration`` s from hover under ``controller`` (``pid``, ``lqr``, ``none``)."""
    from flapjax.control.feedback import lqr_controller
    from flapjax.simulate import simulate
    from flapjax.vehicles.robobee.controller import cascaded_controller

    if controller == "none":
        return simulate(vehicle, None, duration, u=trim.u, progress=progress)
    if controller == "pid":
        ctrl = cascaded_controller(vehicle, trim, effectiveness=effectiveness)
    else:
        ctrl = lqr_controller(vehicle, trim)
    return simulate(vehicle, None, duration, controller=ctrl, progress=progress)


def _bar(duration, desc):
    bar = progress_bar(round(duration * 1000), desc, "ms")
    return bar, time_progress(bar)


def cmd_simulate(args):
    controller = "pid" if args.controller is None else args.controller
    duration = 1.0 if args.duration is None else args.duration
    if not (np.isfinite(duration) and 0 < duration <= 60):
        raise ValueError(f"--duration must lie in (0, 60] s, got {duration}")
    plot = None if args.plot is None else output_file(args.plot, "--plot")
    from flapjax.analysis.trim import hover_trim
    from flapjax.vehicles.robobee.flight import flight_figure, flight_summary

    v = load_vehicle(args)
    bar, progress = _bar(duration, f"{v.name} simulate ({controller})")
    with bar:
        bar.stage("hover trim through the wing states' steady state")
        trim = hover_trim(v, n_samples=args.samples)
        bar.stage("gains, tracing and compiling, first wingbeats")
        tr = fly(v, trim, controller, duration, progress=progress)
    summary = flight_summary(v, tr)
    if plot is not None:
        outputs.save_figure(flight_figure({controller: tr}, v.name, float(v.period(trim.u))), plot)
    if args.json:
        print(strict_dumps({"vehicle": v.name, "controller": controller, "summary": summary,
                          **tr.to_dict()}))
        return 0
    print(f"{v.name}: {duration:g} s from hover, controller {controller}, "
          f"{tr.num_steps} solver steps")
    print(table(["quantity", "value", "unit"],
                   [("max distance from start", summary["max_distance_m"] * 1e3, "mm"),
                    ("max tilt", summary["max_tilt_deg"], "deg"),
                    ("final distance", summary["final_distance_m"] * 1e3, "mm"),
                    ("intervals at an input limit", summary["saturated_intervals"], "-")]))
    if plot is not None:
        print(f"figure: {plot}")
    return 0


def report_section(vehicle, out_dir, args):
    """Forced response and flights for ``flapjax report robobee``: ``(summary, files, text)``."""
    from flapjax.analysis.effectiveness import control_effectiveness
    from flapjax.analysis.trim import hover_trim
    from flapjax.vehicles.robobee.flight import flight_figure, flight_summary
    from flapjax.vehicles.robobee.response import forced_response, response_figure

    freqs = np.linspace(40.0, 260.0, 23)
    resp = forced_response(vehicle, freqs)
    gain = np.array([float(vehicle.actuators[0].response(f)[0]) for f in freqs])
    files = [outputs.save_figure(response_figure(freqs, resp, gain * float(vehicle.controls.nominal[0])),
                            out_dir / "forced_response.png")]
    trim = hover_trim(vehicle, n_samples=args.samples)
    eff = control_effectiveness(vehicle, trim.u, n_samples=args.samples)
    flights = {}
    for controller, duration in (("none", 0.5), ("pid", 2.0)):
        bar, progress = _bar(duration, f"{vehicle.name} flight ({controller})")
        with bar:
            flights[controller] = fly(vehicle, trim, controller, duration, eff, progress)
    files.append(outputs.save_figure(flight_figure(flights, vehicle.name, float(vehicle.period(trim.u))),
                                out_dir / "flight.png"))
    summary = {"forced_response": {"frequency_Hz": freqs.tolist(),
                                   **{f"{k}_rad": np.asarray(x).tolist() for k, x in resp.items()
                                      if k != "residual"}},
               "flights": {c: flight_summary(vehicle, tr) for c, tr in flights.items()}}
    text = "\n".join(f"flight ({c}): max distance {s['max_distance_m'] * 1e3:.2f} mm, max tilt "
                     f"{s['max_tilt_deg']:.2f} deg over {s['duration_s']:g} s"
                     for c, s in summary["flights"].items())
    files.append(outputs.write_json(out_dir / "flight.json", summary))
    return summary, files, text


HANDLERS = {"simulate": cmd_simulate, "report": report_section}
