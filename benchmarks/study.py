"""Benchmark: ``flapjax.study`` throughput and peak memory, 10³ … 10⁵ (10⁶) points, 1/2/4 CPU devices.

Each configuration runs in a fresh subprocess (``XLA_FLAGS=--xla_force_host_platform_device_count=N``
must be set before JAX starts, and peak RSS is a per-process number): the
hawkmoth's averaged wrench at the default Gauss rule with 64 samples per
wingbeat over a Latin-hypercube design of ``phi_amp``, ``alpha_amp``,
``alpha0``, written to a zarr store in the default chunks.  A warm-up study of
one chunk compiles first, so the points/s are the steady state (compile time
printed apart); peak RSS is the child's ``ru_maxrss``.  In the same run: the
vectorised NumPy baseline (:mod:`numpy_baseline`, same model and rule, one
point at a time), the chunk size's effect (writes and commits against the
compute), and a design over physical parameters (``mass``, ``wing_length``:
each point's vehicle rebuilt inside the traced batch by the preset's
traceable builder) against the controls-only path, with its ratio to the
NumPy baseline of the same child.

    python benchmarks/study.py [--max-points 100000] [--devices 1 2 4]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SAMPLES = 64
NAMES = ("phi_amp", "alpha_amp", "alpha0")


def _child(points: int, chunk, param: bool) -> dict:
    import flapjax

    v = flapjax.vehicle("hawkmoth")
    names = NAMES + (("mass", "wing_length") if param else ())
    ranges = {"mass": (1.3e-3, 1.6e-3), "wing_length": (45e-3, 52e-3)} if param else None
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    # the warm-up compiles the program the timed study runs: a design of one whole chunk
    from flapjax.study.run import CPU_CHUNK

    warm = flapjax.random_design(v, min(points, chunk or CPU_CHUNK), names=names, key=1,
                                 ranges=ranges)
    with tempfile.TemporaryDirectory() as tmp:  # compiles, and loads zarr and xarray
        t0 = time.perf_counter()
        flapjax.study(v, warm, n_samples=SAMPLES, chunk=chunk, progress=False,
                      out=os.path.join(tmp, "warm.zarr"))
        compile_s = time.perf_counter() - t0
    design = flapjax.random_design(v, points, names=names, key=0, ranges=ranges)
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "s.zarr")
        t0 = time.perf_counter()
        ds = flapjax.study(v, design, out=out, n_samples=SAMPLES, chunk=chunk, progress=False)
        elapsed = time.perf_counter() - t0
        assert ds.attrs["points_done"] == points
        chunk = json.loads(ds.attrs["flapjax_study"])["chunk"]
        del ds
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    rate = float("nan")
    if points <= 100_000:  # the in-memory result grows with the points: after the peak is read
        t0 = time.perf_counter()
        flapjax.study(v, design, n_samples=SAMPLES, chunk=chunk, progress=False)
        rate = points / (time.perf_counter() - t0)
    return {"points": points, "points_per_s": points / elapsed, "in_memory_points_per_s": rate,
            "compile_s": compile_s, "rss_start_mb": rss0 / 1024, "peak_rss_mb": peak / 1024,
            "chunk": chunk, "numpy_points_per_s": numpy_rate(100, quiet=True)}


def run_child(points, devices, chunk=None, param=False) -> dict:
    env = {**os.environ, "XLA_FLAGS": f"--xla_force_host_platform_device_count={devices}"}
    env["PYTHONPATH"] = os.path.dirname(HERE) + os.pathsep + env.get("PYTHONPATH", "")
    argv = [sys.executable, __file__, "--child", str(points)]
    argv += ["--chunk", str(chunk)] if chunk else []
    argv += ["--param"] if param else []
    res = subprocess.run(argv, env=env, capture_output=True, text=True, check=False)
    if res.returncode:
        raise RuntimeError(res.stderr[-3000:])
    return {"devices": devices, **json.loads(res.stdout.strip().splitlines()[-1])}


def numpy_rate(n=200, quiet=False) -> float:
    """Points/s of the NumPy baseline (measured in every child too: the ratio pairs timings
    taken under the same machine load)."""
    sys.path.insert(0, HERE)
    from numpy_baseline import NumpyHawkmoth
    from timing import best_of

    import flapjax
    from flapjax.analysis.averaging import rule_for

    v = flapjax.vehicle("hawkmoth")
    base = NumpyHawkmoth(v, *rule_for(v, SAMPLES, "auto"))
    design = flapjax.random_design(v, n, names=NAMES, key=0)
    us = np.repeat(np.asarray(v.controls.nominal)[None], n, 0)
    us[:, [v.controls.index(k) for k in NAMES]] = design.points
    w_fj = flapjax.sweep_batch(v, us[:4], SAMPLES)
    agree = max(np.abs(base.averaged_wrench(u) - w).max() / np.abs(w).max()
                for u, w in zip(us[:4], w_fj, strict=True))
    t = best_of(lambda: [base.averaged_wrench(u) for u in us], repeat=2)
    if not quiet:
        print(f"NumPy baseline agrees with flapjax to {agree:.1e} (relative)")
    return n / t


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--child", type=int, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--param", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--chunk", type=int, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--max-points", type=int, default=100_000)
    ap.add_argument("--devices", type=int, nargs="+", default=[1, 2, 4])
    ap.add_argument("--skip-extras", action="store_true", help="only the scaling table")
    ap.add_argument("--param-only", action="store_true",
                    help="only the physical-parameter study (and its NumPy baseline)")
    args = ap.parse_args()
    if args.child is not None:
        print(json.dumps(_child(args.child, args.chunk, args.param)))
        return
    import jax

    print(f"jax {jax.__version__}, {os.cpu_count()} host cores, float64; hawkmoth wrench, "
          f"Gauss rule {SAMPLES} samples/beat, LHS over {', '.join(NAMES)}")
    if args.param_only:
        _param_line()
        return
    np_rate = numpy_rate()
    print(f"NumPy baseline: {np_rate:.0f} points/s here (one point at a time, vectorised over "
          "samples x strips), and in every child after its study\n")
    sizes = [n for n in (1_000, 10_000, 100_000, 1_000_000) if n <= args.max_points]
    print(f"{'points':>9} {'devices':>7} {'points/s':>9} {'no store':>9} {'NumPy':>7} "
          f"{'vs NumPy':>8} {'compile s':>9} {'peak RSS MB':>11}")
    rows = []
    for d in args.devices:
        for n in sizes:
            r = run_child(n, d)
            rows.append(r)
            print(f"{n:>9} {d:>7} {r['points_per_s']:>9.0f} {r['in_memory_points_per_s']:>9.0f} "
                  f"{r['numpy_points_per_s']:>7.0f} "
                  f"{r['points_per_s'] / r['numpy_points_per_s']:>7.1f}x {r['compile_s']:>9.1f} "
                  f"{r['peak_rss_mb']:>11.0f}", flush=True)
    for d in args.devices:
        mine = [r for r in rows if r["devices"] == d]
        if len(mine) > 1:
            lo, hi = mine[1] if len(mine) > 2 else mine[0], mine[-1]
            print(f"peak RSS {hi['points']} vs {lo['points']} points, {d} device(s): "
                  f"{hi['peak_rss_mb'] / lo['peak_rss_mb'] - 1:+.1%}")
    if args.skip_extras:
        return
    print("\nchunk size (points per commit), 20000 points, 1 device: store vs in memory")
    for c in (64, 256, 1024, 4096):
        r = run_child(20_000, 1, chunk=c)
        print(f"  chunk {c:>5}: {r['points_per_s']:>7.0f} points/s with the store, "
              f"{r['in_memory_points_per_s']:>7.0f} without, NumPy {r['numpy_points_per_s']:.0f}",
              flush=True)
    _param_line()


def _param_line():
    c = run_child(20_000, 1)
    r = run_child(20_000, 1, param=True)
    print(f"\nphysical parameters (mass, wing_length) in the design, 20000 points, 1 device: "
          f"{r['points_per_s']:.0f} points/s with the store, {r['in_memory_points_per_s']:.0f} "
          f"without (each point's vehicle rebuilt by the traced preset builder), "
          f"{r['in_memory_points_per_s'] / r['numpy_points_per_s']:.1f}x the NumPy baseline of "
          f"the same child ({r['numpy_points_per_s']:.0f} points/s); controls only, just before: "
          f"{c['points_per_s']:.0f} with the store, {c['in_memory_points_per_s']:.0f} without "
          f"(parameters / controls {r['in_memory_points_per_s'] / c['in_memory_points_per_s']:.2f})",
          flush=True)


if __name__ == "__main__":
    main()
