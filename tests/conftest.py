import os
import tempfile

os.environ.setdefault("MPLBACKEND", "Agg")
# JAX's persistent compilation cache (flapjax keeps programs that took >= 1 s to compile): the
# notebooks' kernels, the commands run in subprocesses and the other worker read a program one
# process of the run compiled instead of compiling it again, and a second run starts warm.
# FLAPJAX_CACHE_DIR (set by .ci/run) names another folder; an empty one gives a cold run.
os.environ.setdefault("FLAPJAX_CACHE_DIR", os.path.join(tempfile.gettempdir(), "flapjax-test-cache"))

import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_rank_promotion", "raise")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import flapjax  # noqa: E402

# Test files in the order xdist hands them out (``--dist loadfile``): the longest first, so
# that no worker is left alone with a long file at the end.  Measured cold, longest first;
# a file not named here follows them in its collection order.
LONGEST_FIRST = ("test_robobee.py", "test_parameters.py", "test_identify.py", "test_usage_readme.py",
                 "test_periodic.py", "test_notebooks.py",
                 "test_parts.py", "test_samara.py", "test_lagrangian.py", "test_split_cycle.py",
                 "test_split_cycle_loop.py", "test_bat.py", "test_fly.py", "test_simulate.py",
                 "test_trim.py",
                 "test_dynamics.py", "test_cli.py", "test_unsteady.py", "test_cache.py")


def pytest_collection_modifyitems(config, items):
    """One xdist group per test file (its module fixtures, and so its compiled functions, stay
    on one worker) and one per notebook (each runs in its own kernel); longest files first."""
    rank = {name: k for k, name in enumerate(LONGEST_FIRST)}
    for item in items:
        group = item.nodeid if item.get_closest_marker("notebook") else item.path.name
        item.add_marker(pytest.mark.xdist_group(group))
    # a stable sort keeps each file's tests together and in order
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))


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
