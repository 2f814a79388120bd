"""Linearised cycle-averaged hover model, modes, LQR, state-space export, stability derivatives."""

import control
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import central_jacobian

import flapjax
from flapjax.analysis.linearize import (
    LATERAL_STATES,
    LONGITUDINAL_STATES,
    STATE_NAMES,
    LinearModel,
    attitude_of,
    averaged_vector_field,
    euler_rates,
    lqr,
    modes,
    to_statespace,
)
from flapjax.analysis.stability import nondimensionalise, stability_derivatives
from flapjax.frames import skew


@pytest.fixture(scope="module")
def model(hawkmoth, trim):
    return flapjax.linearize(hawkmoth, trim)


def test_trim_is_an_equilibrium_of_the_averaged_model(model):
    np.testing.assert_allclose(model.equilibrium_residual, 0.0, atol=1e-11)
    assert model.state_names == STATE_NAMES
    assert model.A.shape == (12, 12) and model.B.shape == (12, 12)


def test_A_and_B_match_central_differences(hawkmoth, model):
    f = jax.jit(lambda x, u: averaged_vector_field(hawkmoth, x, u, n_samples=128))
    x0, u0 = model.x_trim, model.u_trim
    a_fd = central_jacobian(lambda x: f(jnp.asarray(x), u0), x0, 1e-6 * model.state_scale)
    b_fd = central_jacobian(lambda u: f(x0, jnp.asarray(u)), u0, 1e-6 * model.input_scale)
    for exact, fd in ((model.A, a_fd), (model.B, b_fd)):
        scale = np.max(np.abs(exact), axis=1, keepdims=True)
        zero = scale[:, 0] == 0
        assert np.all(np.abs(fd[zero]) < 1e-12)  # rows with exact zeros
        assert np.max(np.abs(exact - fd)[~zero] / scale[~zero]) < 1e-6


def test_euler_kinematics_match_rotation_rate():
    eul = jnp.array([0.3, -0.6, 1.1])
    w = jnp.array([0.7, -0.2, 0.4])
    r, dr = jax.jvp(attitude_of, (eul,), (euler_rates(eul, w),))
    np.testing.assert_allclose(np.asarray(dr), np.asarray(r @ skew(w)), atol=1e-14)


def test_analytic_system_eigenvalues_recovered_exactly():
    # longitudinal: an oscillatory pair (-0.5 ± 2j) and a real root 3 (unstable);
    # lateral: a pair (0.2 ± 1j) and a real root -4; position/yaw states neutral
    a = np.zeros((12, 12))
    ix = {n: i for i, n in enumerate(STATE_NAMES)}
    a[np.ix_([ix["u"], ix["q"]], [ix["u"], ix["q"]])] = [[-0.5, 2.0], [-2.0, -0.5]]
    a[ix["w"], ix["w"]] = 3.0
    a[np.ix_([ix["v"], ix["p"]], [ix["v"], ix["p"]])] = [[0.2, 1.0], [-1.0, 0.2]]
    a[ix["r"], ix["r"]] = -4.0
    m = LinearModel(A=a, B=np.eye(12)[:, :2], input_names=("a", "b"))
    md = modes(m)
    lam = np.sort_complex(md.eigenvalues)
    expect = np.sort_complex(np.array([-0.5 + 2j, -0.5 - 2j, 3.0, 0.2 + 1j, 0.2 - 1j, -4.0]
                                      + [0.0] * 6))
    np.testing.assert_allclose(lam, expect, atol=1e-14)
    by = {(round(x.eigenvalue.real, 9), round(x.eigenvalue.imag, 9)): x for x in md}
    osc = by[(-0.5, 2.0)]
    assert osc.group == "longitudinal" and osc.kind == "stable oscillatory"
    assert osc.damping_ratio == pytest.approx(0.5 / np.sqrt(4.25), abs=1e-14)
    assert osc.natural_frequency == pytest.approx(np.sqrt(4.25), abs=1e-14)
    assert osc.period == pytest.approx(np.pi, abs=1e-14)
    assert osc.time_to_half == pytest.approx(np.log(2) / 0.5, abs=1e-14)
    div = by[(3.0, 0.0)]
    assert div.group == "longitudinal" and div.kind == "unstable real"
    assert div.time_to_double == pytest.approx(np.log(2) / 3.0, abs=1e-14)
    assert div.damping_ratio == -1.0
    lat = by[(0.2, 1.0)]
    assert lat.group == "lateral" and lat.time_to_double == pytest.approx(np.log(2) / 0.2)
    assert by[(-4.0, 0.0)].group == "lateral"
    assert sum(x.kind == "neutral" for x in md) == 6
    assert not md.stable


