"""``flapjax study``: an analysis over a grid or a random design, written to a resumable zarr store.

``flapjax study VEHICLE --grid NAME=START:STOP:COUNT … --analysis wrench --out FILE`` or
``--random N --names NAME … [--range NAME=LO:HI …]``; values in SI (radians for
angles).  Grid axes may follow one ``--grid`` or each its own ``--grid`` (they add up;
a name given twice is refused).  ``--resume`` continues a store and is refused when
the store does not exist; ``--info FILE`` summarises one.
Several processes: ``--num-processes P --process-id I --coordinator HOST:PORT``
(or ``FLAPJAX_NUM_PROCESSES``, ``FLAPJAX_PROCESS_ID``, ``FLAPJAX_COORDINATOR``),
one command per process, all with the same arguments.  JAX is imported only
when the study runs.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

from flapjax.cli.common import CLIError, add_vehicle_arg, load_vehicle, positive_int, progress_bar
from flapjax.config import set_cpu_devices
from flapjax.text import dumps as strict_dumps
from flapjax.text import table

ANALYSES = ("wrench", "effectiveness", "trim")


def register(sub):
    p = sub.add_parser("study", help="an analysis over a grid or random design, into a zarr store")
    add_vehicle_arg(p)
    what = p.add_mutually_exclusive_group()
    what.add_argument("--grid", nargs="+", action="extend", default=None,
                      metavar="NAME=START:STOP:COUNT",
                      help="grid axes (SI, radians for angles): controls or preset parameters; "
                           "several axes after one --grid or each after its own (the full "
                           "product is run)")
    what.add_argument("--random", type=positive_int, default=None, metavar="N",
                      help="N random points over --names")
    what.add_argument("--info", type=Path, default=None, metavar="FILE",
                      help="summarise a study store: design, points done, failures")
    p.add_argument("--names", nargs="+", default=None, metavar="NAME",
                   help="variables of a random design")
    p.add_argument("--range", nargs="+", default=(), metavar="NAME=LO:HI", dest="ranges",
                   help="ranges of random variables (SI; default for controls: published range)")
    p.add_argument("--method", choices=("lhs", "uniform"), default="lhs",
                   help="random design: Latin hypercube or uniform (default lhs)")
    p.add_argument("--seed", type=int, default=0, help="random design seed (default 0)")
    p.add_argument("--analysis", choices=ANALYSES, default="wrench")
    p.add_argument("--free", nargs="+", default=None, metavar="NAME",
                   help="trim: free inputs (default: the preset's)")
    p.add_argument("--out", type=Path, default=None, metavar="FILE", help="zarr store to write")
    p.add_argument("--resume", action="store_true",
                   help="continue an existing store (refused if --out does not exist)")
    p.add_argument("--chunk", type=positive_int, default=None,
                   help="points per committed chunk (default: measured, see README)")
    p.add_argument("--cpu-devices", type=positive_int, default=None, metavar="N",
                   help="split the host CPU into N JAX devices (default: one per core; "
                        "env FLAPJAX_CPU_DEVICES)")
    p.add_argument("--num-processes", type=positive_int, default=None,
                   help="processes sharing the study (env FLAPJAX_NUM_PROCESSES)")
    p.add_argument("--process-id", type=int, default=None,
                   help="this process's index, 0 … P-1 (env FLAPJAX_PROCESS_ID)")
    p.add_argument("--coordinator", default=None, metavar="HOST:PORT",
                   help="process 0's address (env FLAPJAX_COORDINATOR)")
    p.set_defaults(func=cmd_study)


def _pair(text: str, option: str):
    name, sep, spec = text.partition("=")
    lo, sep2, hi = spec.partition(":")
    try:
        if not (sep and sep2 and name):
            raise ValueError
        return name, (float(lo), float(hi))
    except ValueError:
        raise CLIError(f"{option} {text!r} must read NAME=LO:HI (SI)") from None


def _distributed(args) -> tuple[int, int, str | None]:
    env = os.environ
    n = args.num_processes or int(env.get("FLAPJAX_NUM_PROCESSES", "1"))
    pid = args.process_id if args.process_id is not None else int(env.get("FLAPJAX_PROCESS_ID", "0"))
    coord = args.coordinator or env.get("FLAPJAX_COORDINATOR")
    if n > 1 and not coord:
        raise CLIError("--num-processes > 1 needs --coordinator HOST:PORT (process 0's address)")
    if not 0 <= pid < n:
        raise CLIError(f"--process-id {pid} must lie in 0 … {n - 1}")
    return n, pid, coord


def _design(args, vehicle):
    from flapjax.study.design import grid, parse_axis, random_design

    if args.grid is not None:
        axes = {}
        for text in args.grid:
            name, values = parse_axis(text)
            if name in axes:
                raise CLIError(f"--grid names {name} twice")
            axes[name] = values
        return grid(**axes)
    if not args.names:
        raise CLIError("--random needs --names NAME …")
    ranges = dict(_pair(t, "--range") for t in args.ranges)
    return random_design(vehicle, args.random, names=args.names, key=args.seed,
                         method=args.method, ranges=ranges)


def cmd_study(args):
    if args.info is not None:
        return _info(args.info, args.json)
    if args.grid is None and args.random is None:
        raise CLIError("give --grid NAME=START:STOP:COUNT …, --random N --names …, or --info FILE")
    if args.out is None:
        raise CLIError("--out FILE is required (the zarr store to write)")
    if args.out.exists() and not args.resume:
        raise CLIError(f"--out {args.out}: exists; add --resume to continue it")
    if args.resume and not args.out.exists():
        raise CLIError(f"--resume: no study store at {args.out} to continue (drop --resume to "
                       "start a new one)")
    if not args.out.parent.is_dir():
        raise CLIError(f"--out {args.out}: folder {args.out.parent} does not exist")
    n_proc, pid, coord = _distributed(args)
    if args.cpu_devices and not set_cpu_devices(args.cpu_devices):
        raise CLIError(f"--cpu-devices {args.cpu_devices}: JAX has already started its devices")
    if n_proc > 1:
        import jax

        jax.distributed.initialize(coordinator_address=coord, num_processes=n_proc, process_id=pid)
    from flapjax.study.run import study

    v = load_vehicle(args)
    design = _design(args, v)
    with progress_bar(design.size, f"{v.name} {args.analysis} study", "pt") as bar:
        bar.stage("compiling, then chunks")
        ds = study(v, design, args.analysis, out=args.out, chunk=args.chunk, resume=args.resume,
                   n_samples=args.samples, free=args.free,
                   progress=lambda done, total: bar.set(done))
        bar.set(design.size)
    if pid == 0:
        _print(_summary(ds, args.out), args.json)
    return 0


def _summary(ds, path):
    from flapjax.study.dataset import summary

    return {"file": str(path), **summary(ds)}


def _info(path: Path, as_json: bool):
    if not path.exists():
        raise CLIError(f"--info {path}: no such file")
    from flapjax.study.run import open_study

    _print(_summary(open_study(path), path), as_json)
    return 0


def _print(doc: dict, as_json: bool) -> None:
    if as_json:
        print(strict_dumps(doc, indent=2))
        return
    rows = [(k, json.dumps(v) if isinstance(v, (dict, list)) else v) for k, v in doc.items()
            if k != "coordinates"]
    print(table(["field", "value"], rows))
    coords = [(n, c["units"], f"{c['min']:.6g}", f"{c['max']:.6g}")
              for n, c in doc["coordinates"].items()]
    print(table(["variable", "unit (SI)", "min", "max"], coords))
    sys.stdout.flush()
