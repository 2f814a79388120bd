"""The bat: segment kinematics, loader, per-segment loads, symmetry, camber, Monte Carlo, inertia."""

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import central_jacobian

import flapjax
from flapjax.aero.wrench import wrench
from flapjax.frames import rot_x, rot_y, rot_z
from flapjax.kinematics.segments import CHANNELS, fit_series, fourier_basis
from flapjax.vehicles import bat
from flapjax.vehicles.bat.data import WingKinematics, load_kinematics, write_kinematics
from flapjax.vehicles.bat.synthetic import sample_channels

N_AVG = 16  # samples per cycle in the averages here (smooth integrands: trapezoid rule)


@eqx.filter_jit
def instant(vehicle, t, u, v_b, w_b):
    """Per-segment loads and the generic wrench at one instant (one compilation for the tests)."""
    return bat.segment_loads(vehicle, t, u, v_b, w_b), wrench(vehicle, t, u, v_b, w_b)


@eqx.filter_jit
def inertia_at(vehicle, t, u):
    props = bat.wing_mass_properties(vehicle, t, u)
    right = bat.wing_mass_properties(vehicle, t, u, side="right")
    _, dcom = jax.jvp(lambda tt: bat.wing_mass_properties(vehicle, tt, u).com, (t,),
                      (jnp.ones(()),))
    return (bat.wing_points(vehicle, t, u), props, right, vehicle.wing_masses.points(vehicle, t, u),
            bat.wing_point_velocities(vehicle, t, u), dcom)


@pytest.fixture(scope="module")
def vehicle():
    return flapjax.vehicle("bat")


@pytest.fixture(scope="module")
def u(vehicle):
    return np.asarray(vehicle.controls.nominal)


def test_segment_rates_match_central_differences(vehicle, u):
    kin = vehicle.surface.kinematics
    f = float(u[0])
    t, h = 0.013, 1e-6
    motion = eqx.filter_jit(lambda t: kin.motion_at_time(t, u))
    m = motion(jnp.asarray(t))
    m_p, m_m = motion(jnp.asarray(t + h)), motion(jnp.asarray(t - h))
    dR = (np.asarray(m_p.R_sg) - np.asarray(m_m.R_sg)) / (2 * h)
    omega_fd = np.einsum("jin,jkn->ikn", np.asarray(m.R_sg), dR)  # Rᵀ Ṙ = skew(Ω)
    omega_fd = np.stack([omega_fd[2, 1], omega_fd[0, 2], omega_fd[1, 0]])
    np.testing.assert_allclose(m.omega_g, omega_fd, atol=1e-6 * f * 10)
    for exact, field in ((m.velocity_s, "translation_s"), (m.acceleration_s, "velocity_s"),
                         (m.domega_g, "omega_g")):
        fd = (np.asarray(getattr(m_p, field)) - np.asarray(getattr(m_m, field))) / (2 * h)
        np.testing.assert_allclose(exact, fd, rtol=1e-6, atol=1e-6 * np.abs(fd).max())
    R = np.asarray(m.R_sg)
    yaw, roll, pitch = np.asarray(kin.angles(jnp.asarray(t * f), u))[:, 3]
    np.testing.assert_allclose(R[..., 3], rot_z(yaw) @ rot_x(roll) @ rot_y(-pitch), atol=1e-15)
    np.testing.assert_allclose(np.einsum("jin,jkn->ikn", R, R),
                               np.broadcast_to(np.eye(3)[..., None], R.shape), atol=1e-14)


def _noisy_file(tmp_path, sigma, seed=0, n_t=48, drift=0.0):
    times = np.arange(n_t) / (n_t * 9.57)
    values = sample_channels(times * 9.57, n_segments=4)
    values = values + sigma * np.random.default_rng(seed).standard_normal(values.shape)
    values[:, 0] += drift * np.arange(n_t) / n_t
    path = tmp_path / "wing.csv"
    write_kinematics(path, times, values, masses=np.full(4, 1e-4))
    return path, times * 9.57, values