def test_hawkmoth_modes_split_into_longitudinal_and_lateral(model):
    md = model.modes()
    assert len(md.longitudinal) == 6 and len(md.lateral) == 6
    lon = np.sort_complex(np.linalg.eigvals(model.submodel(LONGITUDINAL_STATES).A))
    np.testing.assert_allclose(np.sort_complex([m.eigenvalue for m in md.longitudinal]), lon,
                               atol=1e-9 * np.max(np.abs(lon)))
    for m in md:
        assert m.longitudinal_fraction in (pytest.approx(0.0, abs=1e-12), pytest.approx(1.0))
    # position and heading are neutral: four zero roots
    assert sum(m.kind == "neutral" for m in md) == 4
    assert "eigenvalue" in md.table()
    assert set(LATERAL_STATES) | set(LONGITUDINAL_STATES) == set(STATE_NAMES)


def test_lqr_stabilises_and_matches_python_control(model):
    sol = lqr(model)
    k, s, e = sol
    assert k.shape == (12, 12) and np.all(e.real < 0)
    q = np.diag(1.0 / model.state_scale**2)
    r = np.diag(1.0 / model.input_scale**2)
    k_ref, _, _ = control.lqr(model.A, model.B, q, r)
    np.testing.assert_allclose(k, k_ref, rtol=1e-6, atol=1e-9 * np.max(np.abs(k_ref)))
    # design with the six symmetric inputs plus three antisymmetric ones only
    names = ("phi_amp", "phi0", "alpha0", "d_phi_amp", "d_phi0", "d_alpha0")
    sub = model.lqr(inputs=names)
    unused = [i for i, n in enumerate(model.input_names) if n not in names]
    assert np.all(sub.K[unused] == 0) and np.all(sub.E.real < 0)
    assert np.all(np.linalg.eigvals(model.A - model.B @ sub.K).real < 0)


def test_statespace_export(model):
    sys = to_statespace(model)
    assert isinstance(sys, control.StateSpace)
    assert list(sys.input_labels) == list(model.input_names)
    assert list(sys.state_labels) == list(STATE_NAMES)
    np.testing.assert_allclose(np.sort_complex(sys.poles()),
                               np.sort_complex(np.linalg.eigvals(model.A)), atol=1e-9)


@pytest.mark.slow
def test_stability_derivatives(hawkmoth, trim, model):
    sd = stability_derivatives(hawkmoth, trim)
    m = float(hawkmoth.mass)
    i = {n: k for k, n in enumerate(STATE_NAMES)}
    # the velocity block of A is the force derivatives over the mass at rest
    assert sd["X_u"] == pytest.approx(m * model.A[i["u"], i["u"]], rel=1e-12)
    assert sd["Z_w"] == pytest.approx(m * model.A[i["w"], i["w"]], rel=1e-12)
    j = np.asarray(hawkmoth.inertia_b)
    np.testing.assert_allclose(np.linalg.solve(j, sd.matrix[3:]),
                               model.A[9:12, 6:12], rtol=1e-9, atol=1e-9)
    # against central differences of the public averaged wrench
    w = lambda s: flapjax.averaged_wrench(hawkmoth, trim.u, velocity_b=s[:3], omega_b=s[3:])
    fd = central_jacobian(w, np.zeros(6), np.array([1e-5] * 3 + [1e-4] * 3))
    col = np.max(np.abs(sd.matrix), axis=0, keepdims=True)
    assert np.max(np.abs(sd.matrix - fd) / col) < 1e-6
    # mirror symmetry: longitudinal forces do not depend on lateral motion
    for name in ("X_v", "X_p", "X_r", "Z_v", "M_p", "Y_u", "L_w", "N_q"):
        assert abs(sd[name]) < 1e-15
    # hover damping: X_u < 0, Z_w < 0
    assert sd["X_u"] < 0 and sd["Z_w"] < 0
    ref = sd.reference
    phi_amp = float(trim.value("phi_amp"))
    u_ref = 2 * (2 * phi_amp) * ref["R_m"] * ref["frequency_Hz"]
    assert ref["U_ref_m_s"] == pytest.approx(u_ref, rel=1e-12)
    c = ref["c_bar_m"]
    q = ref["rho_kg_m3"] * u_ref * ref["S_m2"]
    assert sd.nondim("X_u") == pytest.approx(sd["X_u"] / q, rel=1e-12)
    assert sd.nondim("M_q") == pytest.approx(sd["M_q"] / (q * c * c), rel=1e-12)
    np.testing.assert_allclose(nondimensionalise(sd.matrix, u_ref, ref["S_m2"], c,
                                                 ref["rho_kg_m3"]), sd.nondimensional)
    assert sd.unit("M_q") == "N*m/(rad/s)"
    # read off the linear model's A (what the report does): the same derivatives and reference
    read = stability_derivatives(hawkmoth, trim, linear=model)
    assert np.max(np.abs(read.matrix - sd.matrix) / col) < 1e-12
    assert read.reference == sd.reference
    with pytest.raises(ValueError, match="a linear model about other controls"):
        stability_derivatives(hawkmoth, np.asarray(trim.u) * 1.01, linear=model)
    with pytest.raises(ValueError, match="linear must be the LinearModel"):
        stability_derivatives(hawkmoth, trim, linear=model.A)
    with pytest.raises(ValueError, match="X_u"):
        sd["X_z"]


