"""The samara's command-line section: ``stability``, and ``simulate samara`` (NDI/INDI).

Registered through the samara's registry entry (``Preset.cli``) as data
(:mod:`flapjax.outputs`): :data:`COMMANDS` adds the ``stability`` command,
:data:`CONTROLLERS` and :data:`SIMULATE_OPTIONS` what its ``simulate`` takes;
:data:`HANDLERS` serves
``flapjax simulate samara --controller ndi [--duration S] [--step M] [--plot FILE] [--json]``
for the generic ``simulate`` command of :mod:`flapjax.cli.flight`: the full
spinning model hovers at 1 m under the NDI/INDI controller and the lateral
reference steps by ``--step`` metres in x at t = 1 s.  The vehicle's modules are
imported inside the commands, so that registering them loads no JAX.
"""

from __future__ import annotations

import numpy as np

from flapjax import outputs
from flapjax.outputs import Command, option, output_file, plot_option, progress_bar
from flapjax.text import dumps as strict_dumps
from flapjax.text import table

NAME = "samara"

def cmd_stability(args):
    output_file(args.plot, "--plot")
    from flapjax.vehicles.samara.stability import default_maps, stability_doc, stability_figure

    with progress_bar(2, "samara stability", "step") as bar:
        bar.stage("rotor, hover and the three models")
        v, base, doc = stability_doc()
        bar.update()
        if args.plot is not None:
            bar.stage("stability maps")
            outputs.save_figure(stability_figure(default_maps(base)), args.plot)
        bar.update()
    if args.plot is not None:
        doc["figure"] = str(args.plot)
    if args.json:
        print(strict_dumps(doc, indent=2))
        return 0
    rows = [("C_T (BEMT, inflow)", doc["C_T"], doc["C_T"] / doc["C_T_published"]),
            ("C_Q (BEMT, inflow)", doc["C_Q"], doc["C_Q"] / doc["C_Q_published"]),
            ("C_T (no inflow)", doc["C_T_no_inflow"], doc["C_T_no_inflow"] / doc["C_T_published"]),
            ("C_Q (no inflow)", doc["C_Q_no_inflow"], doc["C_Q_no_inflow"] / doc["C_Q_published"])]
    print(table(["coefficient", "value (SI)", "/ published"], rows))
    print(table(["parameter", "value (SI)"], [(k, x) for k, x in base.items()]
                   + [("b_z", doc["b_z"]), ("hover |Omega| rad/s", doc["hover_spin_rate"]),
                      ("hover thrust each N", doc["hover_thrust_each"])]))
    print("passive attitude stability of the nominal design, one verdict per model:")
    rows = [(name, "stable" if doc["stable_" + name] else "unstable",
             f"{doc['max_real_' + name]:+.3g}") for name in doc["models"]]
    rows.append(("closed form (Routh-Hurwitz, drag-dominated)",
                 "stable" if doc["passive_stability_closed_form"] else "unstable", "-"))
    print(table(["model", "verdict", "max Re λ (1/s)"], rows))
    for name, what in doc["models"].items():
        print(f"  {name}: {what}")
    print(doc["why_the_verdicts_differ"])
    if args.plot is not None:
        print(f"figure: {args.plot}")
    return 0


