"""The one controller interface of :func:`flapjax.fly`, and the wrappers every law can use.

A controller is an equinox Module (a pytree: its gains are array leaves, so
``jax.grad`` reaches them and ``eqx.filter_vmap`` batches them):

* ``init(t0, y0, reference) -> memory``: the memory at the start of a flight
  (any pytree; ``None`` for a memoryless law);
* ``__call__(t, y, reference, memory) -> (u, memory, info)``: the controls
  ``u`` (held until the next sample), the next memory and ``info``, a pytree of
  per-sample diagnostics (saturation flags and the like; ``{}`` where there are
  none) that :class:`~flapjax.fly.Flight` stacks along its samples;
* ``measure(t_a, t_b, y_a, ys) -> y``: what the law sees at the sample ``t_b``
  after an interval that began in ``y_a`` at ``t_a`` and saved the states
  ``ys`` (equally spaced, the last one at ``t_b``).  The default is the state
  at the sample itself; :class:`WingbeatMean` gives the interval's mean;
* ``envelope(t, y) -> bool``: whether the law can act on the measured state ``y``
  (default: always).  A flight whose measurement leaves it ends there with
  :attr:`~flapjax.status.Status.outside_envelope` (a vehicle that falls or tumbles);
* ``hold(t_a, t_b, u, memory) -> u(t)``: how the controls ``u`` returned at
  ``t_a`` (with ``memory`` the memory the law was called with) act over the
  interval ``[t_a, t_b]``.  The default is the zero-order hold (:class:`Held`);
  :class:`CosineHold` blends from the previous controls instead.

``reference`` is whatever the flight was given (``None``, an array, or a
Module called as ``reference(t)``); a law reads it through :func:`evaluate`.

Sampling is :func:`flapjax.fly`'s: controls are computed at the start of each
control interval ``control_dt`` (default one wingbeat) and held over it (zero-order hold,
unless the controller's ``hold`` says otherwise).  The wrappers (:class:`Wrapper`:
:class:`WingbeatMean`, :class:`CosineHold`) change one of these and pass the rest to the
law they wrap, so they nest.
"""

from __future__ import annotations

import abc

import equinox as eqx
import jax.numpy as jnp

from flapjax.dynamics import rigid_body as rb


class Held(eqx.Module):
    """Controls held at ``value``: ``held(t) = value`` (the zero-order hold)."""

    value: jnp.ndarray

    def __call__(self, t):
        return self.value


class Blend(eqx.Module):
    """Controls moving from ``start`` to ``end`` over ``[t_a, t_a + duration]`` (s) by the
    raised cosine ``b(τ) = (1 − cos πτ)/2``, ``τ = (t − t_a)/duration``: value and rate are
    continuous at both ends (the rate is zero there)."""

    start: jnp.ndarray
    end: jnp.ndarray
    t_a: jnp.ndarray
    duration: jnp.ndarray

    def __call__(self, t):
        b = 0.5 * (1.0 - jnp.cos(jnp.pi * (t - self.t_a) / self.duration))
        return self.start + (self.end - self.start) * b


def evaluate(reference, t):
    """``reference(t)`` for a callable reference, the reference itself otherwise (``None`` stays)."""
    return reference(t) if callable(reference) else reference


class AbstractController(eqx.Module):
    """A sampled control law for :func:`flapjax.fly` (see the module docstring)."""

    def init(self, t0, y0, reference):
        """The memory at the start (default: none)."""
        return None

    @abc.abstractmethod
    def __call__(self, t, y, reference, memory):
        """``(u, memory, info)`` at the sample time ``t`` (s) from the measured state ``y``."""

    def measure(self, t_a, t_b, y_a, ys):
        """The state the law sees at ``t_b``: the last saved state (the state at the sample)."""
        return ys[-1]

    def hold(self, t_a, t_b, u, memory):
        """The controls over ``[t_a, t_b]`` as a function of time: ``u`` held (zero-order)."""
        return Held(u)

    def envelope(self, t, y):
        """Can the law act on the measured state ``y`` at ``t``?  (Default: always.)"""
        return jnp.asarray(True)


class Schedule(AbstractController):
    """Open-loop controls from a table: the ``k``-th sample applies row ``u[k]`` (held over its
    interval), whatever the state; past the table's end its last row stays.  Replays recorded
    commands through :func:`flapjax.fly` (``control_dt`` the table's spacing)."""

    u: jnp.ndarray  # (n_samples, n_u)

    def init(self, t0, y0, reference):
        return jnp.asarray(0)

    def __call__(self, t, y, reference, memory):
        row = jnp.minimum(memory, self.u.shape[0] - 1)
        return self.u[row], memory + 1, {}


class Wrapper(AbstractController):
    """A controller that wraps ``law``: every method passes to the law unless overridden."""

    law: AbstractController

    def init(self, t0, y0, reference):
        return self.law.init(t0, y0, reference)

    def __call__(self, t, y, reference, memory):
        return self.law(t, y, reference, memory)

    def measure(self, t_a, t_b, y_a, ys):
        return self.law.measure(t_a, t_b, y_a, ys)

    def hold(self, t_a, t_b, u, memory):
        return self.law.hold(t_a, t_b, u, memory)

    def envelope(self, t, y):
        return self.law.envelope(t, y)


def interval_mean(y_a, ys):
    """Trapezoidal mean of a state over one interval from ``y_a`` and its equally spaced saves
    ``ys`` (the last at the interval's end); the quaternion is renormalised."""
    n = ys.shape[0]
    mean = (0.5 * y_a + jnp.sum(ys[:-1], axis=0) + 0.5 * ys[-1]) / n
    if mean.shape[0] < rb.RIGID_SIZE:
        return mean
    q = mean[rb.QUAT]
    return mean.at[rb.QUAT].set(q / jnp.linalg.norm(q))


class WingbeatMean(Wrapper):
    """Wingbeat-averaged feedback: ``law`` sees the mean state of the last control interval.

    With ``control_dt`` one wingbeat this is the feedback of a cycle-averaged
    design: the in-wingbeat oscillation (which the averaged model the gains came
    from does not contain) is filtered out before the law sees the state.  The
    mean is the trapezoidal rule over the flight's saved states (``saves`` per
    interval), so it is as fine as they are.  The first sample sees ``y0`` (or
    :func:`flapjax.fly`'s ``measured``).  ``lag`` (s): the law is called at ``t − lag``,
    the time the mean stands for (half a control interval), so that it compares the mean
    with the reference of that time.
    """

    lag: float = 0.0

    def __call__(self, t, y, reference, memory):
        return self.law(t - self.lag, y, reference, memory)

    def measure(self, t_a, t_b, y_a, ys):
        return interval_mean(y_a, ys)


class CosineHold(Wrapper):
    """The law's controls reached smoothly: over each control interval the controls move from
    the previous interval's to the new ones by a raised cosine (:class:`Blend`).

    A wing drive whose amplitude, frequency or bias cannot jump flies this hold: the
    wing angles' rates stay continuous across the samples (a jumping rate would be an
    impulse on the body).  ``start``: the controls before the first sample (the trim).
    Memory: ``(the law's memory, the controls of the last interval)``.
    """

    start: jnp.ndarray

    def init(self, t0, y0, reference):
        return (self.law.init(t0, y0, reference), jnp.asarray(self.start, float))

    def __call__(self, t, y, reference, memory):
        u, law_memory, info = self.law(t, y, reference, memory[0])
        return u, (law_memory, u), info

    def hold(self, t_a, t_b, u, memory):
        return Blend(memory[1], u, jnp.asarray(t_a, float), jnp.asarray(t_b - t_a, float))
