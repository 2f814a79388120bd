"""One status for every solver-backed result, and one family of errors.

:class:`Status` is an :class:`equinox.Enumeration` that extends diffrax's
``RESULTS`` (itself an extension of optimistix's and lineax's), so the result
of any of those solvers is promoted into it unchanged
(``Status.promote(sol.result)``, see :func:`from_solver`) and flapjax adds the
outcomes the solvers cannot see: a residual above flapjax's own tolerance, a
solution beyond an input's physical limits or published range.  An item is a
pytree: it passes through ``jax.jit``, gains a leading axis under ``jax.vmap``
or ``lax.map``, and ``Status[item]`` gives its message (vectorised over a
batch).

Every public solver function takes ``throw``: ``throw=True`` raises a
:class:`ConvergenceError` subclass whose message names the residual and what
to try; ``throw=False`` returns the result with its ``status`` for the caller
(or a batch) to inspect.

Checks inside a computation (an inner solve that did not close, an input the
model cannot represent) are *guards* (:func:`guard`, :func:`guard_residual`):
by default a failed guard makes its value NaN, which flows into the result.
No host callback is compiled in, so the program can be kept in JAX's
persistent compilation cache (a program that calls back to the host never is;
``eqx.error_if`` does).  A concrete entry point that finds a non-finite result
runs the computation once more with the guards raising (:func:`raising`,
:func:`flapjax.analysis.dispatch.call` with ``recheck=True``), so the error
names the cause and its residual; a failure costs that one extra compilation.
"""

from __future__ import annotations

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np


class Status(diffrax.RESULTS):  # pyright: ignore
    """Outcome of a solve: the lineax/optimistix/diffrax results plus flapjax's own checks."""

    residual_too_large = (
        "The solver stopped, but the residual is above the requested tolerance (a "
        "least-squares solver also stops at a non-zero minimum of an unsolvable system)."
    )
    outside_limits = "The solution lies beyond the physical limits of a free input."
    outside_ranges = "The solution lies outside the published range of a free input."
    outside_envelope = ("The flight left its controller's envelope: a state its law cannot act "
                        "on (the vehicle fell or tumbled).")


_NAMES = {int(item._value): name for name, item in Status._name_to_item.items()}


class ConvergenceError(RuntimeError):
    """A solve did not converge; ``.result`` holds the result (with its ``status``) where one exists."""

    def __init__(self, message: str, result=None):
        super().__init__(message)
        self.result = result

    @property
    def status(self):
        return getattr(self.result, "status", None)


class TrimError(ConvergenceError):
    """No hover trim was found; ``.result`` holds the :class:`~flapjax.analysis.trim.TrimResult`."""


class ShootingError(ConvergenceError):
    """A periodic-orbit or steady-state shooting solve did not close; the message gives the residual."""


class IntegrationError(ConvergenceError):
    """The ODE solver failed (max steps, non-finite state); the message says where."""


def from_solver(result) -> Status:
    """A lineax / optimistix / diffrax result (or a :class:`Status`) as a :class:`Status`."""
    return result if isinstance(result, Status) else Status.promote(result)


def ok(status) -> jnp.ndarray:
    """``status == successful`` (bool array, batched like ``status``)."""
    return status == Status.successful


def first(default, *checks) -> Status:
    """``default`` unless a ``(pred, item)`` of ``checks`` holds; the first that holds wins.

    Traceable; ``pred`` may be an array (the status then has its shape).
    """
    out = default
    for pred, item in reversed(checks):
        out = jax.tree.map(lambda a, b, p=pred: jnp.where(p, a, b), item, out)
    return out


def where_ok(status, pred, item) -> Status:
    """``item`` where ``status`` is successful and ``pred`` holds, else ``status``."""
    return first(status, (ok(status) & pred, item))


def index(status, i) -> Status:
    """The ``i``-th member of a batched status."""
    return jax.tree.map(lambda v: v[i], status)


def name(status) -> str | np.ndarray:
    """The item's name, e.g. ``"max_steps_reached"`` (an array of names for a concrete batch)."""
    v = np.asarray(status._value)
    if v.ndim == 0:
        return _NAMES[int(v)]
    return np.vectorize(lambda i: _NAMES[int(i)])(v)


def message(status) -> str:
    """The item's message (``"successful"`` for success)."""
    if np.ndim(status._value) == 0 and bool(ok(status)):
        return "successful"
    return Status[status]


def describe(status) -> str:
    """``"name (message)"`` of a single concrete status, for error messages."""
    text = message(status)
    return name(status) if text == "successful" else f"{name(status)}: {text}"


_DECADES = tuple(range(-16, 7))  # residual decades an in-trace error can name


_RAISING = [False]


class raising:
    """While tracing inside this context the guards raise (in-trace errors) instead of
    returning NaN.  Only a fresh trace sees it: jit a function of its own under it."""

    def __enter__(self):
        self._old, _RAISING[0] = _RAISING[0], True
        return self

    def __exit__(self, *exc):
        _RAISING[0] = self._old
        return False


def poison(x, bad):
    """Every floating leaf of ``x`` as is, or NaN where ``bad`` (broadcast) is true."""
    return jax.tree.map(lambda a: jnp.where(bad, jnp.nan, a)
                        if jnp.issubdtype(jnp.result_type(a), jnp.inexact) else a, x)


def guard(x, bad, message: str):
    """``x``, or where ``bad``: NaN (default) or, under :class:`raising`, the error ``message``."""
    if _RAISING[0]:
        return eqx.error_if(x, bad, message)
    return poison(x, bad)


def guard_residual(x, residual, tol: float, what: str, advice: str):
    """:func:`guard` on ``max |residual| > tol`` (or not finite); raising, the error names
    the residual's decade (:func:`error_if_residual`)."""
    if _RAISING[0]:
        return error_if_residual(x, residual, tol, what, advice)
    worst = jnp.max(jnp.abs(residual))
    return poison(x, ~jnp.isfinite(worst) | (worst > tol))


def residual_messages(what: str, tol: float, advice: str) -> list[str]:
    """Messages of :func:`error_if_residual`: non-finite first, then one per decade."""
    tail = f" > tol {tol:.0e}; {advice}"
    msgs = [f"{what} did not converge: residual is not finite (NaN/inf){tail}"]
    msgs += [f"{what} did not converge: residual ~ 1e{d:+03d}{tail}" for d in _DECADES]
    return msgs


def error_if_residual(x, residual, tol: float, what: str, advice: str):
    """``x`` unchanged, or an in-trace error naming ``what`` and ``max |residual|`` (to the decade).

    Raises (``EquinoxRuntimeError`` under jit, also inside ``vmap``, ``jacfwd``,
    ``lax.map``) when ``max |residual| > tol`` or is not finite; equinox errors
    carry static text, so the residual is named by its decade.
    """
    worst = jnp.max(jnp.abs(residual))
    finite = jnp.isfinite(worst)
    bad = ~finite | (worst > tol)
    decade = jnp.floor(jnp.log10(jnp.where(finite & (worst > 0), worst, 1.0)))
    index = jnp.where(finite, 1 + jnp.clip(decade - _DECADES[0], 0, len(_DECADES) - 1), 0)
    return eqx.branched_error_if(x, bad, index.astype(int), residual_messages(what, tol, advice))