def cmd_simulate(args):
    """``simulate samara``: arguments of :mod:`flapjax.cli.flight` plus ``--step``."""
    if args.no_wing_inertia:
        raise ValueError("--no-wing-inertia is for flappers; the samara's wings spin with the body")
    args.step = 0.2 if args.step is None else float(args.step)
    from flapjax.simulate import HorizonTooLong
    from flapjax.vehicles.samara.closed_loop import (
        SIM_ALTITUDE,
        SIM_DEFAULT_DURATION,
        SIM_T_STEP,
        simulate_doc,
        step_figure,
    )

    duration = SIM_DEFAULT_DURATION if args.duration is None else float(args.duration)
    with progress_bar(round(duration * 1000), "samara simulate", "ms") as bar:
        def progress(done, total):
            bar.set(round(min(done, total) * 1000))

        try:
            run, m, doc = simulate_doc(duration, float(args.step), n_strips=args.strips,
                                       progress=progress)
        except HorizonTooLong as err:
            raise ValueError(f"--duration {duration:g} s: {err}") from None
    if args.plot:
        outputs.save_figure(step_figure(run), args.plot)
        doc["figure"] = str(args.plot)
    if args.json:
        print(strict_dumps(doc))
        return 0
    g = doc["gains"]
    print(f"samara: NDI/INDI on the full spinning model, hover at {SIM_ALTITUDE:g} m, "
          f"{args.step * 1e3:g} mm step in x at t = {SIM_T_STEP:g} s, {duration:g} s")
    print(f"gains: altitude (s + 3)^3 {np.round(g['altitude'], 4).tolist()}, lateral "
          f"{np.round(g['lateral'], 4).tolist()}, output {g['output_height_m']:g} m up the "
          f"spin axis, period {g['dt_s'] * 1e3:g} ms")
    settle = m["settling_time_s"]
    rows = [
        ("settled (2 % band)", "yes" if m["settled"] else "no", "-"),
        ("settling time", f"{settle:.2f}" if np.isfinite(settle) else "-", "s"),
        ("peak lateral error", f"{m['peak_lateral_error_m'] * 1e3:.1f}", "mm"),
        ("overshoot", f"{m['overshoot_m'] * 1e3:.2f}", "mm"),
        ("final lateral error", f"{m['final_lateral_error_m'] * 1e3:.2f}", "mm"),
        ("peak altitude error", f"{m['peak_altitude_error_m'] * 1e3:.1f}", "mm"),
        ("max tilt", f"{m['max_tilt_deg']:.2f}", "deg"),
        ("max |f| (averaged force)", f"{m['max_force_N'] * 1e3:.1f}", "mN"),
        ("propeller thrust range", f"{m['min_thrust_N'] * 1e3:.1f} .. "
                                   f"{m['max_thrust_N'] * 1e3:.1f}", "mN"),
        ("steps at the thrust limit", f"{m['saturated_fraction'] * 100:.1f}", "%"),
    ]
    print(table(["quantity", "value", "unit"], rows))
    if args.plot:
        print(f"figure: {args.plot}")
    return 0


AVERAGED_WHY = (
    "the averaged model (the generic report's) holds the body still in the non-spinning frame "
    "with the blades revolving about it and their mass lumped at the hinge, so it has no "
    "angular momentum of the spinning vehicle (I_z |Omega|) and none of the gyroscopic coupling "
    "that the reduced and full models keep; its hover modes are those of a non-spinning "
    "platform under the rotor, not of the samara as it flies")


def report_section(vehicle, out_dir, args):
    """The stability verdicts of ``flapjax stability`` beside the report's averaged one."""
    from flapjax.vehicles.samara.stability import stability_doc

    with progress_bar(1, "samara stability (reduced and full models)", "step") as bar:
        _, _, doc = stability_doc()
        bar.update()
    verdicts = [{"model": name, "description": what,
                 "verdict": "stable" if doc["stable_" + name] else "unstable",
                 "stable": doc["stable_" + name], "max_real_1_s": doc["max_real_" + name]}
                for name, what in doc["models"].items()]
    summary = {"stability_verdicts": verdicts,
               "stability_verdicts_why": doc["why_the_verdicts_differ"] + "; " + AVERAGED_WHY}
    files = [outputs.write_json(out_dir / "stability.json", doc)]
    return summary, files, ""


COMMANDS = (Command("stability", "rotor coefficients, derivatives and stability", cmd_stability,
                    (outputs.JSON_OPTION, plot_option("the stability maps"))),)
CONTROLLERS = ("ndi",)
SIMULATE_OPTIONS = (option("--step", type=float, default=None, metavar="METRES",
                           help="lateral reference step in x at t = 1 s, in metres (default 0.2, "
                                "at most 2)"),)
HANDLERS = {"simulate": cmd_simulate, "report": report_section}
