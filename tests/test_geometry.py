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


def test_hawkmoth_geometry_from_published_values():
    import json
    from pathlib import Path

    ref = json.loads((Path(__file__).parent / "data" / "hawkmoth_kim_han.json").read_text())
    v = flapjax.vehicle("hawkmoth")
    np.testing.assert_allclose(v.mass, ref["body_mass_mg"] * 1e-6, rtol=1e-12)
    np.testing.assert_allclose(v.wing.area, ref["wing_area_mm2"] * 1e-6, rtol=1e-12)
    np.testing.assert_allclose(v.wing_mass, ref["wing_mass_mg"] * 1e-6, rtol=1e-12)
    r = np.asarray(v.wing.r)
    assert np.all((r > 0) & (r < ref["wing_length_mm"] * 1e-3)) and np.all(np.diff(r) > 0)
    r2 = np.sqrt(v.wing.moment(2, 1) / (v.wing.area * (ref["wing_length_mm"] * 1e-3) ** 2))
    np.testing.assert_allclose(r2, ref["r2_hat"], rtol=1e-12)
    assert v.wing.n_strips == ref["strips_per_wing"]
    segments = ref["head_mg"] + ref["thorax_mg"] + ref["abdomen_mg"] + 2 * ref["wing_mass_mg"]
    np.testing.assert_allclose(segments, ref["body_mass_mg"], atol=0.02)
    # hinge on top of the thorax, ahead of the CoM (the abdomen is the heaviest part)
    hinge = np.asarray(v.hinge_b)
    assert hinge[0] > 0 and hinge[2] > 0 and hinge[1] == 0
    assert np.all(np.linalg.eigvalsh(np.asarray(v.inertia_b)) > 0)
