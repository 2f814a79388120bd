"""Identification from data: force tables, tethered force series and free-flight trajectories
(truth recovery, Monte Carlo standard errors, refusals and one-line errors), leaf selectors,
and the refit of published force-coefficient curves."""

import json

import jax.numpy as jnp
import numpy as np
import pytest

import flapjax
from flapjax.cli import main

N = 16  # quadrature samples: the machinery is under test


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


def test_rebuilds_of_equal_vehicles_are_one_static_key():
    """The preset rebuild that :func:`flapjax.identify`'s jitted model holds as a static field
    is equal (and equally hashed) for equal vehicles, so a second fit compiles nothing; a
    vehicle built with another value or option is another key."""
    from flapjax.vehicles import parameters as vp

    one, two = (vp.builder(flapjax.vehicle("hawkmoth"))[0] for _ in range(2))
    assert one == two and hash(one) == hash(two) and one is not two
    assert one != vp.builder(flapjax.vehicle("hawkmoth", mass=1.7e-3))[0]
    assert one != vp.PresetBuild("hawkmoth", one.base, {"n_strips": 20})
    assert one != vp.PresetBuild("robobee", one.base, one.options)
    v = one({"mass": 1.7e-3})
    np.testing.assert_allclose(float(v.mass), 1.7e-3, rtol=1e-15)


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


@pytest.mark.slow
def test_a_selector_of_array_leaves_is_fitted_like_a_parameter():
    """``free`` as a selector: the air density leaf of a force table built with 10 % more
    air comes back exactly, named ``leaf0``; a non-array selection is refused."""
    import equinox as eqx

    moth = flapjax.vehicle("hawkmoth")
    rho = lambda v: v.surfaces[0].aero.rho  # noqa: E731
    truth = eqx.tree_at(rho, moth, 1.1 * 1.225)
    us = np.asarray(moth.controls.nominal)[None] * np.array([[1.0], [0.9], [1.1]])
    w = np.stack([np.asarray(flapjax.averaged_wrench(truth, u, N)) for u in us])
    import xarray as xr

    c = moth.controls
    ds = xr.Dataset({n: ("design", w[:, k], {"units": unit}) for k, (n, unit) in enumerate(
        zip(("Fx", "Fy", "Fz", "Mx", "My", "Mz"), ("N",) * 3 + ("N*m",) * 3, strict=True))},
        coords={n: ("design", us[:, k], {"units": c.units[k]}) for k, n in enumerate(c.names)},
        attrs={"n_samples": N})
    fit = flapjax.identify(moth, ds, rho)
    assert fit.names == ("leaf0",) and fit.values["leaf0"] == pytest.approx(1.1 * 1.225, rel=1e-9)
    with pytest.raises(ValueError, match=r"^free: the selector's leaf 0 is str"):
        flapjax.identify(moth, ds, lambda v: v.name)


@pytest.mark.slow
def test_robobee_truth_recovery_of_lift_coefficient_and_rotational_damping():
    """The issue's case: a force table of a RoboBee built with other coefficients (0.1 % noise
    per unit group, weighted by it) gives them back from the published vehicle, as dicts keyed
    by name, within 3σ.  (The two are 98 % correlated in averaged forces: at 1 % noise the
    rotational damping's standard error is about 40 % of its value.)"""
    truth = {"lift_coefficient": 1.1 * 1.8, "rotational_damping": 0.9 * 5.0}
    ds, _, sigma = _force_table(flapjax.vehicle("robobee", **truth), 6,
                                ("phi0", "phi_p", "phi_r"), 2, 1e-3, 3)
    weights = dict(zip(("Fx", "Fy", "Fz", "Mx", "My", "Mz"), 1.0 / sigma, strict=True))
    fit = flapjax.identify(flapjax.vehicle("robobee"), ds, tuple(truth), weights=weights)
    assert fit.converged and set(fit.values) == set(fit.std) == set(truth)
    for name, want in truth.items():
        assert abs(fit.values[name] - want) < 3 * fit.std[name], (name, fit.values, fit.std)
        assert fit.std[name] < 0.1 * want, (name, fit.values, fit.std)


