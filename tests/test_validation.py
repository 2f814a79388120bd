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


def test_mass_override_keeps_total_and_moves_nothing_else():
    v = flapjax.vehicle("hawkmoth", mass=2.0e-3)
    np.testing.assert_allclose(v.mass, 2.0e-3)
    np.testing.assert_allclose(v.wing_mass, 48.33e-6)


def test_unknown_names_list_the_valid_ones(hawkmoth):
    with pytest.raises(ValueError, match="unknown vehicle 'bee'; valid vehicles: hawkmoth"):
        flapjax.vehicle("bee")
    with pytest.raises(ValueError, match="unknown input 'phi'.*phi_amp"):
        flapjax.sweep(hawkmoth, "phi", [0.1])
    with pytest.raises(ValueError, match="unknown hawkmoth parameter.*span.*valid"):
        flapjax.vehicle("hawkmoth", span=0.05)


def test_presets_are_listed():
    assert "hawkmoth" in flapjax.vehicles.names()
