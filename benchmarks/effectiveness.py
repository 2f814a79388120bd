"""Benchmark: the hawkmoth's 6 × 12 effectiveness matrix and a 10⁴-point sweep.

flapjax's jitted paths (after a warm-up call, so compile time is reported
apart) against a straightforward vectorised NumPy implementation of the same
model with central differences, in the same run, at the same discretisation:
256 uniform samples per wingbeat, 20 strips per wing.  A second flapjax line
uses the default Gauss rule at 64 samples, which is more accurate than 256
uniform samples for this model (see tests/test_averaging.py).

    python benchmarks/effectiveness.py [--points 10000] [--baseline-points 100]

The sweeps run over every local device (one per core on CPU, flapjax's
default; ``FLAPJAX_CPU_DEVICES=1`` for one) and, for comparison in the same
run, on one device.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))

import jax  # noqa: E402
from numpy_baseline import NumpyHawkmoth  # noqa: E402
from timing import best_of  # noqa: E402

import flapjax  # noqa: E402
from flapjax.analysis.averaging import rule_for  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=10_000)
    ap.add_argument("--baseline-points", type=int, default=100)
    ap.add_argument("--chunk", type=int, default=None,
                    help="rows per vectorised step (default: flapjax's, 1 on CPU)")
    args = ap.parse_args()

    v = flapjax.vehicle("hawkmoth", n_strips=20)
    u0 = np.asarray(v.controls.nominal)
    n, method = 256, "trapezoid"
    phase, weight = rule_for(v, n, method)
    base = NumpyHawkmoth(v, phase, weight)
    h = 1e-5 * v.controls.scale()

    # same model: the baseline reproduces flapjax's averages
    w_np = base.averaged_wrench(u0)
    w_fj = np.asarray(flapjax.averaged_wrench(v, u0, n, method=method))
    agree = np.abs(w_np - w_fj).max() / np.abs(w_fj).max()

    print(f"jax {jax.__version__}, devices {jax.devices()}, float64")
    print(f"hawkmoth, {n} samples/beat ({method}), {v.wing.n_strips} strips/wing")
    print(f"NumPy baseline agrees with flapjax to {agree:.1e} (relative)")

    t0 = time.perf_counter()
    eff = flapjax.control_effectiveness(v, u0, n, method=method)
    compile_eff = time.perf_counter() - t0
    t_eff = best_of(lambda: flapjax.control_effectiveness(v, u0, n, method=method).matrix,
                    repeat=7, number=20)
    t_np_eff = best_of(lambda: base.effectiveness(u0, h), repeat=3)
    fd_err = np.abs(base.effectiveness(u0, h) - eff.matrix).max() / np.abs(eff.matrix).max()
    print()
    print("6 x 12 effectiveness matrix")
    print(f"  flapjax compile+first call     {compile_eff * 1e3:9.1f} ms")
    print(f"  flapjax jitted (jvp per param) {t_eff * 1e3:9.3f} ms")
    print(f"  NumPy central differences      {t_np_eff * 1e3:9.3f} ms")
    print(f"  ratio NumPy / flapjax          {t_np_eff / t_eff:9.1f} x")
    print(f"  max |B_fd - B_jvp| / max|B|    {fd_err:9.1e}")

    rng = np.random.default_rng(0)
    lo, hi = np.asarray(v.controls.ranges).T
    us = rng.uniform(lo, hi, (args.points, u0.size))
    t0 = time.perf_counter()
    flapjax.sweep_batch(v, us[:256], n, chunk=args.chunk, method=method)
    compile_sweep = time.perf_counter() - t0
    t_sweep = best_of(lambda: flapjax.sweep_batch(v, us, n, chunk=args.chunk, method=method),
                      repeat=3)
    nb = args.baseline_points
    t_np_sweep = best_of(lambda: [base.averaged_wrench(x) for x in us[:nb]], repeat=2) / nb
    print()
    print(f"random sweep, {args.points} points over the published ranges")
    print(f"  flapjax compile+first chunk    {compile_sweep:9.2f} s")
    print(f"  flapjax                        {args.points / t_sweep:9.0f} averages/s")
    print(f"  NumPy (per point, {nb} points)  {1 / t_np_sweep:9.0f} averages/s")
    print(f"  ratio                          {t_np_sweep * args.points / t_sweep:9.1f} x")

    ng = 64
    flapjax.sweep_batch(v, us[:256], ng, chunk=args.chunk)
    t_g = best_of(lambda: flapjax.sweep_batch(v, us, ng, chunk=args.chunk), repeat=3)
    flapjax.sweep_batch(v, us[:256], ng, chunk=args.chunk, devices=())
    t_g1 = best_of(lambda: flapjax.sweep_batch(v, us, ng, chunk=args.chunk, devices=()),
                   repeat=3)
    flapjax.control_effectiveness(v, u0, ng)
    t_ge = best_of(lambda: flapjax.control_effectiveness(v, u0, ng).matrix, repeat=7, number=20)
    print()
    print(f"default Gauss rule, {ng} samples/beat (error < 1e-11 relative for this model)")
    print(f"  effectiveness matrix           {t_ge * 1e3:9.3f} ms")
    print(f"  sweep, {len(jax.local_devices())} devices (the default)     "
          f"{args.points / t_g:9.0f} averages/s")
    print(f"  sweep, one device              {args.points / t_g1:9.0f} averages/s")


if __name__ == "__main__":
    main()
