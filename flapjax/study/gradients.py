"""Exact derivatives in a preset's physical parameters, through trim and linearisation.

Each function takes a preset vehicle, a dict ``values`` of the parameters to
set (traced or concrete; the others as the vehicle was built) and rebuilds the
vehicle with its preset's traceable builder
(:mod:`flapjax.vehicles.parameters`), so ``jax.grad`` / ``jax.jacfwd`` in
``values`` is exact: through the hover trim by the implicit function theorem
(``optimistix.ImplicitAdjoint``), through the actuators' periodic steady state
by its implicit adjoint, and through the eigenvalues of the averaged model.

* :func:`trim_power` — the mean aerodynamic power (W) of the vehicle trimmed
  in hover (the preset's default free inputs and equations);
* :func:`hover_eigenvalue` — the largest real part (1/s) among the
  eigenvalues of the cycle-averaged 6-DOF model linearised about that trim
  (the fastest departure from hover).  Differentiate it in forward mode (``jax.jacfwd``): for a
  vehicle with actuators the periodic steady state's shooting contains a
  ``while_loop`` that reverse mode cannot transpose.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from flapjax.analysis.linearize import averaged_vector_field, trim_state
from flapjax.analysis.optimize import _power
from flapjax.analysis.trim import TRIM_SAMPLES, make_problem
from flapjax.analysis.trim_solve import _initial, solve
from flapjax.vehicles import parameters as preset_parameters


def trimmed(vehicle, values, n_samples=TRIM_SAMPLES):
    """``(rebuilt vehicle, TrimResult)``: the vehicle with ``values`` set, trimmed in hover."""
    build, _ = preset_parameters.builder(vehicle)
    with jax.ensure_compile_time_eval():  # concrete, also under jit: from the vehicle as built
        problem = make_problem(vehicle, n_samples=n_samples)
    v = build(values)
    u_base = v.controls.nominal
    return v, solve(problem, v, u_base, _initial(problem, u_base))


def trim_power(vehicle, values, n_samples=TRIM_SAMPLES):
    """Mean aerodynamic power (W) at the hover trim of ``vehicle`` with ``values`` set."""
    v, trim = trimmed(vehicle, values, n_samples)
    return _power(v, trim.u, int(n_samples), "auto")


def hover_eigenvalue(vehicle, values, n_samples=TRIM_SAMPLES):
    """Largest eigenvalue real part (1/s) of the averaged model about the hover trim."""
    v, trim = trimmed(vehicle, values, n_samples)
    x0 = trim_state(trim.attitude_wb)
    a = jax.jacfwd(lambda x: averaged_vector_field(v, x, trim.u, n_samples=int(n_samples)))(x0)
    return jnp.max(jnp.real(jnp.linalg.eigvals(a)))
