"""The implicit-function-theorem adjoint of every flapjax solve, without a host callback.

Trim, the actuators' periodic steady state and every periodic-map fixed point are
differentiated by the implicit function theorem: at a root ``f(y*, θ) = 0``,
``dy*/dθ = −(∂f/∂y)⁻¹ ∂f/∂θ``.  optimistix's ``ImplicitAdjoint`` solves that
tangent system with ``lineax.linear_solve(throw=True)``, whose in-trace check is
a host callback; JAX never writes a program with a host callback to its
persistent compilation cache, so every derivative of a trim or a steady state
(effectiveness matrices, trims of vehicles with actuators, linearisations) would
compile again in each new process.  :class:`ImplicitAdjoint` is the same adjoint
without that check (lineax's ``throw=False``): a singular ``∂f/∂y`` gives
non-finite tangents from the factorisation, which the concrete entry points report.
"""

from __future__ import annotations

import functools

import equinox as eqx
import equinox.internal as eqxi
import jax
import jax.numpy as jnp
import jax.tree_util as jtu
import lineax as lx
import optimistix as optx


class ImplicitAdjoint(optx.ImplicitAdjoint):
    """``optx.ImplicitAdjoint`` whose tangent solve has no host callback (module docstring)."""

    def apply(self, primal_fn, rewrite_fn, inputs, tags):
        inputs = inputs + (functools.partial(eqxi.while_loop, kind="lax"),)
        return implicit_jvp(primal_fn, rewrite_fn, inputs, tags, self.linear_solver)


def implicit_jvp(fn_primal, fn_rewrite, inputs, tags, linear_solver):
    """``fn_primal(inputs) = (root, residual)`` with the root's tangents by the implicit
    function theorem on ``fn_rewrite(root, residual, inputs) = 0``."""
    root, residual = _implicit(fn_primal, fn_rewrite, inputs, tags, linear_solver)
    return root, jtu.tree_map(eqxi.nondifferentiable_backward, residual)


@eqx.filter_custom_jvp
def _implicit(fn_primal, fn_rewrite, inputs, tags, linear_solver):
    del fn_rewrite, tags, linear_solver
    return jtu.tree_map(jnp.asarray, fn_primal(inputs))


def _is_none(x):
    return x is None


def _for_jac(root, args):
    fn_rewrite, residual, inputs = args
    return fn_rewrite(root, residual, inputs)


@_implicit.def_jvp
def _implicit_jvp(primals, tangents):
    fn_primal, fn_rewrite, inputs, tags, linear_solver = primals
    t_inputs = tangents[2]
    no_tangent = jtu.tree_map(_is_none, t_inputs, is_leaf=_is_none)
    nondiff, diff = eqx.partition(inputs, no_tangent, is_leaf=_is_none)
    root, residual = implicit_jvp(fn_primal, fn_rewrite, inputs, tags, linear_solver)

    def for_jvp(d):
        return fn_rewrite(root, residual, eqx.combine(d, nondiff))

    operator = lx.JacobianLinearOperator(_for_jac, root, (fn_rewrite, residual, inputs), tags=tags)
    _, jvp_diff = jax.jvp(for_jvp, (diff,), (t_inputs,))
    # unchecked (a check on the tangent solve's result could not be transposed for
    # reverse mode); a singular ∂f/∂y gives non-finite tangents from the factorisation
    sol = lx.linear_solve(operator, jvp_diff, linear_solver, throw=False)
    t_root = jtu.tree_map(lambda x: -x, sol.value)
    t_residual = jax.custom_derivatives.zero_from_primal(residual, symbolic_zeros=True)
    return (root, residual), (t_root, t_residual)
