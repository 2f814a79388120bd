"""Modes of a linear model: eigenvalues, damping, periods, doubling/halving times, mode shapes.

Each mode is assigned to the longitudinal set (x, z, pitch, u, w, q) or the
lateral set (y, roll, yaw, v, p, r) by the share of its eigenvector's energy
measured on the scaled state ``δx / state_scale``.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from flapjax.text import table

LONGITUDINAL_STATES = ("x", "z", "pitch", "u", "w", "q")
LATERAL_STATES = ("y", "roll", "yaw", "v", "p", "r")


@dataclasses.dataclass(frozen=True)
class Mode:
    """One eigenvalue of A with its characteristics (SI: 1/s, rad/s, s)."""

    eigenvalue: complex
    damping_ratio: float  # −Re λ / |λ| (1 for a stable real root, −1 unstable, nan at 0)
    natural_frequency: float  # |λ|, rad/s
    period: float  # 2π / |Im λ| (s); inf for a real root
    time_to_double: float  # ln 2 / Re λ for Re λ > 0 (s); inf otherwise
    time_to_half: float  # ln 2 / −Re λ for Re λ < 0 (s); inf otherwise
    eigenvector: np.ndarray  # complex (n,), unit norm on the scaled state
    longitudinal_fraction: float  # share of scaled eigenvector energy in longitudinal states
    group: str  # "longitudinal" or "lateral"
    kind: str  # "neutral", "stable/unstable real", "stable/unstable oscillatory"

    def __repr__(self) -> str:
        return (f"Mode({_eig_text(self.eigenvalue)} 1/s, {self.kind}, {self.group}, "
                f"damping ratio {self.damping_ratio:.3g})")

    def to_dict(self) -> dict:
        inf = lambda t: None if not np.isfinite(t) else float(t)
        return {
            "eigenvalue": [float(self.eigenvalue.real), float(self.eigenvalue.imag)],
            "damping_ratio": inf(self.damping_ratio),
            "natural_frequency_rad_s": float(self.natural_frequency),
            "period_s": inf(self.period),
            "time_to_double_s": inf(self.time_to_double),
            "time_to_half_s": inf(self.time_to_half),
            "group": self.group, "kind": self.kind,
            "longitudinal_fraction": float(self.longitudinal_fraction),
        }


@dataclasses.dataclass(frozen=True)
class Modes:
    """All modes of a model, sorted by group then real part."""

    modes: tuple[Mode, ...]
    state_names: tuple[str, ...]

    def __repr__(self) -> str:
        """The modes table (one row per real root or conjugate pair) and the verdict."""
        return f"{self.table()}\nverdict: {self.verdict()}"

    __str__ = __repr__

    def __iter__(self):
        return iter(self.modes)

    def __len__(self):
        return len(self.modes)

    def __getitem__(self, i):
        return self.modes[i]

    @property
    def eigenvalues(self) -> np.ndarray:
        return np.array([m.eigenvalue for m in self.modes])

    @property
    def longitudinal(self) -> tuple[Mode, ...]:
        return tuple(m for m in self.modes if m.group == "longitudinal")

    @property
    def lateral(self) -> tuple[Mode, ...]:
        return tuple(m for m in self.modes if m.group == "lateral")

    @property
    def stable(self) -> bool:
        return bool(np.all(self.eigenvalues.real < 0))

    def verdict(self) -> str:
        """``unstable``, ``neutrally stable`` (neutral roots, none unstable) or ``stable``, with
        the least-damped non-neutral mode."""
        moving = [m for m in self.modes if m.kind != "neutral"]
        worst = max(moving, key=lambda m: m.eigenvalue.real) if moving else None
        lead = "" if worst is None else f" (largest Re λ: {_eig_text(worst.eigenvalue)} 1/s)"
        if any(m.kind.startswith("unstable") for m in self.modes):
            return "unstable" + lead
        n_neutral = len(self.modes) - len(moving)
        return (f"neutrally stable: {n_neutral} neutral roots" if n_neutral else "stable") + lead

    def max_real(self) -> float | None:
        """Largest real part (1/s) of the non-neutral modes; ``None`` if every mode is neutral."""
        moving = [m.eigenvalue.real for m in self.modes if m.kind != "neutral"]
        return float(max(moving)) if moving else None

    def rows(self):
        """Table rows, one per real root or conjugate pair (Im ≥ 0)."""
        out = []
        for m in self.modes:
            if m.eigenvalue.imag < 0:
                continue
            lam = m.eigenvalue
            t = m.time_to_double if np.isfinite(m.time_to_double) else m.time_to_half
            neutral = m.natural_frequency == 0.0
            out.append((m.group, _eig_text(lam),
                        "neutral" if neutral else f"{m.damping_ratio:.4g}",
                        f"{m.natural_frequency:.4g}",
                        f"{m.period:.4g}" if np.isfinite(m.period) else "aperiodic",
                        f"{t:.4g}" if np.isfinite(t) else "neutral", m.kind))
        return out

    def table(self) -> str:
        """One row per real root or pair; a neutral mode says so instead of nan/inf."""
        return table(["group", "eigenvalue (1/s)", "damping ratio", "wn (rad/s)", "period (s)",
                      "t_double/half (s)", "kind"], self.rows())

    def to_dict(self) -> dict:
        return {"state_names": list(self.state_names),
                "modes": [m.to_dict() for m in self.modes],
                "units": {"eigenvalue": "1/s, [real, imag]", "damping_ratio": "-",
                          "longitudinal_fraction": "-",
                          "other fields": "suffix of the name (rad_s, s)"}}


def _classify(lam, tol):
    re, im = lam.real, lam.imag
    if abs(lam) <= tol:
        return "neutral"
    sign = "stable" if re < -tol else ("unstable" if re > tol else "neutral")
    shape = "oscillatory" if abs(im) > tol else "real"
    return f"{sign} {shape}" if sign != "neutral" else f"neutral {shape}"


def modes(model, *, zero_tol: float | None = None) -> Modes:
    """Eigen-analysis of ``model.A``; ``zero_tol`` (1/s) marks neutral roots."""
    lam, vec = np.linalg.eig(model.A)
    if zero_tol is None:
        zero_tol = 1e-9 * max(1.0, float(np.max(np.abs(lam))))
    lon = np.array([n in LONGITUDINAL_STATES for n in model.state_names])
    out = []
    for k in range(lam.size):
        lk = complex(lam[k])
        if abs(lk.imag) <= zero_tol:
            lk = complex(lk.real, 0.0)
        if abs(lk.real) <= zero_tol:
            lk = complex(0.0, lk.imag)
        v = vec[:, k] / model.state_scale
        v = v / np.linalg.norm(v)
        energy = np.abs(v) ** 2
        frac = float(energy[lon].sum())
        wn = abs(lk)
        re, im = lk.real, abs(lk.imag)
        out.append(Mode(
            eigenvalue=lk,
            damping_ratio=float(-re / wn) if wn > 0 else float("nan"),
            natural_frequency=float(wn),
            period=float(2 * np.pi / im) if im > 0 else float("inf"),
            time_to_double=float(np.log(2) / re) if re > 0 else float("inf"),
            time_to_half=float(np.log(2) / -re) if re < 0 else float("inf"),
            eigenvector=vec[:, k] / np.linalg.norm(vec[:, k]),
            longitudinal_fraction=frac,
            group="longitudinal" if frac >= 0.5 else "lateral",
            kind=_classify(lk, zero_tol),
        ))
    out.sort(key=lambda m: (m.group != "longitudinal", m.eigenvalue.real, m.eigenvalue.imag))
    return Modes(tuple(out), tuple(model.state_names))


def _eig_text(lam) -> str:
    if lam.imag == 0.0:
        return "0" if lam.real == 0.0 else f"{lam.real:.4g}"
    return f"{lam.real:.4g} ± {abs(lam.imag):.4g}j"