def test_loader_recovers_fourier_coefficients_within_noise(tmp_path):
    sigma, n_t, harmonics = 5e-4, 48, 5
    clean = sample_channels(np.arange(n_t) / n_t, n_segments=4)
    truth, _ = fit_series(np.arange(n_t) / n_t, clean, harmonics)
    path, _, _ = _noisy_file(tmp_path, 0.0, n_t=n_t)
    exact = load_kinematics(path, harmonics=harmonics)
    np.testing.assert_allclose(exact.coefficients, truth, atol=1e-12)
    assert exact.frequency_hz == pytest.approx(9.57, rel=1e-12)
    np.testing.assert_allclose(exact.masses, 1e-4)
    path, _, _ = _noisy_file(tmp_path, sigma, n_t=n_t)
    noisy = load_kinematics(path, harmonics=harmonics)
    # least squares on n samples: each coefficient's error has sd σ·sqrt(2/n) (σ/sqrt(n) for a₀)
    err = np.abs(noisy.coefficients - truth)
    assert err.max() < 5 * sigma * np.sqrt(2.0 / n_t)
    assert err.max() > 0.2 * sigma * np.sqrt(2.0 / n_t)  # the noise is really there
    dof = np.sqrt((n_t - (2 * harmonics + 1)) / n_t)
    np.testing.assert_allclose(noisy.residual_rms.mean(), sigma * dof, rtol=0.15)


@pytest.mark.parametrize("damage, match", [
    (lambda rows: rows.__setitem__(5, rows[5].replace(",", ",,", 1).rsplit(",", 1)[0]),
     r"line 6, column 'segment'"),
    (lambda rows: rows.__setitem__(7, rows[7].split(",", 3)[0] + ",1,abc," +
                                   rows[7].split(",", 3)[3]), r"line 8, column 'x_m': not a number"),
    (lambda rows: rows.__setitem__(9, ",".join(rows[9].split(",")[:8] + ["0.0"] +
                                               rows[9].split(",")[9:])), r"line 10, column 'chord_m'"),
    (lambda rows: rows.__setitem__(4, ",".join(rows[4].split(",")[:-1] + ["-1e-3"])),
     r"line 5, column 'mass_kg': must be ≥ 0"),
    (lambda rows: rows.__setitem__(6, ",".join(rows[6].split(",")[:3] + [""] +
                                               rows[6].split(",")[4:])), r"line 7, column 'y_m': missing"),
    (lambda rows: rows.__setitem__(0, rows[0].replace("width_m", "span_m")), r"lacks column\(s\) width_m"),
])
def test_loader_rejects_malformed_files(tmp_path, damage, match):
    path, _, _ = _noisy_file(tmp_path, 0.0, n_t=16)
    rows = path.read_text().splitlines()
    damage(rows)
    path.write_text("\n".join(rows) + "\n")
    with pytest.raises(ValueError, match=match):
        load_kinematics(path, harmonics=3)


def test_loader_rejects_non_periodic_data(tmp_path):
    path, _, _ = _noisy_file(tmp_path, 0.0, n_t=32, drift=0.05)
    with pytest.raises(ValueError, match=r"segment 0, column 'x_m': not periodic"):
        load_kinematics(path, harmonics=3)


@pytest.mark.slow
def test_segment_loads_sum_to_the_generic_wrench(vehicle, u):
    v_b, w_b = jnp.array([4.6, 0.3, -0.2]), jnp.array([0.4, -0.7, 0.5])
    for t in (0.0, 0.031):
        (points, forces, moments), w = instant(vehicle, jnp.asarray(t), u, v_b, w_b)
        assert points.shape == forces.shape == moments.shape == (2, 10, 3)
        np.testing.assert_allclose(bat.loads_wrench(points, forces, moments), w,
                                   rtol=1e-12, atol=1e-15)


@pytest.mark.slow
def test_mirror_symmetry_in_straight_flight(vehicle, u):
    v_b = bat.flight_velocity(vehicle)
    (points, forces, moments), w = instant(vehicle, jnp.asarray(0.02), u, v_b, jnp.zeros(3))
    mirror = np.diag([1.0, -1.0, 1.0])
    np.testing.assert_allclose(points[1], points[0] @ mirror, atol=1e-15)
    np.testing.assert_allclose(forces[1], forces[0] @ mirror, atol=1e-15)
    w = np.asarray(w)
    avg = np.asarray(flapjax.averaged_wrench(vehicle, u, N_AVG, velocity_b=v_b))
    for x in (w, avg):
        scale = np.abs(x[[0, 2]]).max()
        assert np.abs(x[[1, 3, 5]]).max() < 1e-14 * scale  # side force, roll and yaw moment
        assert abs(x[2]) > 0.1  # and a real lift


def _steady_wing(alpha, alpha0, n=10, chord=0.05, width=0.02, harmonics=5):
    """Flat segments held at pitch ``alpha`` and zero-lift angle ``alpha0``: a constant series."""
    coef = np.zeros((n, len(CHANNELS), 2 * harmonics + 1))
    coef[:, 1, 0] = 0.02 + width * (np.arange(n) + 0.5)
    coef[:, 5, 0], coef[:, 6, 0], coef[:, 7, 0], coef[:, 8, 0] = alpha, chord, width, alpha0
    return WingKinematics(coefficients=coef, frequency_hz=9.57)


