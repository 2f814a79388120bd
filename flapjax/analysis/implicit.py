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

A solver that ends on a root whose Jacobian it has evaluated (the evaluated
:class:`~flapjax.analysis.periodic_map.JacobianNewton`: ``jacobian_at_root``) hands
that matrix to the tangent solve.  ``∂f/∂y`` is then not formed again by pushing
the unknowns' tangents through ``f``: for a shooting map or a trim on an average,
that is one copy fewer of the whole map in every compiled derivative.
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


def _root_operator(fn_rewrite, root, residual, inputs, tags):
    """``∂f/∂y`` at the root as the solver left it, or ``None``.

    ``inputs`` and ``residual`` are optimistix's iterative solve's: ``inputs[1]`` the
    solver, ``residual[2]`` its final state (array leaves)."""
    solver = inputs[1] if isinstance(inputs, tuple) and len(inputs) > 2 else None
    take = getattr(solver, "jacobian_at_root", None)
    jac = None if take is None else take(residual[2])
    if jac is None:
        return None
    return lx.MatrixLinearOperator(_known_jacobian(jac, root, (fn_rewrite, residual, inputs)),
                                   tags)


@eqx.filter_custom_jvp
def _known_jacobian(jac, root, args):
    """``jac``, the solver's ``∂f/∂y`` at ``root``, as the value of ``jacfwd(_for_jac)(root,
    args)``.  The solver's state carries no tangents, so differentiating the tangent solve
    (a second derivative: a linearisation about a trim, differentiated) pushes them through
    ``∂f/∂y`` here, as the operator built from ``f`` would."""
    del root, args
    return jac


@_known_jacobian.def_jvp
def _known_jacobian_jvp(primals, tangents):
    jac, root, args = primals
    _, t_root, t_args = tangents
    no_tangent = jtu.tree_map(_is_none, t_args, is_leaf=_is_none)
    nondiff, diff = eqx.partition(args, no_tangent, is_leaf=_is_none)
    t_root = jtu.tree_map(jnp.zeros_like, root) if t_root is None else t_root

    def jacobian(r, d):
        return jax.jacfwd(_for_jac)(r, eqx.combine(d, nondiff))

    _, t_jac = jax.jvp(jacobian, (root, diff), (t_root, t_args))
    return jac, t_jac


@_implicit.def_jvp
def _implicit_jvp(primals, tangents):
    fn_primal, fn_rewrite, inputs, tags, linear_solver = primals
    t_inputs = tangents[2]
    no_tangent = jtu.tree_map(_is_none, t_inputs, is_leaf=_is_none)
    nondiff, diff = eqx.partition(inputs, no_tangent, is_leaf=_is_none)
    root, residual = implicit_jvp(fn_primal, fn_rewrite, inputs, tags, linear_solver)

    def for_jvp(d):
        return fn_rewrite(root, residual, eqx.combine(d, nondiff))

    operator = _root_operator(fn_rewrite, root, residual, inputs, tags)
    if operator is None:
        operator = lx.JacobianLinearOperator(_for_jac, root, (fn_rewrite, residual, inputs),
                                             tags=tags)
    _, jvp_diff = jax.jvp(for_jvp, (diff,), (t_inputs,))
    # unchecked (a check on the tangent solve's result could not be transposed for
    # reverse mode); a singular ∂f/∂y gives non-finite tangents from the factorisation
    sol = lx.linear_solve(operator, jvp_diff, linear_solver, throw=False)
    t_root = jtu.tree_map(lambda x: -x, sol.value)
    t_residual = jax.custom_derivatives.zero_from_primal(residual, symbolic_zeros=True)
    return (root, residual), (t_root, t_residual)
