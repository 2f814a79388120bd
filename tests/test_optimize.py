"""Aerodynamic power and power-optimal hover kinematics."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import flapjax
from flapjax.aero.wrench import stroke_wrench
from flapjax.analysis.averaging import quadrature
from flapjax.analysis.optimize import aerodynamic_power, default_design_inputs


def power_by_strip_path(v, u, n=128):
    """−⟨M_hinge · Ω⟩ in the stroke-plane frame, general strip path, both wings alike."""
    phase, weight = quadrature(n, "gauss", v.kinematics.reversal_phases)
    p_left, _ = v.controls.wing_params(jnp.asarray(u))

    def one(s):
        m = v.kinematics.motion(s, p_left)
        w = stroke_wrench(v.surface, m, jnp.zeros(3), jnp.zeros(3))
        return -jnp.dot(w[3:], m.R_sg @ m.omega_g)

    return 2.0 * float(jnp.asarray(weight) @ jax.vmap(one)(jnp.asarray(phase)))


@pytest.mark.slow
def test_power_matches_independent_computation(hawkmoth):
    u = hawkmoth.controls.nominal
    p = aerodynamic_power(hawkmoth, u)
    assert p > 0
    assert p == pytest.approx(power_by_strip_path(hawkmoth, u), rel=1e-12)
    # power scales as rho for fixed kinematics
    dense = hawkmoth.replace(aero=hawkmoth.aero.__class__(hawkmoth.aero.coefficients, rho=2.45))
    assert aerodynamic_power(dense, u) == pytest.approx(2 * p, rel=1e-12)


def test_design_inputs_default_to_symmetric(hawkmoth):
    assert default_design_inputs(hawkmoth) == (
        "phi_amp", "phi0", "alpha_amp", "alpha0", "theta_amp", "theta0")


@pytest.mark.slow
def test_optimised_kinematics_lower_power_and_still_trim(hawkmoth):
    res = flapjax.optimize_kinematics(hawkmoth, free=("phi_amp", "phi0", "alpha_amp", "alpha0"),
                                      outer=6, inner=80)
    assert res.objective < 0.9 * res.objective_start
    assert np.max(np.abs(res.residual)) <= 1e-6
    assert bool(res.trim.converged)
    # the start is the trimmed nominal, and the optimum re-evaluates to its power
    start = flapjax.hover_trim(hawkmoth)
    np.testing.assert_allclose(res.u_start, np.asarray(start.u), atol=1e-12)
    assert aerodynamic_power(hawkmoth, res.u) == pytest.approx(res.objective, rel=1e-12)
    assert res.history.shape == (6, 2)


def test_optimize_rejects_inconsistent_free_sets(hawkmoth):
    with pytest.raises(ValueError, match="trim inputs"):
        flapjax.optimize_kinematics(hawkmoth, free=("alpha_amp",))
