"""Fixed points and Floquet multipliers of a periodic map ``x_{k+1} = P(x, args)``.

One analysis for every map that advances a state by one period: one wingbeat of
the open-loop vehicle (the hover orbit of :func:`flapjax.analysis.periodic.periodic_orbit`),
one control period or one revolution of a sampled closed loop (the split-cycle
loop's :func:`~flapjax.vehicles.split_cycle_mav.closed_loop.hover_multipliers`,
the samara's :func:`~flapjax.vehicles.samara.closed_loop.floquet_exponents`), the
wing's tethered steady state (:mod:`flapjax.analysis.steady_state`).

:func:`fixed_point`
    ``x* = P(x*, args)`` by ``optimistix.root_find`` (Newton, Jacobian and residual
    from one ``jax.jacfwd`` pass: :class:`JacobianNewton`).  The unknowns need not
    be the state: a ``residual(P, z, args)`` maps unknowns ``z`` to the equations
    solved (the hover orbit solves chart residuals ``P(y ⊞ δ) ⊖ (y ⊞ δ)`` with free
    control inputs as extra unknowns).  The result carries a :class:`~flapjax.status.Status` and the
    residual at the solution; ``throw=True`` raises
    :class:`~flapjax.status.ShootingError` naming the residual (an in-trace
    error under ``jit``).  optimistix's implicit adjoint differentiates the
    solution by the implicit function theorem, ``dx*/da = (1 − ∂P/∂x)⁻¹ ∂P/∂a``,
    so ``jax.jacfwd`` (or ``grad``) of the fixed point in ``args`` is exact.
:func:`floquet_multipliers`
    The monodromy ``M = ∂P/∂x`` (``jax.jacfwd``) at a given state (a fixed point,
    or any state a caller chooses) and its eigenvalues, the Floquet multipliers,
    largest modulus first.  ``|μ| > 1``: the periodic motion is unstable.

Both are traceable (``jit``, ``vmap``); multipliers use ``jnp.linalg.eigvals``
(LAPACK on the host CPU).  Derivatives come from JAX transforms only.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable

import equinox as eqx
import jax
import jax.numpy as jnp
import lineax as lx
import numpy as np
import optimistix as optx

from flapjax import status as st
from flapjax.analysis.implicit import ImplicitAdjoint
from flapjax.status import ShootingError, Status

RTOL = 1e-10
ATOL = 1e-10
MAX_STEPS = 32
ADVICE = "start nearer the periodic motion, or raise max_steps"


class FixedPoint(eqx.Module):
    """A fixed point (or the solved unknowns) of a periodic map, with its residual and status.

    ``value``: the unknowns at the solution (the state ``x*`` for a plain fixed
    point); ``residual``: the equations there (``P(x*) − x*`` by default);
    ``iterations``: Newton steps taken; ``status``
    (:class:`~flapjax.status.Status`): ``successful``; ``nonfinite``; above
    ``tol`` the solver's failure (``nonlinear_max_steps_reached``,
    ``nonlinear_divergence``, a singular Jacobian) or ``residual_too_large``
    when it reported none; without ``tol`` the solver's own result.
    """

    value: jnp.ndarray
    residual: jnp.ndarray
    iterations: jnp.ndarray
    status: Status

    @property
    def converged(self) -> bool:
        return bool(st.ok(self.status))

    @property
    def residual_max(self):
        """``max |residual|``."""
        return jnp.max(jnp.abs(self.residual))


class Multipliers(eqx.Module):
    """Floquet analysis of a map at ``x``: ``image = P(x)``, ``monodromy = ∂P/∂x``, ``multipliers``.

    ``multipliers`` (complex): eigenvalues of ``monodromy``, largest modulus first
    (a stable sort: equal moduli keep LAPACK's order).
    """

    x: jnp.ndarray
    image: jnp.ndarray
    monodromy: jnp.ndarray
    multipliers: jnp.ndarray

    @property
    def spectral_radius(self):
        return jnp.abs(self.multipliers[0])


def _closure(P, z, args):
    return P(z, args) - z


# --- progress of a solve on the host -----------------------------------------------------------

_MONITORS: list[Callable] = []


def _report(residual):
    if _MONITORS:
        _MONITORS[-1](np.asarray(residual))


@contextlib.contextmanager
def monitoring(callback):
    """Within the block, ``callback(residual)`` (NumPy) after each Newton iterate of a solve
    made with ``monitor=True``; one compiled solve serves any callback (a host-side sink)."""
    _MONITORS.append(callback)
    try:
        yield callback
    finally:
        _MONITORS.pop()


# --- fixed point -------------------------------------------------------------------------------


class _NewtonState(eqx.Module):
    f: jnp.ndarray
    diff: jnp.ndarray
    result: optx.RESULTS
    y_eval: jnp.ndarray  # where ``f`` (and the aux) were evaluated
    met: jnp.ndarray  # the test passed at ``y_eval``
    polished: jnp.ndarray  # … and had passed at the iterate before
    jac: jnp.ndarray  # ∂f/∂y at ``y_eval``


class JacobianNewton(optx.AbstractRootFinder):
    """Newton's method whose Jacobian is one ``jax.jacfwd`` pass (the value comes with it).

    For maps that integrate an ODE (``diffeqsolve`` with ``diffrax.ForwardMode``) one
    forward pass of ``n`` tangents gives the residual and its Jacobian together;
    ``optx.Newton`` linearises first (a primal solve) and then pushes the tangents
    through a second one.  Termination as ``optx.Newton``'s Cauchy test: the last step
    below ``atol + rtol |y|`` and the residual before it below ``atol``.  One-dimensional
    ``y`` and residual.

    ``evaluated=True`` takes the step beyond the iterate that passed the test, evaluates
    the residual there and returns that iterate (the root ``optx.Newton`` returns)
    with its residual and ``aux``: a caller need not evaluate the residual again (for
    a shooting map or an average, one solve fewer to compile), at the price of one
    Jacobian more at run time.  The Jacobian at that root then serves the implicit
    derivative too (:meth:`jacobian_at_root`, read by
    :class:`~flapjax.analysis.implicit.ImplicitAdjoint`), which so need not push the
    state's tangents through the map once more.
    """

    rtol: float
    atol: float
    norm: Callable = optx.max_norm
    linear_solver: lx.AbstractLinearSolver = lx.AutoLinearSolver(well_posed=None)
    evaluated: bool = eqx.field(static=True, default=False)

    def init(self, fn, y, args, options, f_struct, aux_struct, tags):
        no = jnp.array(False)
        return _NewtonState(jnp.full(f_struct.shape, jnp.inf, f_struct.dtype),
                            jnp.full_like(y, jnp.inf), optx.RESULTS.successful, y, no, no,
                            jnp.zeros((f_struct.size, y.size), f_struct.dtype))

    def step(self, fn, y, args, options, state, tags):
        def f(z):
            out, aux = fn(z, args)
            return out, (out, aux)

        jac, (fx, aux) = jax.jacfwd(f, has_aux=True)(y)
        sol = lx.linear_solve(lx.MatrixLinearOperator(jac, tags), fx, self.linear_solver,
                              throw=False)
        y_next, diff = y - sol.value, sol.value
        met = ((self.norm(jnp.abs(diff) / (self.atol + self.rtol * jnp.abs(y_next))) < 1)
               & (self.norm(jnp.abs(fx) / self.atol) < 1))  # the Cauchy test (class docstring)
        state = _NewtonState(fx, diff, optx.RESULTS.promote(sol.result), y, met, state.met, jac)
        return y_next, state, aux

    def terminate(self, fn, y, args, options, state, tags):
        failed = state.result != optx.RESULTS.successful
        done = state.polished if self.evaluated else state.met
        return failed | done, state.result

    def postprocess(self, fn, y, aux, args, options, state, tags, result):
        return (state.y_eval if self.evaluated else y), aux, {}

    def jacobian_at_root(self, state):
        """``∂f/∂y`` at the returned root (evaluated mode), else ``None``: the root is then
        the iterate beyond the last Jacobian."""
        return state.jac if self.evaluated else None


def solve_status(solver_result, residual, tol=None, norm=None) -> Status:
    """Status of a solve from its solver's result and the residual at the solution.

    ``nonfinite`` if the residual is not finite; with ``tol``, ``successful`` when
    ``norm(residual) ≤ tol`` (default ``max |residual|``; whatever the solver said),
    else the solver's failure or ``residual_too_large``; without ``tol``, the
    solver's result.  Traceable.
    """
    solver = st.from_solver(solver_result)
    err = jnp.max(jnp.abs(residual)) if norm is None else norm(residual)
    finite = jnp.all(jnp.isfinite(residual))
    if tol is None:
        return st.first(solver, (~finite, Status.nonfinite))
    return st.first(Status.successful, (~finite, Status.nonfinite),
                    (~(err <= tol), Status.where(st.ok(solver), Status.residual_too_large,
                                                 solver)))


def failure_message(fp: FixedPoint, tol=None, *, what: str = "periodic map fixed point",
                    names=None, advice: str = ADVICE, steps: str = "Newton iterations") -> str:
    """The message of a failed (concrete) :class:`FixedPoint`: status, iterations, residual."""
    res = np.asarray(fp.residual, dtype=float).ravel()
    names = tuple(names) if names is not None else tuple(f"r[{i}]" for i in range(res.size))
    finite = np.where(np.isfinite(res), np.abs(res), np.inf)
    worst = int(np.argmax(finite)) if res.size else 0
    bound = "" if tol is None else f" > tol {tol:.1e}"
    largest = f" (largest component {names[worst]} = {res[worst]:.3e})" if res.size else ""
    return (f"{what} did not converge (status {st.name(fp.status)}) after "
            f"{int(fp.iterations)} {steps}: max |residual| = {np.max(finite):.3e}"
            f"{bound}{largest}; {advice}")


def fixed_point(P, x0, args=None, *, residual=None, tol: float | None = None,
                rtol: float = RTOL, atol: float = ATOL, max_steps: int = MAX_STEPS,
                solver=None, throw: bool = True, what: str = "periodic map fixed point",
                names=None, advice: str = ADVICE, monitor: bool = False) -> FixedPoint:
    """Fixed point ``x* = P(x*, args)`` of a periodic map by Newton (``optimistix.root_find``).

    ``P(x, args) -> x`` (arrays of one shape); ``x0``: the start.
    ``residual(P, z, args)``: solve these equations in the unknowns ``z``
    (starting at ``x0``) instead of ``P(z) − z``: unknowns other than the state
    (free inputs), chart coordinates, a subset of the equations, a scaling.
    Newton's termination (optimistix's Cauchy test): the last step below
    ``atol + rtol |z|`` and the residual before it below ``atol``; at most
    ``max_steps`` steps.  ``tol``: bound on ``max |residual|`` at the
    solution for ``status`` (module docstring; default: the solver's result).
    ``solver``: another optimistix root finder (default :class:`JacobianNewton`,
    ``optx.Newton`` with its Jacobian from one ``jax.jacfwd`` pass), or a fixed-point
    solver (``optx.FixedPointIteration``: ``x ← P(x)``, no Jacobian, for a map near
    a contraction whose Jacobian costs more to compile than the iterations it saves;
    no ``residual`` then).

    ``throw=True``: a failed solve raises :class:`~flapjax.status.ShootingError`
    whose message names ``what``, the residual and its largest component (of
    ``names``), then ``advice``; under a trace an ``EquinoxRuntimeError`` naming
    the residual's decade.  ``throw=False``: the result carries ``status``.
    ``monitor=True``: each Newton iterate's residual goes to the callback of
    :func:`monitoring` (host side).  Traceable and differentiable in ``args``
    (implicit function theorem).
    """
    res_fn = _closure if residual is None else residual
    x0 = jnp.asarray(x0, dtype=float)

    def fn(z, a):
        r = res_fn(P, z, a)
        if monitor:
            jax.debug.callback(_report, r)
        return r

    solver = JacobianNewton(rtol=rtol, atol=atol) if solver is None else solver
    # (with no step allowed nothing is evaluated: the residual is computed after)
    evaluated = getattr(solver, "evaluated", False) and int(max_steps) > 0
    if isinstance(solver, optx.AbstractFixedPointSolver):
        if residual is not None:
            raise ValueError("fixed_point: a fixed-point solver iterates the map itself; "
                             "give a root finder (the default Newton) with residual=")

        def step(z, a):
            return z + fn(z, a)

        sol = optx.fixed_point(step, solver, x0, args, max_steps=int(max_steps), throw=False,
                               adjoint=ImplicitAdjoint())
    elif evaluated:  # the residual at the root comes with it
        sol = optx.root_find(lambda z, a: (fn(z, a),) * 2, solver, x0, args,
                             has_aux=True, max_steps=int(max_steps), throw=False,
                             adjoint=ImplicitAdjoint())
        r = jax.lax.stop_gradient(sol.aux)  # a diagnostic: zero at a root, not differentiated
    else:
        sol = optx.root_find(fn, solver, x0, args, max_steps=int(max_steps), throw=False,
                             adjoint=ImplicitAdjoint())
    if not evaluated:
        r = res_fn(P, sol.value, args)
    fp = FixedPoint(sol.value, r, sol.stats["num_steps"], solve_status(sol.result, r, tol))
    return check(fp, tol, throw=throw, what=what, names=names, advice=advice)


class _Residual(eqx.Module):
    """``(z, args) ↦ residual(P, z, args)`` as a pytree (its arrays traced, not baked in)."""

    P: Callable
    residual: Callable

    def __call__(self, z, args):
        return self.residual(self.P, z, args)


@eqx.filter_jit
def _host_step(fn, z, args, linear_solver):
    """One :class:`JacobianNewton` step from ``z``: ``(z_next, residual at z, step)``."""
    jac, fx = jax.jacfwd(lambda y: (fn(y, args),) * 2, has_aux=True)(z)
    sol = lx.linear_solve(lx.MatrixLinearOperator(jac), fx, linear_solver, throw=False)
    return z - sol.value, fx, sol.value, sol.result


def fixed_point_stepped(P, x0, args=None, *, residual=None, tol: float | None = None,
                        rtol: float = RTOL, atol: float = ATOL, max_steps: int = MAX_STEPS,
                        progress=None) -> FixedPoint:
    """:func:`fixed_point` by :class:`JacobianNewton`, iterated from the host.

    Each Newton step is one jitted call (compiled once, and cacheable: no host
    callback is compiled in), and ``progress(residual)`` sees the residual (NumPy)
    before each step, so a long solve can say how far it has come.  The iterates
    and the termination test are :class:`JacobianNewton`'s, so the solution is the
    one :func:`fixed_point` finds.  Concrete inputs only, never raises (read
    ``status``); for derivatives use :func:`fixed_point`.
    """
    res_fn = _closure if residual is None else residual
    fn = _Residual(P, res_fn)
    z = jnp.asarray(x0, dtype=float)
    solver = lx.AutoLinearSolver(well_posed=None)
    result, k = optx.RESULTS.nonlinear_max_steps_reached, 0
    while k < int(max_steps):
        k += 1
        z_next, fx, step, lin = _host_step(fn, z, args, solver)
        if progress is not None:
            progress(np.asarray(fx))
        z = z_next
        if lin != lx.RESULTS.successful:
            result = optx.RESULTS.promote(lin)
            break
        small_y = np.max(np.abs(np.asarray(step)) / (atol + rtol * np.abs(np.asarray(z)))) < 1
        if small_y and np.max(np.abs(np.asarray(fx)) / atol) < 1:
            result = optx.RESULTS.successful
            break
    r = res_fn(P, z, args)
    return FixedPoint(z, r, jnp.asarray(k), solve_status(result, r, tol))


def check(fp: FixedPoint, tol=None, *, throw: bool = True, what: str = "periodic map fixed point",
          names=None, advice: str = ADVICE) -> FixedPoint:
    """``fp`` itself; with ``throw``, raise if it failed (:class:`ShootingError`, or in-trace)."""
    if not throw:
        return fp
    if isinstance(fp.status._value, jax.core.Tracer):
        if tol is not None:
            value = st.error_if_residual(fp.value, fp.residual, tol, what, advice)
        else:
            msg = f"{what} did not converge (the solver failed); {advice}"
            value = eqx.error_if(fp.value, ~st.ok(fp.status), msg)
        return eqx.tree_at(lambda f: f.value, fp, value)
    if not fp.converged:
        raise ShootingError(failure_message(fp, tol, what=what, names=names, advice=advice), fp)
    return fp


# --- Floquet multipliers -----------------------------------------------------------------------


def eigenvalues(matrix):
    """Eigenvalues of a square matrix (complex), largest modulus first (stable order)."""
    mu = jnp.linalg.eigvals(jnp.asarray(matrix))
    return mu[jnp.argsort(-jnp.abs(mu), stable=True)]


def floquet_multipliers(P, x, args=None) -> Multipliers:
    """Monodromy ``∂P/∂x`` (``jax.jacfwd``) and Floquet multipliers of the map ``P`` at ``x``.

    At a fixed point (:func:`fixed_point`) these are the multipliers of the
    periodic motion; at another state, those of the map's linearisation there.
    Traceable (one forward-mode pass: the image ``P(x)`` comes with it).
    """
    x = jnp.asarray(x, dtype=float)

    def f(z):
        y = P(z, args)
        return y, y

    m, image = jax.jacfwd(f, has_aux=True)(x)
    return Multipliers(x, image, m, eigenvalues(m))
