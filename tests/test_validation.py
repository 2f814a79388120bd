import jax.numpy as jnp
import numpy as np
import pytest

import flapjax


def test_nan_and_inf_controls_are_named(hawkmoth):
    u = np.asarray(hawkmoth.controls.nominal).copy()
    u[3] = np.nan
    with pytest.raises(ValueError, match="input alpha0 must be finite, got nan"):
        flapjax.averaged_wrench(hawkmoth, u)
    u[3] = np.inf
    with pytest.raises(ValueError, match="input alpha0 must be finite, got inf"):
        flapjax.control_effectiveness(hawkmoth, u)


def test_wrong_length_control_vector(hawkmoth):
    with pytest.raises(ValueError, match=r"shape \(12,\)"):
        flapjax.averaged_wrench(hawkmoth, np.zeros(5))


@pytest.mark.parametrize("name,value", [("phi_amp", 180.0), ("phi_amp", -200.0),
                                        ("alpha_amp", 90.0), ("alpha_amp", 95.0)])
def test_amplitudes_the_model_cannot_represent(hawkmoth, name, value):
    u = np.asarray(hawkmoth.controls.nominal).copy()
    u[hawkmoth.controls.index(name)] = np.deg2rad(value)
    with pytest.raises(ValueError, match=f"input {name} = {value:g} deg is outside"):
        flapjax.averaged_wrench(hawkmoth, u)


def test_amplitudes_outside_the_published_range_are_allowed(hawkmoth):
    u = np.asarray(hawkmoth.controls.nominal).copy()
    u[hawkmoth.controls.index("phi_amp")] = np.deg2rad(100.0)  # beyond the 30–80° sweep
    assert np.all(np.isfinite(flapjax.averaged_wrench(hawkmoth, u, n_samples=16)))


@pytest.mark.parametrize("field", ["mass", "wing_length", "wing_area", "frequency", "rho",
                                   "wing_mass"])
@pytest.mark.parametrize("value", [0.0, -1.0, np.nan])
def test_non_physical_parameters_are_named(field, value):
    with pytest.raises(ValueError, match=field):
        flapjax.vehicle("hawkmoth", **{field: value})


def test_mass_must_exceed_the_wings():
    with pytest.raises(ValueError, match="mass .* must exceed the two wings"):
        flapjax.vehicle("hawkmoth", mass=50e-6)


def _trim_residual(v, n_samples=32):
    """The hover-trim residual (6,) at nominal controls and the preset's hover attitude."""
    import equinox as eqx

    from flapjax.analysis import trim

    problem = trim.make_problem(v, n_samples=n_samples)
    x = jnp.zeros(len(problem.free) + len(problem.attitude))
    x = x.at[: len(problem.input_index)].set(v.controls.nominal[jnp.asarray(problem.input_index)])
    return np.asarray(eqx.filter_jit(trim.trim_residual)(problem, v, v.controls.nominal, x))


def test_mass_override_doubles_the_weight_in_the_trim_residual_and_moves_the_com(hawkmoth):
    """Doubling the total mass (wings unchanged): the residual's force grows by exactly the old
    weight m R_wbᵀ(0, 0, −g) and, the segments being heavier, the CoM moves towards them, so
    the moment about it changes by (h₂ − h₁) × F_aero with F_aero itself unchanged."""
    heavy = flapjax.vehicle("hawkmoth", mass=2 * float(hawkmoth.mass))
    r1, r2 = _trim_residual(hawkmoth), _trim_residual(heavy)
    g_b = np.asarray(hawkmoth.attitude_wb).T @ np.array([0.0, 0.0, -hawkmoth.gravity])
    weight = float(hawkmoth.mass) * hawkmoth.gravity
    np.testing.assert_allclose(r2[:3] - r1[:3], float(hawkmoth.mass) * g_b, rtol=1e-12,
                               atol=1e-12 * weight)
    f_aero = r1[:3] - float(hawkmoth.mass) * g_b
    dh = np.asarray(heavy.hinge_b) - np.asarray(hawkmoth.hinge_b)
    assert np.linalg.norm(dh) > 1e-4  # the CoM moved by a tenth of a millimetre or more
    np.testing.assert_allclose(r2[3:] - r1[3:], np.cross(dh, f_aero), rtol=1e-9,
                               atol=1e-12 * weight * float(hawkmoth.wing.tip_radius))


