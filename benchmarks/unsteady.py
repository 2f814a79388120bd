"""Quasi-steady against unsteady strips (:mod:`flapjax.aero.unsteady`), side by side, with cost.

Per flapper (hawkmoth, RoboBee, split-cycle MAV): the mean wrench at the nominal
controls, the dominant effectiveness entries, the hover trim, and the time of an
average, an effectiveness matrix and 1 s of open-loop flight (after a warm-up call,
same process); with ``--modes`` also the hover modes (the averaged linear model at the
trim) and the Floquet multipliers of the hover's periodic orbit, whose state carries the
wake states of the unsteady strips.  For the hawkmoth also the two ways of meeting the fitted lift
curve (``Wagner(lift="fitted")`` and ``"attached"``).  The samara: the hover
eigenvalues of the blade-element spinning vehicle, quasi-steady and unsteady, beside
the lumped model's.

    python benchmarks/unsteady.py [--vehicles hawkmoth robobee split_cycle_mav] [--samara]
        [--strips N] [--no-flight] [--no-trim] [--modes]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import flapjax
from flapjax.aero.unsteady import Wagner

ROWS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")


def timed(f, repeat: int = 1):
    """``(result, warm seconds)``: one call to compile, then the best of ``repeat``."""
    out = f()
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t)
    return out, best


def dominant(matrix, names, k=4):
    """The ``k`` largest entries, each relative to its unit group's largest (forces, moments)."""
    m = np.asarray(matrix)
    out = []
    for rows in (slice(0, 3), slice(3, 6)):
        block = m[rows]
        flat = np.argsort(-np.abs(block), axis=None)[:k // 2]
        for i in flat:
            r, c = np.unravel_index(i, block.shape)
            out.append(f"d{ROWS[rows.start + r]}/d{names[c]}={block[r, c]:+.4g}")
    return out


def modes_row(v, trim):
    """The averaged linear model's eigenvalues at ``trim`` (largest real part first) and the
    Floquet multipliers of the hover orbit started there (largest modulus first)."""
    lin = flapjax.linearize(v, trim)
    ev = np.linalg.eigvals(np.asarray(lin.A))
    out = {"eigenvalues": ev[np.argsort(-ev.real)]}
    # the orbit closes six rigid rates: a vehicle whose trim frees fewer inputs frees them all
    free = None if len(trim.free) >= 3 else v.controls.names
    try:
        orbit = flapjax.periodic_orbit(v, trim.u, attitude_wb=trim.attitude_wb, free=free)
        mu = np.asarray(orbit.multipliers)
        out["multipliers"] = mu[np.argsort(-np.abs(mu))]
    except Exception as err:  # an orbit that does not close is a result, not a crash
        out["multipliers"] = f"failed: {type(err).__name__}: {str(err)[:160]}"
    return out


def vehicle_rows(name, strips, flight, trim, modes=False):
    kw = {} if strips is None else {"n_strips": strips}
    out = {}
    for label, unsteady in (("quasi-steady", False), ("unsteady", True)):
        v = flapjax.vehicle(name, unsteady=unsteady, **kw)
        wrench, t_avg = timed(lambda v=v: np.asarray(flapjax.averaged_wrench(v)))
        eff, t_eff = timed(lambda v=v: flapjax.control_effectiveness(v))
        row = {"wrench": wrench, "t_avg": t_avg, "eff": eff, "t_eff": t_eff}
        if flight:
            run = lambda v=v: flapjax.simulate(v, t1=1.0, saves_per_interval=1)
            tr, row["t_fly"] = timed(run)
            row["z_1s"] = float(np.asarray(tr.y)[-1, 2])
        if trim:
            try:
                tr, row["t_trim"] = timed(lambda v=v: flapjax.hover_trim(v))
                x = np.asarray(tr.x).tolist()
                row["trim"] = {k: round(xi, 6) for k, xi in zip(tr.free, x, strict=True)}
            except Exception as err:  # a trim that fails is a result, not a crash
                row["trim"] = f"failed: {type(err).__name__}: {str(err)[:160]}"
            else:
                if modes:
                    row.update(modes_row(v, tr))
        out[label] = row
    return out


def print_vehicle(name, rows):
    print(f"\n== {name} ==")
    for label, row in rows.items():
        w = row["wrench"]
        print(f"  {label:13s} mean wrench (N, N·m): " + " ".join(f"{x:+.5g}" for x in w))
        print(f"  {'':13s} effectiveness (dominant): "
              + ", ".join(dominant(row["eff"].matrix, row["eff"].inputs)))
        if "trim" in row:
            print(f"  {'':13s} trim: {row['trim']}")
        if "eigenvalues" in row:
            ev, mu = row["eigenvalues"], row["multipliers"]
            print(f"  {'':13s} hover eigenvalues (1/s): "
                  + ", ".join(f"{z.real:+.3f}{z.imag:+.3f}j" for z in ev[:4]) + f" ({len(ev)} in all)")
            print(f"  {'':13s} Floquet |mu|: " + (mu if isinstance(mu, str) else
                  ", ".join(f"{abs(z):.4f}" for z in mu[:4]) + f" ({len(mu)} in all)"))
        cost = f"average {row['t_avg']:.3g} s, effectiveness {row['t_eff']:.3g} s"
        if "t_fly" in row:
            cost += f", 1 s flight {row['t_fly']:.3g} s (z(1 s) = {row['z_1s']:+.4g} m)"
        if "t_trim" in row:
            cost += f", trim {row['t_trim']:.3g} s"
        print(f"  {'':13s} cost (warm): {cost}")
    qs, us = rows["quasi-steady"], rows["unsteady"]
    print(f"  unsteady / quasi-steady mean Fz: {us['wrench'][2] / qs['wrench'][2]:.4f}; cost ratio "
          f"average {us['t_avg'] / qs['t_avg']:.1f}×, effectiveness {us['t_eff'] / qs['t_eff']:.1f}×"
          + (f", flight {us['t_fly'] / qs['t_fly']:.1f}×" if "t_fly" in us else ""))


def lift_modes(strips):
    kw = {} if strips is None else {"n_strips": strips}
    print("\n== hawkmoth: how the lag meets the fitted lift curve ==")
    base = float(np.asarray(flapjax.averaged_wrench(flapjax.vehicle("hawkmoth", **kw)))[2])
    for lift in ("fitted", "attached"):
        v = flapjax.vehicle("hawkmoth", unsteady=Wagner(lift=lift), **kw)
        fz = float(np.asarray(flapjax.averaged_wrench(v))[2])
        print(f"  Wagner(lift={lift!r}): mean Fz {fz:.6g} N ({fz / base:.4f} × quasi-steady)")
    v = flapjax.vehicle("hawkmoth", unsteady=Wagner(apparent_mass=False), **kw)
    fz = float(np.asarray(flapjax.averaged_wrench(v))[2])
    print(f"  Wagner(apparent_mass=False): mean Fz {fz:.6g} N ({fz / base:.4f} × quasi-steady)")


def samara_modes():
    from flapjax.vehicles import samara

    np.set_printoptions(precision=4, suppress=True, linewidth=140)
    print("\n== samara hover eigenvalues (1/s, largest real part first) ==")
    lumped = samara.lumped_modes()
    print(f"  lumped model:           {lumped}")
    for label, unsteady in (("blade element, QS", False), ("blade element, unsteady", True)):
        t = time.perf_counter()
        m = samara.hover_modes(samara.spinning_vehicle(unsteady=unsteady))
        ev = m.eigenvalues
        print(f"  {label}: {ev[:9]} ({len(ev)} in all; {time.perf_counter() - t:.1f} s)")
        names = m.state_names
        a = m.A
        print(f"    A[omega_y, omega_y] = {a[names.index('omega_y'), names.index('omega_y')]:+.4g} /s, "
              f"A[omega_y, v_x] = {a[names.index('omega_y'), names.index('v_x')]:+.4g} /(m s)")
        damped = np.array(a)
        i = names.index("omega_y")
        damped[i, i] -= samara.lumped_span_damping()
        print(f"    with the lumped model's damping about the span (c / J_y = "
              f"{samara.lumped_span_damping():.4g} /s) on omega_y: largest real part "
              f"{np.linalg.eigvals(damped).real.max():+.3f} /s")
    print(f"  criterion: least-stable real part {m.eigenvalues[0].real:+.3f} /s against the "
          f"lumped {np.max(np.where(np.abs(lumped) > 1e-9, lumped.real, -np.inf)):+.3f} /s + 1 "
          "(the lumped model's zero, the |g| = 1 constraint, left out)")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--vehicles", nargs="*", default=["hawkmoth", "robobee", "split_cycle_mav"])
    ap.add_argument("--samara", action="store_true")
    ap.add_argument("--strips", type=int, default=None)
    ap.add_argument("--no-flight", action="store_true")
    ap.add_argument("--no-trim", action="store_true")
    ap.add_argument("--lift-modes", action="store_true")
    ap.add_argument("--modes", action="store_true", help="hover eigenvalues and Floquet multipliers")
    args = ap.parse_args()
    print("timings on this machine; contended CPUs inflate them")
    for name in args.vehicles:
        print_vehicle(name, vehicle_rows(name, args.strips, not args.no_flight, not args.no_trim,
                                         args.modes))
    if args.lift_modes:
        lift_modes(args.strips)
    if args.samara:
        samara_modes()


if __name__ == "__main__":
    main()
