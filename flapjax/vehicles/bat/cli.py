"""The bat's command-line section: ``montecarlo``, its ``simulate`` handler and report section.

``flapjax montecarlo bat [--samples N] [--seed S] [--cycle-samples M] [--json]``
draws ``N`` Monte Carlo samples of the cycle-averaged wrench in level flight
(marker noise 0.05 cm refitted, flight speed ±0.2 m/s, A, B, C ±2 %; one
standard deviation each) and prints their mean and spread, with a progress bar
while the chunks run.  ``flapjax simulate bat`` runs the articulated free
flight (:func:`flapjax.vehicles.bat.flight.simulate_command`).  ``flapjax report
bat`` adds the camber study, a small Monte Carlo and the force-over-the-cycle
figure.  The vehicle's modules are imported inside the commands, so that
registering them loads no JAX.
"""

from __future__ import annotations

from flapjax import outputs
from flapjax.outputs import Command, option, output_file, positive_int, progress_bar
from flapjax.text import dumps as strict_dumps
from flapjax.text import table

CHUNK = 50


def run_monte_carlo(vehicle, samples, seed, cycle_samples, desc):
    import jax

    from flapjax.vehicles.bat.studies import monte_carlo

    bar = progress_bar(samples, desc, "draw")
    with bar:
        bar.stage("tracing and compiling the vmapped average")
        return monte_carlo(vehicle, samples, jax.random.PRNGKey(seed), n_samples=cycle_samples,
                           chunk=CHUNK, progress=bar.set)


def mc_rows(result):
    from flapjax.vehicles.bat.studies import WRENCH_NAMES

    rows = []
    for name in WRENCH_NAMES:
        label, unit = name.rsplit("_", 1)
        rows.append((label, result["mean"][name], result["std"][name], unit.replace("Nm", "N·m")))
    return rows


def cmd_montecarlo(args):
    if args.samples < 2:
        raise ValueError(f"--samples must be at least 2, got {args.samples}")
    from flapjax.vehicles.registry import get

    v = get("bat")
    r = run_monte_carlo(v, args.samples, args.seed, args.cycle_samples, "bat montecarlo")
    if args.json:
        print(strict_dumps({"vehicle": "bat", **{k: x for k, x in r.items() if k != "wrenches"},
                          "wrenches": r["wrenches"].tolist()}))
        return 0
    inp = r["inputs"]
    print(f"bat: {r['n']} draws, level flight at {inp['flight_speed_m_s']:.2f} m/s; marker noise "
          f"{inp['marker_noise_m'] * 100:.3f} cm, flight speed ±{inp['flight_speed_sd_m_s']:.2f} "
          f"m/s, A, B, C ±{inp['coefficient_sd']:.0%} (one standard deviation)")
    print(table(["cycle average", "mean", "std", "unit"], mc_rows(r)))
    return 0


def cmd_simulate(args):
    if args.strips is not None:
        raise ValueError(f"--strips {args.strips}: the bat's strips are its wing segments, "
                         "set by its kinematics")
    if args.plot is not None:  # before any import or computation
        args.plot = output_file(args.plot, "--plot")
    from flapjax.vehicles.registry import get

    try:
        from flapjax.vehicles.bat.flight import simulate_command
    except ModuleNotFoundError:
        raise ValueError("the bat's free flight (flapjax.vehicles.bat.flight) is not available "
                         "in this build") from None
    return simulate_command(args, get(args.vehicle), outputs.save_figure)


def report_section(vehicle, out_dir, args):
    """Camber study, a small Monte Carlo and the forces figure: ``(summary, files, text)``."""
    from flapjax.vehicles.bat.figures import forces_figure
    from flapjax.vehicles.bat.studies import camber_study

    study = camber_study(vehicle, n_samples=min(args.samples, 64))
    mc = run_monte_carlo(vehicle, 20, 0, min(args.samples, 32), "bat montecarlo (20 draws)")
    files = [outputs.save_figure(forces_figure(vehicle), out_dir / "cycle_forces.png")]
    summary = {"camber": study, "monte_carlo": {k: x for k, x in mc.items() if k != "wrenches"}}
    files.append(outputs.write_json(out_dir / "bat.json", summary))
    text = (f"camber: lift {study['with_camber']['lift_N']:.4f} N vs "
            f"{study['without_camber']['lift_N']:.4f} N flat "
            f"(+{study['lift_increase_fraction']:.1%})\n"
            f"Monte Carlo (20 draws): lift {mc['mean']['Fz_N']:.4f} ± {mc['std']['Fz_N']:.4f} N, "
            f"thrust {mc['mean']['Fx_N']:.4f} ± {mc['std']['Fx_N']:.4f} N")
    return summary, files, text


COMMANDS = (Command("montecarlo", "Monte Carlo spread of the cycle-averaged forces",
                    cmd_montecarlo, (
                        option("--samples", type=positive_int, default=100,
                               help="Monte Carlo draws, count (default 100)"),
                        option("--seed", type=int, default=0, help="random seed (default 0)"),
                        option("--cycle-samples", type=positive_int, default=32,
                               help="quadrature samples per wingbeat, count (default 32)"),
                        outputs.JSON_OPTION)),)
CONTROLLERS = ("none",)  # level flight, open loop
HANDLERS = {"simulate": cmd_simulate, "report": report_section}
