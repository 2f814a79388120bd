import numpy as np
import pytest

import flapjax
from flapjax.geometry import planform
from flapjax.geometry.mass import assemble, ellipsoid_of_revolution, point_mass


@pytest.mark.parametrize("rule", ["midpoint", "gauss"])
def test_rectangular_area_and_second_moment(rule):
    w = planform.rectangular(0.05, 0.001, n_strips=10, rule=rule)
    np.testing.assert_allclose(w.area, 0.001, rtol=1e-14)
    # ∫ c r² dr = c R³/3
    exact = 0.001 / 0.05 * 0.05**3 / 3
    tol = 1e-14 if rule == "gauss" else 1e-2
    np.testing.assert_allclose(w.moment(2, 1), exact, rtol=tol)


def test_midpoint_second_moment_converges_at_second_order():
    exact = 1.0 / 3.0
    errs = [abs(planform.rectangular(1.0, 1.0, n_strips=n, rule="midpoint").moment(2, 1) - exact)
            for n in (8, 16, 32)]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    np.testing.assert_allclose(orders, 2.0, atol=0.05)


def test_elliptic_planform_moments():
    w = planform.elliptic(1.0, np.pi / 4, n_strips=40)
    np.testing.assert_allclose(w.area, np.pi / 4, rtol=1e-3)
    # ∫ sqrt(1-r²) r² dr = π/16
    np.testing.assert_allclose(w.moment(2, 1), np.pi / 16, rtol=1e-3)


@pytest.mark.parametrize("n", [2, 5, 20])
def test_beta_planform_matches_area_and_r2_exactly(n):
    length, area, r2 = 48.30e-3, 883.75e-6, 0.51
    w = planform.beta_planform(length, area, r2, n_strips=n)
    np.testing.assert_allclose(w.area, area, rtol=1e-13)
    r2_hat = np.sqrt(w.moment(2, 1) / (area * length**2))
    np.testing.assert_allclose(r2_hat, r2, rtol=1e-13)
    p, q = planform.beta_parameters(r2)
    r1 = p / (p + q)
    np.testing.assert_allclose(w.moment(1, 1) / (area * length), r1, rtol=1e-13)
    np.testing.assert_allclose(r2, 0.929 * r1**0.732, rtol=1e-12)


def test_bad_planforms_are_named():
    with pytest.raises(ValueError, match="wing length"):
        planform.rectangular(-1.0, 1.0)
    with pytest.raises(ValueError, match="wing area"):
        planform.rectangular(1.0, 0.0)
    with pytest.raises(ValueError, match="no β planform"):
        planform.beta_planform(1.0, 1.0, 0.99, r1_hat=0.2)
    with pytest.raises(ValueError, match="n_strips"):
        planform.rectangular(1.0, 1.0, n_strips=0)


def test_mass_assembly_parallel_axis():
    a = point_mass("a", 1.0, [1.0, 0, 0])
    b = point_mass("b", 1.0, [-1.0, 0, 0])
    m, com, inertia = assemble([a, b])
    assert m == 2.0
    np.testing.assert_allclose(com, 0.0)
    np.testing.assert_allclose(np.diag(inertia), [0.0, 2.0, 2.0])
    part, radius = ellipsoid_of_revolution("e", 2.0, 0.2, 0.0, radius=0.05)
    expected = [0.4 * 2 * 0.05**2, 0.2 * 2 * (0.1**2 + 0.05**2), 0.2 * 2 * (0.1**2 + 0.05**2)]
    np.testing.assert_allclose(np.diag(part.inertia), expected)
    with pytest.raises(ValueError, match="mass must be positive"):
        point_mass("bad", -1.0, [0, 0, 0])


def _published():
    import json
    from pathlib import Path

    return json.loads((Path(__file__).parent / "data" / "hawkmoth_kim_han.json").read_text())


def _beta_span(wing):
    """Span R of a β planform from its strips alone: the area moments μ_k = Σ r^k c Δr / S of
    ``c ∝ r̂^(p-1)(1-r̂)^(q-1)`` obey μ_{k+1}/μ_k = R (p+k)/(p+q+k), linear in (p+q, Rp, R)."""
    area = float(wing.area)
    mu = [float(wing.moment(k, 1)) / area for k in range(4)]
    ratio = [mu[k + 1] / mu[k] for k in range(3)]
    a = np.array([[ratio[k], -1.0, -k] for k in range(3)])
    b_sum, r_p, span = np.linalg.solve(a, [-k * ratio[k] for k in range(3)])
    return span, r_p / span, b_sum - r_p / span  # R, p, q


@pytest.mark.parametrize("n_strips", [None, 2, 12])
@pytest.mark.slow
def test_hawkmoth_planform_from_strips_matches_published_values(n_strips):
    """Span, area, r̂₂ (and the mean chord) computed from the preset's strips against the
    published Kim & Han numbers in tests/data, for the preset's five strips and others."""
    ref = _published()
    v = flapjax.vehicle("hawkmoth") if n_strips is None else flapjax.vehicle("hawkmoth",
                                                                             n_strips=n_strips)
    wing = v.wing
    span_ref, area_ref = ref["wing_length_mm"] * 1e-3, ref["wing_area_mm2"] * 1e-6
    assert wing.n_strips == (ref["strips_per_wing"] if n_strips is None else n_strips)
    area = float(np.sum(np.asarray(wing.chord) * np.asarray(wing.width)))
    np.testing.assert_allclose(area, area_ref, rtol=1e-12)
    span, p, q = _beta_span(wing)
    np.testing.assert_allclose(span, span_ref, rtol=1e-11)
    r = np.asarray(wing.r)
    assert np.all((r > 0) & (r < span)) and np.all(np.diff(r) > 0)
    r2_hat = np.sqrt(float(wing.moment(2, 1)) / (area * span**2))
    np.testing.assert_allclose(r2_hat, ref["r2_hat"], rtol=1e-11)
    # Ellington's r̂₂ = 0.929 r̂₁^0.732, r̂₁ = p/(p+q) of the recovered shape
    np.testing.assert_allclose(0.929 * (p / (p + q)) ** 0.732, ref["r2_hat"], rtol=1e-10)
    # the published mean chord is 1.1 % below S/R (the paper's own rounding or definition)
    np.testing.assert_allclose(area / span, ref["wing_mean_chord_mm"] * 1e-3, rtol=0.015)


def test_hawkmoth_masses_from_published_values():
    ref = _published()
    v = flapjax.vehicle("hawkmoth")
    np.testing.assert_allclose(v.mass, ref["body_mass_mg"] * 1e-6, rtol=1e-12)
    np.testing.assert_allclose(v.wing_mass, ref["wing_mass_mg"] * 1e-6, rtol=1e-12)
    # hinge on top of the thorax, ahead of the CoM (the abdomen is the heaviest part)
    hinge = np.asarray(v.hinge_b)
    assert hinge[0] > 0 and hinge[2] > 0 and hinge[1] == 0
    assert np.all(np.linalg.eigvalsh(np.asarray(v.inertia_b)) > 0)