def test_steady_translation_matches_the_cambered_plate(vehicle):
    alpha, alpha0, speed = 0.2, -0.1, 4.75
    v = flapjax.vehicle("bat", kinematics=_steady_wing(alpha, alpha0))
    v = eqx.tree_at(lambda x: x.surfaces[0].aero.inflow.lift, v, jnp.asarray(0.0))  # no downwash
    # a held wing: the cycle average is the steady force (same compiled average as the others)
    w = np.asarray(flapjax.averaged_wrench(v, None, N_AVG, velocity_b=np.array([speed, 0, 0])))
    q_area = 0.5 * 1.225 * speed**2 * 0.05 * 0.02 * 10 * 2  # both wings, ten segments each
    lift = q_area * 1.8 * np.sin(2 * (alpha - alpha0))
    drag = q_area * (1.03 - 0.97 * np.cos(2 * (alpha - alpha0)))
    np.testing.assert_allclose([w[2], -w[0]], [lift, drag], rtol=1e-12)
    flat = flapjax.averaged_wrench(v, np.array([9.57, 1.0, 0.0, 0.0]), N_AVG,
                                   velocity_b=np.array([speed, 0, 0]))
    assert float(flat[2]) == pytest.approx(q_area * 1.8 * np.sin(2 * alpha), rel=1e-12)


def test_camber_raises_lift(vehicle):
    study = bat.camber_study(vehicle, n_samples=N_AVG)
    assert study["with_camber"]["lift_N"] > study["without_camber"]["lift_N"]
    assert study["lift_increase_N"] == pytest.approx(
        study["with_camber"]["lift_N"] - study["without_camber"]["lift_N"])
    assert 0.05 < study["lift_increase_fraction"] < 1.0


@pytest.mark.slow
def test_monte_carlo_spread_vanishes_and_shrinks_with_the_uncertainty(vehicle):
    key = jax.random.PRNGKey(3)
    runs = {s: bat.monte_carlo(vehicle, 6, key, n_samples=N_AVG, scale=s) for s in (0.0, 0.25, 1.0)}
    nominal = np.asarray(flapjax.averaged_wrench(vehicle, None, N_AVG,
                                                 velocity_b=bat.flight_velocity(vehicle)))
    for k, name in enumerate(bat.studies.WRENCH_NAMES):
        assert runs[0.0]["std"][name] < 1e-12 * (1 + abs(nominal[k]))
        assert runs[0.0]["mean"][name] == pytest.approx(nominal[k], abs=1e-12)
    for name in ("Fx_N", "Fz_N", "My_Nm"):
        assert runs[1.0]["std"][name] > 0
        ratio = runs[0.25]["std"][name] / runs[1.0]["std"][name]
        assert 0.2 < ratio < 0.3  # linear in the input spread for small uncertainties
    with pytest.raises(ValueError, match="n must be an integer"):
        bat.monte_carlo(vehicle, 1, key)


@pytest.mark.slow
def test_effectiveness_matches_central_differences(vehicle, u):
    v_b = np.asarray(bat.flight_velocity(vehicle))
    eff = flapjax.control_effectiveness(vehicle, u, N_AVG, velocity_b=v_b)
    j = vehicle.controls.index("amplitude_scale")

    def avg(x):
        uu = u.copy()
        uu[j] = x[0]
        return flapjax.averaged_wrench(vehicle, uu, N_AVG, velocity_b=v_b)

    fd = central_jacobian(avg, [u[j]], [1e-5])[:, 0]
    np.testing.assert_allclose(eff.column("amplitude_scale"), fd, rtol=1e-6,
                               atol=1e-8 * np.abs(fd).max())


@pytest.mark.slow
def test_wing_mass_properties_follow_the_bones(vehicle, u):
    (masses, x), props, right, (m2, x2), (m, _, vel), dcom = inertia_at(vehicle, jnp.asarray(0.04), u)
    assert float(props.mass) == pytest.approx(0.5 * 0.21 * 0.034, rel=1e-12)
    assert np.all(np.diff(np.asarray(masses)) < 0)  # proximal heavier
    np.testing.assert_allclose(props.com, masses @ x / masses.sum(), rtol=1e-12)
    axes = np.asarray(props.principal_axes)
    np.testing.assert_allclose(axes.T @ np.asarray(props.inertia) @ axes,
                               np.diag(props.principal_moments), atol=1e-14)
    assert np.linalg.det(axes) == pytest.approx(1.0)
    np.testing.assert_allclose(right.com, np.asarray(props.com) * [1, -1, 1], atol=1e-15)
    assert m2.shape == (2, 10) and x2.shape == (2, 10, 3)
    np.testing.assert_allclose(x2[0], x, atol=1e-15)
    # the points move: the CoM's velocity by jvp in t is the mass-weighted bone velocity
    np.testing.assert_allclose(dcom, m @ vel / m.sum(), rtol=1e-12)
    assert np.linalg.norm(dcom) > 0.1


