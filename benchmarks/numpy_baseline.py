"""A straightforward vectorised NumPy implementation of the hawkmoth blade-element model.

Same physics and discretisation as flapjax (harmonic / tanh kinematics, strip
velocity at the pitch axis, Usherwood coefficients with flat-plate symmetry and
the lift closure,
Kramer rotational force, quarter-chord centre of pressure), evaluated on a
(samples × strips) grid per wing with hand-written rates; the right wing by
the mirror image.  Used only as the benchmarks' baseline, and checked against
flapjax in each run.
"""

from __future__ import annotations

import numpy as np


def _angles(s, p, c_alpha):
    """Angles and their time derivatives (closed form) at phases ``s``."""
    phi_amp, phi0, alpha_amp, alpha0, theta_amp, theta0, f = p
    x = 2 * np.pi * s
    w = 2 * np.pi * f
    th = np.tanh(c_alpha * np.sin(x - np.pi / 2))
    k = alpha_amp / np.tanh(c_alpha)
    phi = phi_amp * np.sin(x) + phi0
    dphi = phi_amp * w * np.cos(x)
    alpha = k * th + alpha0
    dalpha = k * (1 - th**2) * c_alpha * np.cos(x - np.pi / 2) * w
    theta = theta_amp * np.cos(2 * x) + theta0
    dtheta = -2 * w * theta_amp * np.sin(2 * x)
    return phi, theta, alpha, dphi, dtheta, dalpha


def _rot(phi, theta, alpha):
    """R_sg = Rz(-φ) Rx(θ) Ry(-α-π/2), shape (n, 3, 3)."""
    b = -alpha - np.pi / 2
    n = phi.shape[0]
    rz = np.zeros((n, 3, 3))
    rz[:, 0, 0] = rz[:, 1, 1] = np.cos(-phi)
    rz[:, 0, 1], rz[:, 1, 0] = -np.sin(-phi), np.sin(-phi)
    rz[:, 2, 2] = 1
    rx = np.zeros((n, 3, 3))
    rx[:, 0, 0] = 1
    rx[:, 1, 1] = rx[:, 2, 2] = np.cos(theta)
    rx[:, 1, 2], rx[:, 2, 1] = -np.sin(theta), np.sin(theta)
    ry = np.zeros((n, 3, 3))
    ry[:, 0, 0] = ry[:, 2, 2] = np.cos(b)
    ry[:, 0, 2], ry[:, 2, 0] = np.sin(b), -np.sin(b)
    ry[:, 1, 1] = 1
    return rz @ rx @ ry, rx, ry


def _fit(d):
    cl = 15.84 * np.sin(0.04167 * d + 0.0262) + 14.74 * np.sin(0.04238 * d - 3.109) + 0.0654
    cd = 22.55 * np.sin(0.02481 * d + 0.595) + 21.87 * np.sin(0.02607 * d + 3.761) + 0.0983
    return cl, cd


_L0, _L90 = _fit(0.0)[0], _fit(90.0)[0]


def _coefficients(alpha, closure_power=12):
    mag = np.abs(alpha)
    obtuse = mag > np.pi / 2
    a = np.where(obtuse, np.pi - mag, mag)
    cl, cd = _fit(np.degrees(a))
    x = a / (np.pi / 2)
    cl = cl - _L0 * (1 - x) ** closure_power - _L90 * x**closure_power  # lift closure
    return np.sign(alpha) * np.where(obtuse, -cl, cl), cd


def wing_average(p, phase, weight, r, c, dr, x0, rho, c_alpha, R_bs, hinge):
    """Cycle-averaged wrench (6,) of one (left-formula) wing, body frame about the CoM."""
    phi, theta, alpha, dphi, dtheta, dalpha = _angles(phase, p, c_alpha)
    rsg, rx, ry = _rot(phi, theta, alpha)
    rxy = rx @ ry
    omega = (-dphi[:, None] * rxy[:, 2, :] + dtheta[:, None] * ry[:, 0, :])
    omega[:, 1] -= dalpha
    u_c = -r[None, :] * omega[:, 2:3]  # (n, strips)
    u_n = r[None, :] * omega[:, 0:1]
    speed = np.hypot(u_c, u_n)
    aoa = np.arctan2(-u_n, np.where(speed > 0, u_c, 1.0))
    cl, cd = _coefficients(aoa)
    q = 0.5 * rho * c * dr * speed
    f_c = q * (-cl * u_n - cd * u_c)
    f_n = q * (cl * u_c - cd * u_n)
    f_rot = np.pi * (0.75 - x0) * rho * (-omega[:, 1:2]) * speed * c**2 * dr
    fn = f_n + f_rot
    x_cp = (x0 - 0.25) * c
    f_g = np.stack([f_c.sum(1), 0 * f_c.sum(1), fn.sum(1)], axis=1)
    m_g = np.stack([(r * fn).sum(1), -(x_cp * fn).sum(1), -(r * f_c).sum(1)], axis=1)
    f_s = np.einsum("nij,nj->ni", rsg, f_g)
    m_s = np.einsum("nij,nj->ni", rsg, m_g)
    f_b = R_bs @ (weight @ f_s)
    m_b = np.cross(hinge, f_b) + R_bs @ (weight @ m_s)
    return np.concatenate([f_b, m_b])


class NumpyHawkmoth:
    """The baseline model with the geometry and controls of a flapjax vehicle."""

    def __init__(self, vehicle, phase, weight):
        self.r = np.asarray(vehicle.wing.r)
        self.c = np.asarray(vehicle.wing.chord)
        self.dr = np.asarray(vehicle.wing.width)
        self.x0 = float(vehicle.wing.pitch_axis)
        self.rho = float(vehicle.aero.rho)
        self.c_alpha = float(vehicle.kinematics.c_alpha)
        self.R_bs = np.asarray(vehicle.R_bs)
        self.hinge = np.asarray(vehicle.hinge_b)
        self.A_l, self.b_l = np.asarray(vehicle.controls.A_left), np.asarray(vehicle.controls.b_left)
        self.A_r, self.b_r = np.asarray(vehicle.controls.A_right), np.asarray(vehicle.controls.b_right)
        self.phase, self.weight = np.asarray(phase), np.asarray(weight)

    def _side(self, p):
        return wing_average(p, self.phase, self.weight, self.r, self.c, self.dr, self.x0,
                            self.rho, self.c_alpha, self.R_bs, self.hinge)

    def averaged_wrench(self, u):
        left = self._side(self.A_l @ u + self.b_l)
        right = self._side(self.A_r @ u + self.b_r)
        return left + right * np.array([1, -1, 1, -1, 1, -1])

    def effectiveness(self, u, h):
        return central_differences(self.averaged_wrench, u, h)


def central_differences(f, u, h):
    """Jacobian of ``f`` at ``u`` by central differences, step ``h[j]`` per column."""
    cols = []
    for j in range(u.size):
        e = np.zeros_like(u)
        e[j] = h[j]
        cols.append((f(u + e) - f(u - e)) / (2 * h[j]))
    return np.stack(cols, axis=1)
