"""Compiled programs can be kept in JAX's persistent compilation cache: no host callbacks.

JAX never writes a program that calls back to the host (``eqx.error_if``, diffrax's
and lineax's ``throw=True`` checks, ``jax.debug.callback``).  Checks inside an
analysis are guards (:func:`flapjax.status.guard`): NaN by default, an error
naming the cause when a concrete call recomputes with the guards raising.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import flapjax
from flapjax import status as st
from flapjax.analysis import averaging, dispatch, effectiveness


def _callbacks(fn, vehicle, *args, static=()):
    arrays, structure, _ = dispatch._flatten(vehicle)
    text = dispatch._jitted(fn, structure, static).lower(arrays, *args).as_text()
    return text.count("callback")


def test_a_guard_is_nan_by_default_and_an_error_when_raising():
    x = jnp.arange(3.0)
    f = lambda x: st.guard(x, x[0] < 0, "x must start non-negative")
    assert np.all(np.isfinite(jax.jit(f)(x)))
    assert np.all(np.isnan(jax.jit(f)(-x - 1)))
    assert "callback" not in jax.jit(f).lower(x).as_text()
    with st.raising(), pytest.raises(Exception, match="x must start non-negative"):
        jax.block_until_ready(jax.jit(lambda x: f(x) + 0)(-x - 1))
    g = lambda x: st.guard_residual(x, x - 1.0, 1e-9, "the balance", "try again")
    assert np.all(np.isnan(jax.jit(g)(x)))
    with st.raising(), pytest.raises(Exception, match=r"the balance did not converge: residual ~"):
        jax.block_until_ready(eqx.filter_jit(lambda x: g(x) + 0)(x))


@pytest.mark.slow
def test_averages_and_their_derivatives_compile_without_host_callbacks():
    """The split-cycle kinematics' validity check and the solves' adjoints are guards."""
    v = flapjax.vehicle("split_cycle_mav")
    u = v.controls.nominal
    static = (16, "auto")
    assert _callbacks(averaging._average, v, u, None, None, static=static) == 0
    assert _callbacks(effectiveness._effectiveness, v, u, None, None, static=static) == 0


@pytest.mark.slow
def test_actuated_and_inflow_averages_compile_without_host_callbacks():
    """The RoboBee's steady state (shooting, its implicit derivatives) and the samara's
    momentum inflow: their effectiveness matrices are cacheable programs."""
    for name in ("robobee", "samara"):
        v = flapjax.vehicle(name)
        u = v.controls.nominal
        assert _callbacks(effectiveness._effectiveness, v, u, None, None,
                          static=(16, "auto")) == 0, name


@pytest.mark.slow
def test_a_failed_steady_state_inside_an_average_is_named(monkeypatch):
    """A steady state that does not close poisons the average; the concrete call names it.

    (No Newton step: the start does not close; the rule is one no other test compiles,
    so the program is traced here.)"""
    import functools

    from flapjax.analysis import steady_state

    v = flapjax.vehicle("robobee")
    monkeypatch.setattr(steady_state, "solve_steady_state",
                        functools.partial(steady_state.solve_steady_state, newton_steps=0))
    with pytest.raises(Exception, match=r"actuator periodic steady state did not converge: "
                                        r"residual ~ 1e"):
        flapjax.averaged_wrench(v, n_samples=11)
