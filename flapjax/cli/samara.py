"""Samara commands: ``stability`` (rotor coefficients, derivatives, hover, passive stability).

``flapjax simulate samara --controller ndi [--duration S] [--step M] [--plot FILE] [--json]``
is served by :func:`cmd_simulate`, dispatched from the ``simulate`` command of
:mod:`flapjax.cli.flight`: the full spinning model hovers at 1 m under the
NDI/INDI controller and the lateral reference steps by ``--step`` metres in x
at t = 1 s.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from flapjax import report as rp


def register(sub):
    p = sub.add_parser("stability", help="samara rotor coefficients, derivatives and stability")
    p.add_argument("vehicle", nargs="?", default="samara", help="preset name (only samara)")
    p.add_argument("--json", action="store_true", help="print a JSON document in SI units")
    p.add_argument("--plot", type=Path, default=None, help="write the stability maps here")
    p.set_defaults(func=cmd_stability)


def stability_doc():
    from flapjax.vehicles import samara

    v = samara.vehicle()
    prm = samara.flight_parameters()
    base = {k: float(x) for k, x in prm.reduced().items()}
    red = np.asarray(samara.reduced_linear_model(**base).eigenvalues())
    dd = np.asarray(samara.reduced_linear_model(**base, drag_dominated=True).eigenvalues())
    _, full = samara.full_linearisation(prm)
    ct0, cq0 = samara.rotor_coefficients(inflow=False)
    cplx = lambda z: [[float(np.real(x)), float(np.imag(x))] for x in z]
    return v, base, {
        "vehicle": v.name,
        "C_T": float(prm.C_T), "C_Q": float(prm.C_Q), "C_T_no_inflow": ct0, "C_Q_no_inflow": cq0,
        "C_T_published": samara.PUBLISHED["C_T"], "C_Q_published": samara.PUBLISHED["C_Q"],
        "units": {"C_T": "N*s^2/rad^2", "C_Q": "N*m*s^2/rad^2", "b": "N*s/m", "b_z": "N*s/m",
                  "c": "N*m*s/rad", "kappa": "N*s^2/rad", "l_cp": "m", "Omega": "rad/s",
                  "I_d": "kg*m^2", "I_z": "kg*m^2", "m": "kg", "eigenvalues": "1/s"},
        "hover_spin_rate": float(-prm.hover_spin), "hover_thrust_each": float(prm.hover_thrust),
        "b_z": float(prm.b_z), "reduced_parameters": base,
        "passive_stability_closed_form": bool(samara.passive_stability(**base)),
        "eigenvalues_reduced": cplx(red), "eigenvalues_drag_dominated": cplx(dd),
        "eigenvalues_full_spinning_frame": cplx(full),
        "stable_reduced": bool(np.max(red.real) < 0),
        "stable_drag_dominated": bool(np.max(dd.real) < 0),
        "stable_full": bool(np.max(full.real) < 1e-12),
        "figures_of_merit_published": samara.figures_of_merit(),
    }


def cmd_stability(args):
    from flapjax.vehicles import samara

    if args.vehicle != "samara":
        raise ValueError(f"stability is defined for the samara only, got vehicle {args.vehicle!r}")
    v, base, doc = stability_doc()
    if args.plot is not None:
        from flapjax.vehicles.samara_dynamics import stability_figure

        maps = [
            samara.stability_map(base, "l_cp", np.linspace(-0.02, 0.05, 41), "Omega",
                                 -np.linspace(10.0, 60.0, 41)),
            samara.stability_map(base, "l_cp", np.linspace(-0.02, 0.05, 41), "kappa",
                                 np.linspace(-1e-3, 3e-3, 41)),
        ]
        rp.save_figure(stability_figure(maps), args.plot)
        doc["figure"] = str(args.plot)
    if args.json:
        print(json.dumps(doc, indent=2))
        return 0
    rows = [("C_T (BEMT, inflow)", doc["C_T"], doc["C_T"] / doc["C_T_published"]),
            ("C_Q (BEMT, inflow)", doc["C_Q"], doc["C_Q"] / doc["C_Q_published"]),
            ("C_T (no inflow)", doc["C_T_no_inflow"], doc["C_T_no_inflow"] / doc["C_T_published"]),
            ("C_Q (no inflow)", doc["C_Q_no_inflow"], doc["C_Q_no_inflow"] / doc["C_Q_published"])]
    print(rp.table(["coefficient", "value (SI)", "/ published"], rows))
    print(rp.table(["parameter", "value (SI)"], [(k, x) for k, x in base.items()]
                   + [("b_z", doc["b_z"]), ("hover |Omega| rad/s", doc["hover_spin_rate"]),
                      ("hover thrust each N", doc["hover_thrust_each"])]))
    for name in ("reduced", "drag_dominated", "full"):
        print(f"stable ({name}): {doc['stable_' + name]}")
    print(f"closed-form criterion (drag-dominated): {doc['passive_stability_closed_form']}")
    if args.plot is not None:
        print(f"figure: {args.plot}")
    return 0


SIM_DEFAULT_DURATION = 15.0  # s
SIM_ALTITUDE = 1.0  # m
SIM_T_STEP = 1.0  # s
SIM_SAVE_EVERY = 10  # control periods between saved samples in --json


def simulate_doc(duration=SIM_DEFAULT_DURATION, step=0.2, *, n_strips=None, progress=None):
    """Closed-loop step on the full spinning model: ``(run, metrics, document)`` in SI."""
    from flapjax.control import samara_ndi as ndi
    from flapjax.vehicles import samara

    for name, value in (("duration", duration), ("step", step)):
        if not np.isfinite(value):
            raise ValueError(f"--{name} must be finite, got {value}")
    if not duration > SIM_T_STEP:
        raise ValueError(f"--duration must exceed the step time {SIM_T_STEP:g} s, got {duration}")
    if step == 0.0:
        raise ValueError("--step must be non-zero (m)")
    v = samara.vehicle() if n_strips is None else samara.vehicle(n_strips=n_strips)
    prm = samara.flight_parameters(v, J=samara.spinning_inertia().diagonal())
    gains = ndi.NDIGains()
    run = ndi.lateral_step(prm, gains, altitude=SIM_ALTITUDE, step=(step, 0.0),
                           t_step=SIM_T_STEP, t_final=duration, chunk_s=1.0, progress=progress)
    metrics = ndi.step_metrics(run)
    k = slice(None, None, SIM_SAVE_EVERY)
    doc = {
        "vehicle": "samara", "controller": "ndi", "model": "full spinning model, component inertia",
        "duration_s": float(duration), "step_m": float(step), "t_step_s": SIM_T_STEP,
        "altitude_m": SIM_ALTITUDE, "gains": gains.to_dict(),
        "inertia_kg_m2": np.asarray(prm.J).tolist(),
        "hover_spin_rate_rad_s": float(-prm.hover_spin),
        "hover_thrust_each_N": float(prm.hover_thrust),
        "metrics": {key: (bool(x) if isinstance(x, (bool, np.bool_)) else float(x))
                    for key, x in metrics.items()},
        "units": {"t": "s", "position_w": "m", "thrusts": "N", "force": "N",
                  "tilt": "rad", "settling_time_s": "s, 2 % band"},
        "sample_dt_s": gains.dt * SIM_SAVE_EVERY,
        "t": run["t"][k].tolist(), "position_w": run["y"][k, 0:3].tolist(),
        "reference_w": run["reference"][k].tolist(), "thrusts": run["thrusts"][k].tolist(),
        "force": run["force"][k].tolist(), "tilt": ndi.tilt(run)[k].tolist(),
    }
    return run, metrics, doc


def cmd_simulate(args):
    """``simulate samara``: arguments of :mod:`flapjax.cli.flight` plus ``--step``."""
    from flapjax.cli.core import progress_bar

    controller = "ndi" if args.controller is None else args.controller
    if controller != "ndi":
        raise ValueError(f"samara: --controller must be ndi, got {controller!r}")
    duration = SIM_DEFAULT_DURATION if args.duration is None else float(args.duration)
    with progress_bar(round(duration * 1000), "samara simulate") as bar:
        def progress(done, total):
            bar.n = round(min(done, total) * 1000)
            bar.refresh()

        run, m, doc = simulate_doc(duration, float(args.step), n_strips=args.strips,
                                   progress=progress)
    if args.plot:
        rp.save_figure(step_figure(run), args.plot)
        doc["figure"] = str(args.plot)
    if args.json:
        print(json.dumps(doc))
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
    print(rp.table(["quantity", "value", "unit"], rows))
    if args.plot:
        print(f"figure: {args.plot}")
    return 0


def step_figure(run, title="samara: lateral step, NDI/INDI on the full spinning model"):
    """Position, altitude, tilt and propeller thrusts against time."""
    from flapjax.control import samara_ndi as ndi

    plt = rp._plt()
    t, y, ref = run["t"], run["y"], run["reference"]
    fig, axes = plt.subplots(4, 1, figsize=(7.0, 8.0), sharex=True)
    for k, lab in enumerate("xy"):
        axes[0].plot(t, y[:, k] * 1e3, label=lab)
        axes[0].plot(t, ref[:, k] * 1e3, "k--", lw=0.8)
    axes[0].set_ylabel("position (mm)")
    axes[0].legend()
    axes[1].plot(t, (y[:, 2] - ref[:, 2]) * 1e3)
    axes[1].set_ylabel("altitude error (mm)")
    axes[2].plot(t, np.degrees(ndi.tilt(run)))
    axes[2].set_ylabel("tilt (deg)")
    for k in range(2):
        axes[3].plot(t, run["thrusts"][:, k] * 1e3, lw=0.5, label=f"t_p,{k + 1}")
    axes[3].set_ylabel("thrust (mN)")
    axes[3].set_xlabel("t (s)")
    axes[3].legend()
    fig.suptitle(title)
    fig.tight_layout()
    return fig