def test_bad_inputs_are_refused():
    good = bat.synthetic_kinematics(n_segments=3, harmonics=2, samples=16)
    coef = np.array(good.coefficients)
    coef[1, 6, 0] = 0.0  # a zero mean chord
    with pytest.raises(ValueError, match="segment 1: chord_m must stay positive"):
        flapjax.vehicle("bat", kinematics=WingKinematics(coef, 9.57))
    coef = np.array(good.coefficients)
    coef[2, 4, 1] = np.nan
    with pytest.raises(ValueError, match="segment 2, channel roll_rad has non-finite"):
        flapjax.vehicle("bat", kinematics=WingKinematics(coef, 9.57))
    with pytest.raises(ValueError, match="segment 0 has -0.001"):
        flapjax.vehicle("bat", kinematics=WingKinematics(good.coefficients, 9.57,
                                                         masses=np.array([-1e-3, 1e-3, 1e-3])))
    with pytest.raises(ValueError, match="frequency_hz must be positive"):
        flapjax.vehicle("bat", kinematics=WingKinematics(good.coefficients, 0.0))
    with pytest.raises(ValueError, match="flap_amplitude_deg must be finite"):
        bat.synthetic_kinematics(flap_amplitude_deg=float("nan"))
    with pytest.raises(ValueError, match="mass_g must be positive"):
        flapjax.vehicle("bat", kinematics=good, mass_g=-34.0)
    with pytest.raises(ValueError, match="unknown bat parameter"):
        flapjax.vehicle("bat", kinematics=good, wingspan=1.0)
    small = flapjax.vehicle("bat", kinematics=good)
    with pytest.raises(ValueError, match="added_mass=True is not available for articulated"):
        aero = dataclasses.replace(small.surfaces[0].aero, added_mass=True)
        eqx.tree_at(lambda v: v.surfaces[0].aero, small, aero).check()


def test_fourier_fit_is_exact_for_band_limited_series():
    phase = np.arange(12) / 12
    coef = np.random.default_rng(1).standard_normal((2, 7))
    values = coef @ fourier_basis(phase, 3)
    fitted, rms = fit_series(phase, values, 3)
    np.testing.assert_allclose(fitted, coef, atol=1e-12)
    assert rms.max() < 1e-12
    with pytest.raises(ValueError, match="needs at least 7 distinct phases"):
        fit_series(phase[:5], values[:, :5], 3)


@pytest.mark.slow
def test_forward_flight_fed_to_inverse_mode_returns_its_blade_element_forces():
    """Round trip: the body path of a forward run (dense output) through inverse mode.

    On the trunk's six rows the generalised forces the path requires equal the
    blade-element forces that drove it (a three-segment synthetic wing keeps the
    compilation short).
    """
    import diffrax

    from flapjax.dynamics.articulated import ArticulatedFlight
    from flapjax.dynamics.rigid_body import rotation

    small = flapjax.vehicle("bat", kinematics=bat.synthetic_kinematics(n_segments=3, harmonics=2))
    u = small.controls.nominal
    field = ArticulatedFlight(small)
    t1 = 0.3 * float(small.period(u))
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(lambda t, y, a: field(t, y, a)), diffrax.Tsit5(), 0.0, t1, None,
        bat.level_flight_state(small), args=u, saveat=diffrax.SaveAt(dense=True),
        stepsize_controller=diffrax.PIDController(rtol=1e-12, atol=1e-14), max_steps=20000)

    def path(t):
        y = sol.evaluate(t)
        return y[0:3], rotation(y[3:7])

    inv = bat.inverse_dynamics(small, path, times=np.linspace(0.1 * t1, 0.9 * t1, 4), u=u)
    trunk, aero = inv.residual[:, :6], inv.aerodynamic[:, :6]
    rel = np.linalg.norm(trunk, axis=1) / np.linalg.norm(aero, axis=1)
    print(f"trunk residual / blade-element force: {rel.max():.2e}")
    assert rel.max() < 1e-6
    assert inv.names[:3] == ("F_x_w", "F_y_w", "F_z_w") and inv.units[3] == "N·m"
