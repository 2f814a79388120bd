"""Benchmark: cost per element of the float64 primitives a cycle average is made of.

Times each elementwise operation, jitted, on 2·10⁶ doubles after a warm-up and
prints nanoseconds per element beside NumPy's cost for the same operation.
It tells where the blade-element hot path spends its time: the transcendental
functions (sin, cos, atan2) against plain arithmetic.

    python benchmarks/primitives.py [--size N]
"""

from __future__ import annotations

import argparse

import jax
import jax.numpy as jnp
import numpy as np
from timing import best_of

OPS = {
    "add": (lambda x, y: x + y, np.add),
    "multiply-add": (lambda x, y: x * y + x, lambda x, y: x * y + x),
    "divide": (lambda x, y: x / (y + 2.0), lambda x, y: x / (y + 2.0)),
    "sqrt": (lambda x, y: jnp.sqrt(x), lambda x, y: np.sqrt(x)),
    "exp": (lambda x, y: jnp.exp(x), lambda x, y: np.exp(x)),
    "tanh": (lambda x, y: jnp.tanh(x), lambda x, y: np.tanh(x)),
    "sin": (lambda x, y: jnp.sin(x), lambda x, y: np.sin(x)),
    "cos": (lambda x, y: jnp.cos(x), lambda x, y: np.cos(x)),
    "sin + cos": (lambda x, y: jnp.sin(x) + jnp.cos(x), lambda x, y: np.sin(x) + np.cos(x)),
    "atan2": (lambda x, y: jnp.arctan2(y, x), lambda x, y: np.arctan2(y, x)),
}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=2_000_000)
    args = ap.parse_args(argv)
    jax.config.update("jax_enable_x64", True)
    rng = np.random.default_rng(0)
    x_np, y_np = 3.0 * rng.random(args.size), 3.0 * rng.random(args.size) - 1.5
    x, y = jnp.asarray(x_np), jnp.asarray(y_np)
    print(f"jax {jax.__version__}, {jax.devices()[0].platform}, float64, {args.size} elements")
    print(f"{'operation':14s} {'XLA ns/elem':>12s} {'NumPy ns/elem':>14s}")
    for name, (f_jax, f_np) in OPS.items():
        g = jax.jit(f_jax)
        g(x, y).block_until_ready()
        t_jax = best_of(lambda g=g: g(x, y)) / args.size * 1e9
        t_np = best_of(lambda f=f_np: f(x_np, y_np)) / args.size * 1e9
        print(f"{name:14s} {t_jax:12.2f} {t_np:14.2f}")


if __name__ == "__main__":
    main()