@pytest.mark.slow
def test_a_tethered_force_series_recovers_the_scales_with_monte_carlo_errors(tmp_path):
    """Series over whole wingbeats (4 designs × 32 phases, 1 % noise per unit group): truth
    within 3σ, the standard errors within 30 % of a vmapped Monte Carlo of 200 draws, and
    the long CSV layout reads back to the same fit."""
    from flapjax.study import identify as ident

    truth = flapjax.vehicle("hawkmoth", lift_scale=1.1, drag_scale=0.93)
    d = flapjax.random_design(truth, 4, names=("phi_amp", "alpha_amp", "alpha0", "d_phi_amp"),
                              key=3)
    phase = np.arange(32) / 32
    ds = ident.series_dataset(truth, d, phase)
    names = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
    clean = np.stack([ds[c].values for c in names], axis=-1)
    sigma = _group_sigma(clean.reshape(-1, 6), 0.01)
    rng = np.random.default_rng(4)
    for k, c in enumerate(names):
        ds[c].values = clean[..., k] + sigma[k] * rng.standard_normal(clean.shape[:2])
    moth = flapjax.vehicle("hawkmoth")
    free = ("lift_scale", "drag_scale")
    weights = dict(zip(names, 1.0 / sigma, strict=True))
    fit = flapjax.identify(moth, ds, free, weights=weights)
    assert fit.converged and fit.predicted.shape == (4, 32, 6)
    for name, want in (("lift_scale", 1.1), ("drag_scale", 0.93)):
        assert abs(fit.values[name] - want) < 3 * fit.std[name], (name, fit.values, fit.std)
    draws = 200
    noise = np.random.default_rng(5).standard_normal((draws, *clean.shape)) * sigma
    values = ident.monte_carlo(moth, ds, free, clean + noise, weights=weights,
                                start=fit.values)
    mc_std = values.std(axis=0, ddof=1)
    for k, name in enumerate(free):
        assert abs(fit.std[name] / mc_std[k] - 1.0) < 0.3, (name, fit.std, mc_std)
    # one CSV row per sample; rows with equal controls are one design
    csv = tmp_path / "series.csv"
    cols = ["phi_amp", "alpha_amp", "alpha0", "d_phi_amp"]
    rows = [[ds[c].values[i] for c in cols] + [p] + [ds[n].values[i, j] for n in names]
            for i in range(4) for j, p in enumerate(phase)]
    head = [f"{c}[rad]" for c in cols] + ["phase[1]"] + [f"{n}[{u}]" for n, u in
                                                         zip(names, ["N"] * 3 + ["N*m"] * 3,
                                                             strict=True)]
    np.savetxt(csv, np.array(rows), delimiter=",", header=",".join(head), comments="")
    again = flapjax.identify(moth, ident.load_forces(csv), free, weights=weights)
    for name in free:
        assert again.values[name] == pytest.approx(fit.values[name], rel=1e-9)
    with pytest.raises(ValueError, match=r"every set of control values needs one row at each"):
        np.savetxt(csv, np.array(rows[:-1]), delimiter=",", header=",".join(head), comments="")
        ident.load_forces(csv)


