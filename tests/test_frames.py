import jax.numpy as jnp
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from flapjax import frames

angle = st.floats(-3.0, 3.0)


@settings(deadline=None, max_examples=25)
@given(angle, st.floats(-1.5, 1.5), angle)
def test_euler_quat_rotmat_round_trip(yaw, pitch, roll):
    r = frames.euler_zyx_to_rotmat(yaw, pitch, roll)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(r), 1.0, atol=1e-14)
    q = frames.euler_zyx_to_quat(yaw, pitch, roll)
    np.testing.assert_allclose(frames.quat_to_rotmat(q), r, atol=1e-14)
    q2 = frames.rotmat_to_quat(np.asarray(r))
    np.testing.assert_allclose(np.abs(np.dot(q2, np.asarray(q))), 1.0, atol=1e-13)
    np.testing.assert_allclose(frames.rotmat_to_euler_zyx(r), [yaw, pitch, roll], atol=1e-12)


def test_sign_conventions():
    # positive pitch is nose-down, positive roll lifts the left wing (+y)
    r = frames.euler_zyx_to_rotmat(0.0, 0.3, 0.0)
    assert (r @ np.array([1.0, 0, 0]))[2] < 0
    r = frames.euler_zyx_to_rotmat(0.0, 0.0, 0.3)
    assert (r @ np.array([0, 1.0, 0]))[2] > 0


def test_quaternion_product_is_rotation_composition():
    a = frames.euler_zyx_to_quat(0.3, -0.2, 0.9)
    b = frames.euler_zyx_to_quat(-1.1, 0.5, 0.2)
    np.testing.assert_allclose(
        frames.quat_to_rotmat(frames.quat_mul(a, b)),
        frames.quat_to_rotmat(a) @ frames.quat_to_rotmat(b),
        atol=1e-14,
    )
    np.testing.assert_allclose(frames.quat_mul(a, frames.quat_conj(a)), [1, 0, 0, 0], atol=1e-15)


def test_skew_vee_round_trip():
    v = jnp.array([0.3, -1.2, 2.0])
    w = jnp.array([1.0, 0.5, -0.7])
    np.testing.assert_allclose(frames.skew(v) @ w, jnp.cross(v, w), atol=1e-15)
    np.testing.assert_allclose(frames.vee(frames.skew(v)), v, atol=1e-15)


def test_wing_rotation_closed_form_matches_product():
    for phi, theta, alpha in [(0.3, -0.4, 1.1), (-1.0, 0.2, -0.5), (2.0, 1.0, 3.0)]:
        expected = frames.rot_z(-phi) @ frames.rot_x(theta) @ frames.rot_y(-alpha - np.pi / 2)
        np.testing.assert_allclose(frames.wing_rotation_sg(phi, theta, alpha), expected, atol=1e-15)


def test_wing_angle_conventions():
    # φ > 0 swings the span forward, θ > 0 lifts it, α = 0 puts the leading edge up
    span = lambda *a: frames.wing_rotation_sg(*a)[:, 1]
    chord = lambda *a: frames.wing_rotation_sg(*a)[:, 0]
    assert span(0.3, 0.0, 0.0)[0] > 0
    assert span(0.0, 0.3, 0.0)[2] > 0
    np.testing.assert_allclose(chord(0.0, 0.0, 0.0), [0, 0, 1], atol=1e-15)
    # mid-downstroke with α = -α_amp: leading edge forward and up, at 90° - α_amp to the stroke
    a_amp = np.deg2rad(30.0)
    c = chord(0.0, 0.0, -a_amp)
    np.testing.assert_allclose(np.degrees(np.arctan2(c[2], c[0])), 60.0, atol=1e-12)


def test_mirror_maps_cross_products_consistently():
    r = jnp.array([0.1, 0.4, -0.2])
    f = jnp.array([0.3, -0.7, 1.1])
    m = jnp.cross(r, f)
    np.testing.assert_allclose(
        jnp.cross(frames.mirror_vector(r), frames.mirror_vector(f)), frames.mirror_pseudovector(m),
        atol=1e-15,
    )
    rot = frames.euler_zyx_to_rotmat(0.4, 0.2, -0.3)
    np.testing.assert_allclose(
        frames.mirror_rotation(rot) @ frames.mirror_vector(f), frames.mirror_vector(rot @ f),
        atol=1e-15,
    )
    w = jnp.arange(6.0)
    np.testing.assert_allclose(frames.mirror_wrench(frames.mirror_wrench(w)), w)
