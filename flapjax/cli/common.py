"""What every command group shares: the vehicle argument, loading a preset, a progress bar."""

from __future__ import annotations

from flapjax.vehicles import registry


def add_vehicle_arg(p, default="hawkmoth"):
    p.add_argument("vehicle", nargs="?", default=default, help=f"preset name (default {default})")
    p.add_argument("--strips", type=int, default=None, help="strips per wing (preset default)")
    p.add_argument("--samples", type=int, default=128, help="quadrature samples per wingbeat")
    p.add_argument("--json", action="store_true", help="print a JSON document in SI units")


def load_vehicle(args):
    kwargs = {} if args.strips is None else {"n_strips": args.strips}
    return registry.get(args.vehicle, **kwargs)


def progress_bar(total, desc):
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="pt", leave=False, dynamic_ncols=True,
                disable=None)