def test_wing_size_override_scales_the_force_as_the_fourth_power(hawkmoth):
    """Length × k and area × k² keep the planform's shape: every strip force (translational
    ρ(rφ̇)²cΔr, rotational ρα̇|rφ̇|c²Δr) scales as k⁴ at the same angles, so the averaged
    force does exactly (tethered body: the factorised path)."""
    from flapjax.vehicles.hawkmoth import DEFAULTS

    k = 1.2
    big = flapjax.vehicle("hawkmoth", wing_length=k * DEFAULTS["wing_length"],
                          wing_area=k**2 * DEFAULTS["wing_area"])
    np.testing.assert_allclose(float(big.wing.tip_radius), k * float(hawkmoth.wing.tip_radius),
                               rtol=1e-12)
    w1 = np.asarray(flapjax.averaged_wrench(hawkmoth, n_samples=32))
    w2 = np.asarray(flapjax.averaged_wrench(big, n_samples=32))
    np.testing.assert_allclose(w2[:3], k**4 * w1[:3], rtol=1e-12, atol=1e-12 * np.abs(w1).max())
    assert np.abs(w1[2]) > 1e-3  # a real lift (N), not zero = zero


def test_frequency_and_density_overrides_scale_the_whole_wrench(hawkmoth):
    """Every quasi-steady force goes as ρ f² at the same angles; moments about the CoM too."""
    w1 = np.asarray(flapjax.averaged_wrench(hawkmoth, n_samples=32))
    from flapjax.vehicles.hawkmoth import DEFAULTS

    fast = flapjax.vehicle("hawkmoth", frequency=1.5 * DEFAULTS["frequency"])
    dense = flapjax.vehicle("hawkmoth", rho=2 * DEFAULTS["rho"])
    tol = dict(rtol=1e-12, atol=1e-13 * np.abs(w1).max())
    np.testing.assert_allclose(flapjax.averaged_wrench(fast, n_samples=32), 1.5**2 * w1, **tol)
    np.testing.assert_allclose(flapjax.averaged_wrench(dense, n_samples=32), 2 * w1, **tol)


def test_unknown_names_list_the_valid_ones(hawkmoth):
    with pytest.raises(ValueError, match="unknown vehicle 'bee'; valid vehicles: bat, hawkmoth"):
        flapjax.vehicle("bee")
    with pytest.raises(ValueError, match="unknown input 'phi'.*phi_amp"):
        flapjax.sweep(hawkmoth, "phi", [0.1])
    with pytest.raises(ValueError, match="unknown hawkmoth parameter.*span.*valid"):
        flapjax.vehicle("hawkmoth", span=0.05)



def test_bad_periodic_orbit_start_is_named(hawkmoth):
    from flapjax.vehicles.hawkmoth import passive_pitch_vehicle

    u = np.asarray(hawkmoth.controls.nominal)
    with pytest.raises(ValueError, match=r"z0 must have shape \(0,\) \(hawkmoth has no "
                                         r"actuator states\), got shape \(2,\)"):
        flapjax.periodic_orbit(hawkmoth, u, z0=np.zeros(2))
    passive = passive_pitch_vehicle()
    free = ("phi_amp", "phi0", "alpha0")
    with pytest.raises(ValueError, match=r"z0 must have shape \(4,\) \(actuator states "
                                         r"wing_pitch_angle_left, wing_pitch_rate_left, "
                                         r"wing_pitch_angle_right, wing_pitch_rate_right\), "
                                         r"got shape \(3,\)"):
        flapjax.periodic_orbit(passive, free=free, z0=np.zeros(3))
    with pytest.raises(ValueError, match=r"z0 must be finite, got z0\[1\] = nan"):
        flapjax.periodic_orbit(passive, free=free, z0=[0.0, np.nan, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"attitude_wb must be a \(3, 3\) rotation matrix, got "
                                         r"shape \(3,\)"):
        flapjax.periodic_orbit(hawkmoth, u, attitude_wb=np.zeros(3))
    with pytest.raises(ValueError, match=r"attitude_wb must be finite"):
        flapjax.periodic_orbit(hawkmoth, u, attitude_wb=np.full((3, 3), np.nan))
    with pytest.raises(ValueError, match=r"attitude_wb must be a proper rotation matrix"):
        flapjax.periodic_orbit(hawkmoth, u, attitude_wb=np.diag([1.0, 1.0, -1.0]))


@pytest.mark.parametrize("key, value", [("body_axis_angle_deg", float("nan")),
                                        ("stroke_plane_angle_deg", 1e9)])
def test_body_axis_angles_are_checked(key, value):
    with pytest.raises(ValueError, match=rf"hawkmoth: {key} must lie in \(-90, 90\) deg, got"):
        flapjax.vehicle("hawkmoth", **{key: value})
