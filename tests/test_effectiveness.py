import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import central_jacobian

import flapjax

SYM = ["phi_amp", "phi0", "alpha_amp", "alpha0", "theta_amp", "theta0"]
ANTI = ["d_" + n for n in SYM]


def _fd_effectiveness(v, u0, n, **kw):
    f = lambda u: np.asarray(flapjax.averaged_wrench(v, u, n_samples=n, **kw))
    h = 1e-5 * v.controls.scale()  # scaled steps: inputs mix units
    return central_jacobian(f, u0, h)


@pytest.mark.parametrize("kw", [{}, {"velocity_b": jnp.array([0.8, 0.1, -0.3]),
                                     "omega_b": jnp.array([0.5, -1.0, 2.0])}])
@pytest.mark.slow
def test_jacfwd_matches_float64_central_differences(hawkmoth, kw):
    u0 = np.asarray(hawkmoth.controls.nominal) + np.deg2rad(
        [3, 2, -4, 5, 6, -2, 4, 3, -2, 2, 5, -3])
    eff = flapjax.control_effectiveness(hawkmoth, u0, n_samples=64, **kw)
    fd = _fd_effectiveness(hawkmoth, u0, 64, **kw)
    for j, name in enumerate(eff.inputs):
        col, ref = eff.matrix[:, j], fd[:, j]
        force = np.linalg.norm(ref[:3]) + 1e-300
        moment = np.linalg.norm(ref[3:]) + 1e-300
        assert np.linalg.norm(col[:3] - ref[:3]) / force < 1e-7, name
        assert np.linalg.norm(col[3:] - ref[3:]) / moment < 1e-7, name


@pytest.mark.slow
def test_parameter_space_jacobian_equals_plain_jacfwd(hawkmoth20):
    u0 = hawkmoth20.controls.nominal
    eff = flapjax.control_effectiveness(hawkmoth20, n_samples=256, method="trapezoid")
    ref = jax.jacfwd(lambda u: flapjax.averaged_wrench(hawkmoth20, u, n_samples=256,
                                                      method="trapezoid"))(u0)
    np.testing.assert_allclose(eff.matrix, ref, rtol=1e-12, atol=1e-16)
    np.testing.assert_allclose(eff.wrench0, flapjax.averaged_wrench(hawkmoth20, n_samples=256,
                                                                    method="trapezoid"), rtol=1e-13)


@pytest.mark.slow
def test_mirror_symmetry_is_exact(hawkmoth):
    rng = np.random.default_rng(1)
    u = np.asarray(hawkmoth.controls.nominal).copy()
    sym = [hawkmoth.controls.index(n) for n in SYM]
    u[sym] += np.deg2rad(rng.uniform(-10, 10, 6))  # any symmetric input, antisymmetric ones zero
    eff = flapjax.control_effectiveness(hawkmoth, u, n_samples=64)
    scale_f = np.abs(eff.wrench0[:3]).max()
    scale_m = np.abs(eff.wrench0[3:]).max()
    lateral_f, lateral_m = [1], [3, 5]
    assert np.all(np.abs(eff.wrench0[lateral_f]) <= 1e-14 * scale_f)
    assert np.all(np.abs(eff.wrench0[lateral_m]) <= 1e-14 * scale_m)
    s = [eff.inputs.index(n) for n in SYM]
    a = [eff.inputs.index(n) for n in ANTI]
    m = eff.matrix
    col_f = np.abs(m[:3]).max()
    col_m = np.abs(m[3:]).max()
    # symmetric inputs move no lateral output; antisymmetric inputs move neither Fx, Fz nor My
    assert np.abs(m[np.ix_([1], s)]).max() <= 1e-13 * col_f
    assert np.abs(m[np.ix_([3, 5], s)]).max() <= 1e-13 * col_m
    assert np.abs(m[np.ix_([0, 2], a)]).max() <= 1e-13 * col_f
    assert np.abs(m[np.ix_([4], a)]).max() <= 1e-13 * col_m
    # and the coupled entries are not trivially zero
    assert np.abs(m[np.ix_([3, 5], a)]).max() > 1e-3 * col_m


def test_left_right_swap_flips_lateral_outputs(hawkmoth):
    """Exchanging the wings (ΔX → −ΔX) mirrors the wrench."""
    u = np.asarray(hawkmoth.controls.nominal).copy()
    a = [hawkmoth.controls.index(n) for n in ANTI]
    u[a] = np.deg2rad([5, 3, -4, 2, 6, -1])
    w1 = np.asarray(flapjax.averaged_wrench(hawkmoth, u, n_samples=64))
    u[a] *= -1
    w2 = np.asarray(flapjax.averaged_wrench(hawkmoth, u, n_samples=64))
    np.testing.assert_allclose(w2, w1 * np.array([1, -1, 1, -1, 1, -1]), rtol=1e-13, atol=1e-20)


@pytest.mark.slow
def test_effectiveness_carries_names_and_units(hawkmoth):
    eff = flapjax.control_effectiveness(hawkmoth, n_samples=32)
    assert eff.matrix.shape == (6, 12)
    assert eff.outputs == ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
    assert eff.inputs == hawkmoth.controls.names
    doc = eff.to_dict()
    assert doc["matrix_units"][0][0] == "N/rad"
    assert eff.entry("Fz", "alpha0") == eff.matrix[2, eff.inputs.index("alpha0")]
