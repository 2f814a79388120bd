"""Physical parameters: tables with provenance, traceable presets, parameter studies and exact
derivatives in the parameters (identification from data: ``test_identify.py``)."""

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import flapjax
from flapjax.cli import main
from flapjax.vehicles import parameters as vp

N = 16  # quadrature samples: the machinery is under test
PRESETS = ("hawkmoth", "robobee", "samara", "split_cycle_mav", "bat")


def _arrays(v):
    """Every numeric leaf (vmap's output makes Python numbers arrays too)."""
    return [np.asarray(x) for x in jax.tree_util.tree_leaves(v)
            if isinstance(x, jax.Array | np.ndarray | float | int) and not isinstance(x, bool)]


# --- the tables ----------------------------------------------------------------------------

@pytest.mark.slow
def test_robobee_lists_its_aero_hinge_actuator_and_mass_parameters():
    params = flapjax.parameters(flapjax.vehicle("robobee"))
    for name in ("lift_coefficient", "drag_coefficient_0", "rotational_damping",
                 "hinge_stiffness", "hinge_damping", "actuator_frequency", "mass", "wing_mass"):
        assert name in params
    assert params["hinge_stiffness"].unit == "N*m/rad" and params["mass"].unit == "kg"
    assert params["lift_coefficient"].value == 1.8 and not params["lift_coefficient"].overridden
    assert params["rotational_damping"].provenance == "chosen"
    assert params["mass"].provenance == "published" and "Ma et al." in params["mass"].source
    bee = flapjax.parameters(flapjax.vehicle("robobee", hinge_stiffness=1.2e-5))
    assert bee["hinge_stiffness"].value == 1.2e-5 and bee["hinge_stiffness"].overridden


@pytest.mark.parametrize("name", PRESETS)
def test_every_parameter_of_every_preset_has_a_unit_and_a_provenance(name):
    params = flapjax.parameters(name)  # the defaults, from the preset's name
    assert set(params) == set(vp.module(name).DEFAULTS)
    for p in params.values():
        assert p.provenance in vp.PROVENANCES, p
        assert p.source and p.source != "not documented", p
    aero = {"lift_coefficient", "lift_scale"} & set(params)
    assert aero, f"{name} exposes no aerodynamic coefficient"


