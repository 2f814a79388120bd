"""Benchmark: the bat's Monte Carlo of the cycle-averaged wrench, vmapped vs a Python loop.

Both run the same jitted function of one draw (series sampled, marker noise
added, refitted; flight speed and A, B, C perturbed; the cycle average in level
flight): once ``jax.vmap``-ed over all draws in one call, once called draw by
draw from Python.  Compilation is timed apart (first call); then the best of
a few repeats.  The draws agree to round-off.

    python benchmarks/bat.py [--draws 100] [--samples 32]
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))

import equinox as eqx  # noqa: E402
import jax  # noqa: E402
from timing import best_of, timed_first  # noqa: E402

import flapjax  # noqa: E402
from flapjax.vehicles.bat.studies import sample_wrenches  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=100)
    ap.add_argument("--samples", type=int, default=32, help="quadrature samples per wingbeat")
    args = ap.parse_args(argv)
    v = flapjax.vehicle("bat")
    keys = jax.random.split(jax.random.PRNGKey(0), args.draws)
    batch = eqx.filter_jit(lambda k: sample_wrenches(v, k, None, args.samples))
    one = eqx.filter_jit(lambda k: sample_wrenches(v, k[None], None, args.samples)[0])

    t_batch0, w_batch = timed_first(lambda: batch(keys))
    t_one0, _ = timed_first(lambda: one(keys[0]))
    loop = lambda: np.stack([np.asarray(one(k)) for k in keys])  # noqa: E731
    w_loop = loop()
    t_batch = best_of(lambda: batch(keys), repeat=3)
    t_loop = best_of(loop, repeat=3)
    err = float(np.abs(np.asarray(w_batch) - w_loop).max())
    print(f"bat Monte Carlo, {args.draws} draws, {args.samples} samples per wingbeat, "
          f"{jax.devices()[0].platform}")
    print(f"  compile: vmapped {t_batch0:.2f} s, one draw {t_one0:.2f} s")
    print(f"  vmapped, one call : {t_batch * 1e3:9.2f} ms")
    print(f"  Python loop       : {t_loop * 1e3:9.2f} ms  ({t_loop / args.draws * 1e3:.3f} ms/draw)")
    print(f"  ratio loop / vmapped: {t_loop / t_batch:.2f}x; max |difference| {err:.2e} N")


if __name__ == "__main__":
    main()
