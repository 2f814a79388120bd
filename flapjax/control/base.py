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
  at the sample itself; :class:`WingbeatMean` gives the interval's mean.

``reference`` is whatever the flight was given (``None``, an array, or a
Module called as ``reference(t)``); a law reads it through :func:`evaluate`.

Sampling is :func:`flapjax.fly`'s: controls are computed at the start of each
control interval ``control_dt`` (default one wingbeat) and held over it (zero-order hold).
"""

from __future__ import annotations

import abc

import equinox as eqx
import jax.numpy as jnp

from flapjax.dynamics import rigid_body as rb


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


def interval_mean(y_a, ys):
    """Trapezoidal mean of a state over one interval from ``y_a`` and its equally spaced saves
    ``ys`` (the last at the interval's end); the quaternion is renormalised."""
    n = ys.shape[0]
    mean = (0.5 * y_a + jnp.sum(ys[:-1], axis=0) + 0.5 * ys[-1]) / n
    if mean.shape[0] < rb.RIGID_SIZE:
        return mean
    q = mean[rb.QUAT]
    return mean.at[rb.QUAT].set(q / jnp.linalg.norm(q))


class WingbeatMean(AbstractController):
    """Wingbeat-averaged feedback: ``law`` sees the mean state of the last control interval.

    With ``control_dt`` one wingbeat this is the feedback of a cycle-averaged
    design: the in-wingbeat oscillation (which the averaged model the gains came
    from does not contain) is filtered out before the law sees the state.  The
    mean is the trapezoidal rule over the flight's saved states (``saves`` per
    interval), so it is as fine as they are.  The first sample sees ``y0``.
    """

    law: AbstractController

    def init(self, t0, y0, reference):
        return self.law.init(t0, y0, reference)

    def __call__(self, t, y, reference, memory):
        return self.law(t, y, reference, memory)

    def measure(self, t_a, t_b, y_a, ys):
        return interval_mean(y_a, ys)