def test_cli_lists_the_parameters(capsys):
    assert main(["parameters", "robobee"]) == 0
    out = capsys.readouterr().out
    assert "hinge_stiffness" in out and "N*m/rad" in out and "published" in out
    assert main(["parameters", "robobee", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    names = [p["name"] for p in doc["parameters"]]
    assert "rotational_damping" in names and doc["vehicle"] == "robobee"
    assert main(["parameters", "nosuch"]) == 2
    assert "unknown vehicle 'nosuch'" in capsys.readouterr().err


# --- traceable presets ---------------------------------------------------------------------

@pytest.mark.parametrize("name,values", [
    ("hawkmoth", dict(mass=[1.4e-3, 1.5e-3, 1.7e-3], wing_length=[0.046, 0.05, 0.052],
                      r2_hat=[0.5, 0.51, 0.53], body_axis_angle_deg=[40.0, 55.0, 60.0])),
    ("robobee", dict(hinge_stiffness=[0.8e-5, 1e-5, 1.2e-5], lift_coefficient=[1.6, 1.8, 2.0],
                     frequency=[110.0, 120.0, 130.0], wing_length=[14e-3, 15e-3, 16e-3])),
    ("samara", dict(r_tip=[0.28, 0.3, 0.32], wing_mass=[4e-3, 4.2e-3, 4.6e-3],
                    blade_pitch_deg=[15.0, 19.5, 22.0], body_offset=[0.02, 0.025, 0.03])),
    ("bat", dict(mass_g=[30.0, 34.0, 38.0], span_m=[0.34, 0.36, 0.38],
                 lift_coefficient=[1.6, 1.8, 2.0], flight_speed=[4.0, 4.75, 5.5])),
])
@pytest.mark.slow
def test_vmap_of_the_builder_equals_concrete_builds(name, values):
    base = flapjax.vehicle(name)
    build, _ = vp.builder(base)
    batch = jax.vmap(build)({k: jnp.asarray(v) for k, v in values.items()})
    for i in range(3):
        one = flapjax.vehicle(name, **{k: v[i] for k, v in values.items()})
        got = [a[i] if a.ndim else a for a in _arrays(batch)]
        want = _arrays(one)
        assert len(got) == len(want)
        for g, w in zip(got, want, strict=True):
            np.testing.assert_allclose(g, w, rtol=1e-13, atol=1e-300)


def test_vmap_of_the_split_cycle_builder_equals_concrete_builds():
    """The simple model's hover frequency is its closed form, traced like every other leaf."""
    values = dict(mass=[24e-3, 25e-3, 27e-3], wing_length=[0.07, 0.075, 0.08],
                  pitch_deg=[20.0, 25.0, 30.0], wing_mass=[0.0, 5e-5, 1e-4])
    build, _ = vp.builder(flapjax.vehicle("split_cycle_mav", model="simple"))
    batch = jax.vmap(build)({k: jnp.asarray(v) for k, v in values.items()})
    for i in range(3):
        one = flapjax.vehicle("split_cycle_mav", model="simple",
                              **{k: v[i] for k, v in values.items()})
        got = [a[i] if a.ndim else a for a in _arrays(batch)]
        for g, w in zip(got, _arrays(one), strict=True):  # atol: rounding of zero products
            np.testing.assert_allclose(g, w, rtol=1e-13, atol=1e-15 * np.abs(w).max())
    # the closed form counts the lift scale: the nominal controls stay the hover
    scaled = flapjax.vehicle("split_cycle_mav", model="simple", lift_scale=1.2)
    np.testing.assert_allclose(flapjax.averaged_wrench(scaled)[2], scaled.weight, rtol=1e-12)


@pytest.mark.slow
def test_the_split_cycle_hover_frequency_is_differentiable_through_its_trim(monkeypatch):
    """The blade-element model's ω₀ comes from a trim inside the builder: a batch of builds
    equals concrete ones, and d ω₀ / d mass (the trim's implicit adjoint) equals central
    differences of concrete builds."""
    from flapjax.vehicles.split_cycle_mav.preset import hover_omega

    build, _ = vp.builder(flapjax.vehicle("split_cycle_mav"))
    omega = jax.jit(lambda p: build(p).controls.b_left[1])
    masses = [24e-3, 25e-3, 27e-3]
    batch = jax.vmap(omega)({"mass": jnp.asarray(masses)})
    np.testing.assert_allclose(batch, [hover_omega(mass=m) for m in masses], rtol=1e-13)
    g = jax.grad(lambda m: omega({"mass": m}))(25e-3)
    h = 1e-5 * 25e-3
    fd = (hover_omega(mass=25e-3 + h) - hover_omega(mass=25e-3 - h)) / (2 * h)
    np.testing.assert_allclose(g, fd, rtol=1e-7)
    # a trim that fails (here: one Newton step allowed; 5 strips, a program of its own) names
    # its residual and the limits of the vehicle it started from, not the NaN it leaves
    from flapjax.analysis.trim import make_problem
    from flapjax.vehicles.split_cycle_mav import preset

    monkeypatch.setattr(preset, "make_problem", lambda *a, **k: make_problem(*a, **k, max_steps=1))
    with pytest.raises(flapjax.TrimError, match=r"failed \(status .*largest residual") as err:
        flapjax.vehicle("split_cycle_mav", n_strips=5)
    assert "nan" not in str(err.value)
    monkeypatch.undo()
    # a study over the mass trims inside its batch (on one device: the build solves)
    ds = flapjax.study(flapjax.vehicle("split_cycle_mav"), flapjax.grid(mass=masses[::2]),
                       n_samples=N, progress=False)
    for i, m in enumerate(masses[::2]):
        w = flapjax.averaged_wrench(flapjax.vehicle("split_cycle_mav", mass=m), None, N)
        np.testing.assert_allclose(ds["Fz"].values[i], w[2], rtol=1e-12)


def test_checks_stay_outside_the_trace_with_their_messages():
    with pytest.raises(ValueError, match=r"^robobee: mass must be positive and finite, got -1$"):
        flapjax.vehicle("robobee", mass=-1)
    with pytest.raises(ValueError, match=r"hawkmoth: body_axis_angle_deg must lie in \(-90, 90\)"):
        flapjax.vehicle("hawkmoth", body_axis_angle_deg=95.0)
    with pytest.raises(ValueError, match=r"^samara: r_root = 0.3 m must be smaller than r_tip = "
                                         r"0.3 m$"):
        flapjax.vehicle("samara", r_root=0.3)
    with pytest.raises(ValueError, match=r"^samara: wing_mass must be positive and finite, got "
                                         r"-0.001$"):
        flapjax.vehicle("samara", wing_mass=-1e-3)
    with pytest.raises(ValueError, match=r"^bat: wing_mass_fraction must be below 1, got 1.2$"):
        flapjax.vehicle("bat", wing_mass_fraction=1.2)
    moth = flapjax.vehicle("hawkmoth")
    d = flapjax.grid(mass=[1.4e-3, 1.5e-3, 0.05e-3])
    with pytest.raises(ValueError, match=r"design point 2: hawkmoth with mass=5e-05: hawkmoth: "
                                         r"mass 5e-05 kg must exceed the two wings"):
        flapjax.study(moth, d, n_samples=N, progress=False)
    with pytest.raises(ValueError, match=r"unknown hawkmoth parameter\(s\) \['wingspan'\]"):
        flapjax.study(moth, flapjax.grid(wingspan=[0.05]), n_samples=N, progress=False)


@pytest.mark.slow
def test_a_parameter_study_goes_through_the_preset_builder(hawkmoth):
    from flapjax.study import params

    assert params.resolve(hawkmoth, ("mass",)).rebuild is not None  # traced, no leaf stacking
    d = flapjax.grid(wing_length=[0.046, 0.05], lift_scale=[0.9, 1.1])
    ds = flapjax.study(hawkmoth, d, n_samples=N, progress=False)
    for i, length in enumerate([0.046, 0.05]):
        for j, k in enumerate([0.9, 1.1]):
            v = flapjax.vehicle("hawkmoth", wing_length=length, lift_scale=k)
            w = np.asarray(flapjax.averaged_wrench(v, None, N))
            got = np.array([ds[c].values[i, j] for c in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")])
            np.testing.assert_allclose(got, w, rtol=1e-12, atol=1e-15 * np.abs(w).max())


def _check_derivative(value, vehicle, name, step, rtol, derivative=jax.grad):
    """``derivative`` of ``value(vehicle, {name: x}, N)`` at the preset's value of ``name``
    against float64 central differences with relative ``step``."""
    x0 = vehicle.origin.values[name]
    g = derivative(lambda x: value(vehicle, {name: x}, N))(x0)
    h = step * float(x0)
    fd = (value(vehicle, {name: x0 + h}, N) - value(vehicle, {name: x0 - h}, N)) / (2 * h)
    assert np.isfinite(g) and abs(g) > 0
    np.testing.assert_allclose(g, fd, rtol=rtol)


@pytest.mark.slow
def test_trim_power_derivative_in_wing_length_matches_central_differences():
    from flapjax.study.gradients import trim_power

    _check_derivative(trim_power, flapjax.vehicle("hawkmoth"), "wing_length", 1e-6, 1e-6)


@pytest.mark.slow
def test_hover_eigenvalue_derivative_in_hinge_stiffness_matches_central_differences():
    from flapjax.study.gradients import hover_eigenvalue

    # forward mode (the actuators' steady-state shooting has a while loop reverse mode cannot
    # transpose), and one compiled program: the jvp's primal values at x0 ± h give the central
    # difference, its tangent at x0 the derivative
    v, name = flapjax.vehicle("robobee"), "hinge_stiffness"
    x0 = v.origin.values[name]
    value_and_slope = jax.jit(lambda x: jax.jvp(lambda y: hover_eigenvalue(v, {name: y}, N),
                                                (x,), (jnp.ones_like(x),)))
    h = 1e-5 * float(x0)
    (plus, _), (minus, _), (_, g) = (value_and_slope(x) for x in (x0 + h, x0 - h, x0))
    assert np.isfinite(g) and abs(g) > 0
    np.testing.assert_allclose(g, (plus - minus) / (2 * h), rtol=1e-5)
