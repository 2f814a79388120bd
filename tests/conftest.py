import os

os.environ.setdefault("MPLBACKEND", "Agg")

import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_rank_promotion", "raise")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import flapjax  # noqa: E402


@pytest.fixture(scope="session")
def hawkmoth():
    return flapjax.vehicle("hawkmoth")


@pytest.fixture(scope="session")
def trim(hawkmoth):
    """The hawkmoth's default hover trim."""
    return flapjax.hover_trim(hawkmoth)


@pytest.fixture(scope="session")
def hawkmoth20():
    return flapjax.vehicle("hawkmoth", n_strips=20)


def central_jacobian(f, x, h):
    """Float64 central differences, step ``h[j]`` per column."""
    x = np.asarray(x, dtype=float)
    cols = []
    for j in range(x.size):
        e = np.zeros_like(x)
        e[j] = h[j]
        cols.append((np.asarray(f(x + e)) - np.asarray(f(x - e))) / (2 * h[j]))
    return np.stack(cols, axis=-1)