def test_linearize_refuses_a_failed_trim(hawkmoth, trim):
    import equinox as eqx

    bad = eqx.tree_at(lambda r: r.status, trim, flapjax.Status.residual_too_large)
    with pytest.raises(flapjax.TrimError, match="cannot linearise"):
        flapjax.linearize(hawkmoth, bad)


def test_bad_model_shapes():
    with pytest.raises(ValueError, match="B must have shape"):
        LinearModel(A=np.eye(12), B=np.ones((3, 2)))
    with pytest.raises(ValueError, match="Q must have shape"):
        lqr(LinearModel(A=-np.eye(12), B=np.eye(12)), Q=np.eye(3))


def test_cli_trim_linearize_and_report_section(hawkmoth, model, tmp_path, capsys):
    import json

    from flapjax.cli import main
    from flapjax.cli.analysis import report_trim_section

    assert main(["trim", "hawkmoth", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["converged"] and doc["free"] == ["phi_amp", "phi0", "alpha0"]
    assert max(abs(x) for x in doc["residual"]) <= 1e-9
    assert main(["trim", "hawkmoth", "--mass-g", "30"]) == 2
    err = capsys.readouterr().err.strip()
    assert "hover trim of hawkmoth did not converge" in err and "--mass-g 30" in err
    assert len(err.splitlines()) == 1
    assert main(["linearize", "hawkmoth"]) == 0
    out = capsys.readouterr().out
    assert "unstable oscillatory" in out and "X_u" not in out and "M [N*m]" in out
    summary, files, text = report_trim_section(hawkmoth, tmp_path, 128)
    assert summary["trim_converged"] and not summary["hover_stable"]
    assert {p.name for p in files} == {"trim.json", "stability_derivatives.json",
                                       "linear_model.json", "eigenvalues.png"}
    assert all(p.exists() for p in files) and "hover modes" in text


def _sorted(z):
    z = np.asarray(z)
    return z[np.lexsort((np.round(z.imag, 9), np.round(z.real, 9)))]


@pytest.mark.slow
def test_change_of_body_axes_leaves_modes_and_floquet_multipliers_unchanged(hawkmoth, trim):
    """The same physical hawkmoth in anatomical axes: same trim, eigenvalues, multipliers."""
    from flapjax.frames import rot_y
    from flapjax.vehicles.hawkmoth import DEFAULTS

    R_ab = rot_y(np.radians(DEFAULTS["body_axis_angle_deg"]))  # stroke-plane axes → long axis
    anatomical = hawkmoth.in_body_axes(R_ab, body_axes="anatomical body axes")
    # not a relabelling: in the new axes the stroke plane is tilted and the inertia differs
    np.testing.assert_allclose(anatomical.R_bs, R_ab, atol=1e-15)
    assert abs(float(anatomical.inertia_b[0, 2] - hawkmoth.inertia_b[0, 2])) > 1e-8
    trim_a = flapjax.hover_trim(anatomical)
    np.testing.assert_allclose(trim_a.u, trim.u, rtol=0, atol=1e-11)
    lam = _sorted(np.linalg.eigvals(flapjax.linearize(hawkmoth, trim).A))
    lam_a = _sorted(np.linalg.eigvals(flapjax.linearize(anatomical, trim_a).A))
    np.testing.assert_allclose(lam_a, lam, rtol=0, atol=1e-9 * np.abs(lam).max())
    mu = _sorted(flapjax.periodic_orbit(hawkmoth, trim.u, wing_inertia=False, steps=64).multipliers)
    mu_a = _sorted(flapjax.periodic_orbit(anatomical, trim.u, wing_inertia=False,
                                          steps=64).multipliers)
    np.testing.assert_allclose(mu_a, mu, rtol=0, atol=1e-8 * np.abs(mu).max())
