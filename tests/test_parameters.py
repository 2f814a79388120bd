"""Physical parameters: tables with provenance, traceable presets, parameter studies,
identification from force tables, and exact derivatives in the parameters."""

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


def test_checks_stay_outside_the_trace_with_their_messages():
    with pytest.raises(ValueError, match=r"^robobee: mass must be positive and finite, got -1$"):
        flapjax.vehicle("robobee", mass=-1)
    with pytest.raises(ValueError, match=r"hawkmoth: body_axis_angle_deg must lie in \(-90, 90\)"):
        flapjax.vehicle("hawkmoth", body_axis_angle_deg=95.0)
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


# --- identification --------------------------------------------------------------------------

def _force_table(truth, n, names, key, sigma_rel, seed):
    d = flapjax.random_design(truth, n, names=names, key=key)
    ds = flapjax.study(truth, d, n_samples=N, progress=False)
    rng = np.random.default_rng(seed)
    clean = np.stack([ds[c].values for c in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")], axis=1)
    sigma = _group_sigma(clean, sigma_rel)
    for k, c in enumerate(("Fx", "Fy", "Fz", "Mx", "My", "Mz")):
        ds[c].values = clean[:, k] + sigma[k] * rng.standard_normal(n)
    return ds, clean, sigma


def _group_sigma(clean, rel):
    """One noise level per unit group (a force sensor's): ``rel`` × the group's largest RMS."""
    rms = np.sqrt(np.mean(clean**2, axis=0))
    return rel * np.array([rms[:3].max()] * 3 + [rms[3:].max()] * 3)


def test_bad_force_tables_are_one_line_errors_naming_the_variable():
    moth = flapjax.vehicle("hawkmoth")
    import xarray as xr

    n = 4
    coords = {"phi_amp": ("design", np.full(n, 0.9), {"units": "rad"})}
    good = {c: ("design", np.full(n, 1e-3), {"units": u}) for c, u in
            zip(("Fx", "Fy", "Fz", "Mx", "My", "Mz"), ("N",) * 3 + ("N*m",) * 3, strict=True)}
    ds = xr.Dataset(good, coords=coords, attrs={"n_samples": N})
    with pytest.raises(ValueError, match=r"^data has no channel\(s\) My"):
        flapjax.identify(moth, ds.drop_vars("My"), ("lift_scale",))
    bad = ds.copy()
    bad["Fz"].attrs["units"] = "mN"
    with pytest.raises(ValueError, match=r"^data variable Fz: units 'mN', expected 'N'"):
        flapjax.identify(moth, bad, ("lift_scale",))
    bad = ds.copy()
    bad["phi_amp"].attrs["units"] = "deg"
    with pytest.raises(ValueError, match=r"^data coordinate phi_amp: units 'deg', expected 'rad'"):
        flapjax.identify(moth, bad, ("lift_scale",))
    bad = ds.copy(deep=True)
    bad["Mx"].values[2] = np.nan
    with pytest.raises(ValueError, match=r"^data variable Mx: 1 NaN or infinite sample\(s\), the "
                                         r"first at design index 2"):
        flapjax.identify(moth, bad, ("lift_scale",))
    with pytest.raises(ValueError, match=r"^free: unknown parameter\(s\) wingspan of hawkmoth"):
        flapjax.identify(moth, ds, ("wingspan",))
    bare = ds.copy()
    bare.attrs = {}
    with pytest.raises(ValueError, match=r"^data has no n_samples attribute"):
        flapjax.identify(moth, bare, ("lift_scale",))


@pytest.mark.slow
def test_hawkmoth_truth_recovery_and_an_unidentifiable_set_is_refused(tmp_path, capsys):
    truth = flapjax.vehicle("hawkmoth", lift_scale=1.1, drag_scale=0.93)
    ds, _, _ = _force_table(truth, 24, ("phi_amp", "alpha_amp", "alpha0", "d_phi_amp"), 0,
                            0.01, 1)
    fit = flapjax.identify(flapjax.vehicle("hawkmoth"), ds, ("lift_scale", "drag_scale"))
    assert fit.converged and set(fit.values) == set(fit.std) == {"lift_scale", "drag_scale"}
    for name, want in (("lift_scale", 1.1), ("drag_scale", 0.93)):
        assert abs(fit.values[name] - want) < 3 * fit.std[name], (name, fit.values, fit.std)
        assert fit.std[name] < 0.01
    assert np.allclose(np.diag(fit.correlation), 1.0)
    # the hover attitude does not enter a tethered wrench in body axes: refused, named
    with pytest.raises(ValueError, match=r"^the parameters stroke_plane_angle_deg \(\+1.00\) "
                                         r"cannot be told apart.*condition number is"):
        flapjax.identify(flapjax.vehicle("hawkmoth"), ds, ("lift_scale", "stroke_plane_angle_deg"))
    # the command line on a CSV of the same table, with the figure
    csv = tmp_path / "forces.csv"
    cols = ["phi_amp", "alpha_amp", "alpha0", "d_phi_amp", "Fx", "Fy", "Fz", "Mx", "My", "Mz"]
    units = ["rad"] * 4 + ["N"] * 3 + ["N*m"] * 3
    np.savetxt(csv, np.stack([ds[c].values for c in cols], axis=1), delimiter=",",
               header=",".join(f"{c}[{u}]" for c, u in zip(cols, units, strict=True)),
               comments="")
    png = tmp_path / "fit.png"
    assert main(["identify", "hawkmoth", "--data", str(csv), "--free", "lift_scale,drag_scale",
                 "--samples", str(N), "--json", "--plot", str(png)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["values"]["lift_scale"] == pytest.approx(fit.values["lift_scale"], rel=1e-8)
    assert doc["converged"] and png.stat().st_size > 10_000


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

    # forward mode: the actuators' steady-state shooting has a while loop reverse mode
    # cannot transpose
    _check_derivative(hover_eigenvalue, flapjax.vehicle("robobee"), "hinge_stiffness", 1e-5,
                      1e-5, derivative=jax.jacfwd)


@pytest.mark.slow
def test_hawkmoth_standard_errors_match_a_monte_carlo_over_noise():
    from flapjax.study import identify as ident

    truth = flapjax.vehicle("hawkmoth", lift_scale=1.1, drag_scale=0.93)
    ds, clean, sigma = _force_table(truth, 16, ("phi_amp", "alpha_amp", "alpha0", "d_phi_amp"),
                                    5, 0.01, 6)
    moth = flapjax.vehicle("hawkmoth")
    free = ("lift_scale", "drag_scale")
    weights = dict(zip(("Fx", "Fy", "Fz", "Mx", "My", "Mz"), 1.0 / sigma, strict=True))
    ref = flapjax.identify(moth, ds, free, weights=weights)
    draws = 200
    noise = np.random.default_rng(7).standard_normal((draws, *clean.shape)) * sigma
    values = ident.monte_carlo(moth, ds, free, clean + noise, weights=weights)
    assert values.shape == (draws, 2) and np.all(np.isfinite(values))
    mc_std = values.std(axis=0, ddof=1)
    for k, (name, want) in enumerate(zip(free, (1.1, 0.93), strict=True)):
        assert abs(ref.std[name] / mc_std[k] - 1.0) < 0.3, (name, ref.std, mc_std)
        assert abs(values[:, k].mean() - want) < 3 * mc_std[k] / np.sqrt(draws) + 1e-3 * want