@pytest.mark.slow
def test_a_free_flight_trajectory_recovers_the_scales_with_monte_carlo_errors(tmp_path):
    """Poses of an open-loop flight (a pitch-bias step at the third of 7 half-wingbeat
    samples; 0.1 mm and 0.1° noise after the first sample, which sets the start; 8 equal
    solver steps per sample, in the data and the model): truth within 3σ, standard errors
    within 30 % of a vmapped Monte Carlo of 200 draws, and the CSV layout (a time[s]
    column) reads back to the same fit."""
    from flapjax.study import identify as ident

    truth = flapjax.vehicle("hawkmoth", lift_scale=1.1, drag_scale=0.93)
    moth = flapjax.vehicle("hawkmoth")
    trim = flapjax.hover_trim(moth)
    n, dt = 7, 0.5 * float(moth.period(trim.u))
    u = np.repeat(np.asarray(trim.u)[None], n, axis=0)
    u[2:, moth.controls.index("alpha0")] += 0.05
    f = flapjax.fly(truth, flapjax.Schedule(jnp.asarray(u)), None, (n - 1) * dt, control_dt=dt,
                    saves=1, steps=8)
    ds = ident.trajectory_dataset(truth, f)
    np.testing.assert_allclose(np.stack([ds[c].values for c in moth.controls.names], axis=1), u,
                               atol=1e-15)
    names = ("x", "y", "z", "yaw", "pitch", "roll")
    clean = np.stack([ds[c].values for c in names], axis=-1)[1:]
    sigma = np.array([1e-4] * 3 + [np.deg2rad(0.1)] * 3)
    rng = np.random.default_rng(8)
    for k, c in enumerate(names):
        ds[c].values[1:] = clean[:, k] + sigma[k] * rng.standard_normal(n - 1)
    free = ("lift_scale", "drag_scale")
    weights = dict(zip(names, 1.0 / sigma, strict=True))
    fit = flapjax.identify(moth, ds, free, weights=weights, flight_steps=8)
    assert fit.converged and fit.predicted.shape == (n - 1, 6)
    assert set(fit.residual_rms) == set(names)
    for name, want in (("lift_scale", 1.1), ("drag_scale", 0.93)):
        assert abs(fit.values[name] - want) < 3 * fit.std[name], (name, fit.values, fit.std)
    draws = 200
    noise = np.random.default_rng(9).standard_normal((draws, *clean.shape)) * sigma
    values = ident.monte_carlo(moth, ds, free, clean + noise, weights=weights,
                                start=fit.values, flight_steps=8)
    mc_std = values.std(axis=0, ddof=1)
    for k, name in enumerate(free):
        assert abs(fit.std[name] / mc_std[k] - 1.0) < 0.3, (name, fit.std, mc_std)
    csv = tmp_path / "flight.csv"
    cols = ["time", *names, *moth.controls.names]
    units = ["s", "m", "m", "m", "rad", "rad", "rad", *moth.controls.units]
    table_ = np.stack([ds[c].values for c in cols], axis=1)
    np.savetxt(csv, table_, delimiter=",", comments="",
               header=",".join(f"{c}[{u}]" for c, u in zip(cols, units, strict=True)))
    again = flapjax.identify(moth, ident.load_forces(csv), free, weights=weights,
                             flight_steps=8)
    for name in free:
        assert again.values[name] == pytest.approx(fit.values[name], rel=1e-8)
    with pytest.raises(ValueError, match=r"^a trajectory needs its controls"):
        flapjax.identify(moth, ds.drop_vars(list(moth.controls.names)), free)


@pytest.mark.slow
def test_the_published_dickinson_fits_are_refitted_from_samples_of_their_curves():
    """Samples of the published C_L(α), C_D(α) every 5° from 0 to 90°: from a start 5–30 %
    off, the eight published numbers come back exactly from clean samples, and within 3σ
    from samples with 0.02 noise."""
    from flapjax.aero.coefficients import Dickinson1999
    from flapjax.study.coefficients import fit_coefficients

    published = Dickinson1999()
    alpha = np.deg2rad(np.arange(0.0, 91.0, 5.0))
    c_l, c_d = (np.asarray(c) for c in published.fit(jnp.asarray(alpha)))
    start = Dickinson1999(lift_mean=0.2, lift_amplitude=1.4, lift_rate=2.0, lift_offset_deg=5.0,
                          drag_mean=1.7, drag_amplitude=1.4, drag_rate=1.9, drag_offset_deg=7.0)
    exact = fit_coefficients(start, alpha, c_l, c_d)
    assert exact.converged and len(exact.names) == 8
    for name in exact.names:
        assert exact.values[name] == pytest.approx(getattr(published, name), rel=1e-9), name
    rng = np.random.default_rng(0)
    noisy = fit_coefficients(start, alpha, c_l + 0.02 * rng.standard_normal(alpha.size),
                             c_d + 0.02 * rng.standard_normal(alpha.size))
    for name in noisy.names:
        assert abs(noisy.values[name] - getattr(published, name)) < 3 * noisy.std[name], name
    assert noisy.residual_rms["C_L"] == pytest.approx(0.02, rel=0.5)
    with pytest.raises(ValueError, match=r"^free: closure_power is not a float field"):
        fit_coefficients(start, alpha, c_l, c_d, free=("closure_power",))
    with pytest.raises(ValueError, match=r"^alpha, c_l and c_d must be samples of one length, "
                                         r"got 19, 18, 19$"):
        fit_coefficients(start, alpha, c_l[:-1], c_d)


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
