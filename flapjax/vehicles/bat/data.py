"""Bat wing kinematics records and the CSV loader.

File layout (:func:`load_kinematics`): comma-separated, one header row, then one
row per sample and segment (any order).  Columns, by name:

=============  ==========================================================
``time_s``     sample time (s); the samples of one segment must be
               uniform in time and cover whole wingbeats
``segment``    integer, 0 (root) … N − 1 (tip); every segment at every time
``x_m``        quarter-chord point of the segment, body frame (x forward,
``y_m``        y left, z up), relative to the body origin (m); *left* wing
``z_m``        (the right wing is its mirror image)
``yaw_rad``    orientation ``R_bg = Rz(yaw) Rx(roll) Ry(−pitch)``
``roll_rad``   (:mod:`flapjax.kinematics.segments`); pitch > 0 raises the
``pitch_rad``  leading edge
``chord_m``    chord (m), > 0
``width_m``    spanwise width (m), > 0
``alpha0_rad`` zero-lift angle from camber (rad; 0 for a flat segment)
``mass_kg``    optional: the segment's bone point mass (kg), ≥ 0, the same
               in every row of a segment
=============  ==========================================================

A line starting with ``#`` is a comment; ``# frequency_hz: 9.57`` sets the
wingbeat frequency (otherwise it is that of the samples: one period is the
number of distinct times times their spacing, or the ``frequency_hz``
argument).  Each channel is fitted by least squares with ``harmonics``
harmonics (:func:`flapjax.kinematics.segments.fit_series`); the RMS residual
per segment and channel is kept on the result (``residual_rms``).  Data that
is not periodic — a linear drift over the record, fitted together with the
series, above ``periodic_tol`` of the channel's range and six standard errors
(so measurement noise alone never trips it) — is refused, as are missing or
non-numeric cells, a chord or width ≤ 0 and a negative mass: one ``ValueError`` naming the row (file line),
column or field.
"""

from __future__ import annotations

import csv
import dataclasses
import pathlib

import numpy as np

from flapjax.kinematics.segments import CHANNELS, fit_series, fourier_basis

COLUMNS = ("time_s", "segment", *CHANNELS)
OPTIONAL = ("mass_kg",)


@dataclasses.dataclass(frozen=True, eq=False)
class WingKinematics:
    """One (left) wing's segment series: ``coefficients (N, 9, 2H + 1)`` (NumPy, SI).

    ``residual_rms (N, 9)``: the fit's RMS residual per segment and channel;
    ``masses (N,)``: bone point masses from the file, ``None`` when it has none.
    """

    coefficients: np.ndarray
    frequency_hz: float
    residual_rms: np.ndarray | None = None
    masses: np.ndarray | None = None
    source: str = ""

    @property
    def n_segments(self) -> int:
        return int(self.coefficients.shape[0])

    @property
    def harmonics(self) -> int:
        return (int(self.coefficients.shape[-1]) - 1) // 2

    def check(self) -> WingKinematics:
        """``ValueError`` for non-finite series, a non-positive frequency or negative masses."""
        coef = np.asarray(self.coefficients, dtype=float)
        if coef.ndim != 3 or coef.shape[1] != len(CHANNELS) or coef.shape[2] % 2 != 1:
            raise ValueError(f"wing kinematics: coefficients must have shape (N, 9, 2H + 1), "
                             f"got {coef.shape}")
        if not (np.isfinite(self.frequency_hz) and self.frequency_hz > 0):
            raise ValueError(f"wing kinematics: frequency_hz must be positive, "
                             f"got {self.frequency_hz}")
        if self.masses is not None:
            m = np.asarray(self.masses, dtype=float)
            bad = ~(np.isfinite(m) & (m >= 0))
            if m.shape != (coef.shape[0],) or bad.any():
                k = int(np.argmax(bad)) if bad.any() else 0
                raise ValueError(f"wing kinematics: masses must be {coef.shape[0]} finite "
                                 f"values ≥ 0 kg, segment {k} has {m.reshape(-1)[k]}")
        return self


def _number(cell, line, column):
    if cell is None or not cell.strip():
        raise ValueError(f"line {line}, column {column!r}: missing value")
    try:
        value = float(cell)
    except ValueError:
        raise ValueError(f"line {line}, column {column!r}: not a number: {cell.strip()!r}") from None
    if not np.isfinite(value):
        raise ValueError(f"line {line}, column {column!r}: not finite: {cell.strip()!r}")
    return value


def _read(path):
    """Header, rows as floats with their file lines, and a frequency from a comment."""
    frequency, rows, header, header_line = None, [], None, 0
    with open(path, newline="") as fh:
        for line, raw in enumerate(csv.reader(fh), start=1):
            if not raw or all(not c.strip() for c in raw):
                continue
            if raw[0].lstrip().startswith("#"):
                text = ",".join(raw).lstrip("# ").strip()
                if text.startswith("frequency_hz"):
                    frequency = _number(text.split(":", 1)[-1].split("=", 1)[-1], line,
                                        "frequency_hz")
                continue
            if header is None:
                header, header_line = [c.strip() for c in raw], line
                missing = [c for c in COLUMNS if c not in header]
                if missing:
                    raise ValueError(f"{path}: line {line}: header lacks column(s) "
                                     f"{', '.join(missing)}; expected {', '.join(COLUMNS)}")
                continue
            if len(raw) > len(header):
                raise ValueError(f"line {line}: {len(raw)} cells, the header has {len(header)}")
            rows.append((line, raw + [""] * (len(header) - len(raw))))
    if header is None or not rows:
        raise ValueError(f"{path}: no data rows (header {'missing' if header is None else 'only'})")
    del header_line
    return header, rows, frequency


def _drift(phase, values, harmonics):
    """Linear drift over the record (fitted with the series) and its standard error, ``(N, 9)``."""
    trend = (phase - phase.mean())[:, None]
    design = np.concatenate([fourier_basis(phase, harmonics).T, trend], axis=1)
    flat = values.reshape(-1, phase.size).T
    coef, *_ = np.linalg.lstsq(design, flat, rcond=None)
    dof = max(phase.size - design.shape[1], 1)
    sigma = np.sqrt(np.sum((flat - design @ coef) ** 2, axis=0) / dof)
    var_t = np.linalg.pinv(design.T @ design)[-1, -1]
    extent = np.ptp(phase) + (phase[1] - phase[0] if phase.size > 1 else 0.0)
    shape = values.shape[:-1]
    return (coef[-1] * extent).reshape(shape), (sigma * np.sqrt(var_t) * extent).reshape(shape)


def load_kinematics(path, harmonics: int = 5, frequency_hz: float | None = None,
                    periodic_tol: float = 0.05) -> WingKinematics:
    """Read a segment-kinematics CSV (module docstring) and fit its Fourier series."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise ValueError(f"kinematics file {str(path)!r} does not exist")
    header, rows, freq_comment = _read(path)
    wanted = [c for c in COLUMNS + OPTIONAL if c in header]
    index = {c: header.index(c) for c in wanted}
    table = {c: np.empty(len(rows)) for c in wanted}
    lines = np.array([ln for ln, _ in rows])
    for k, (line, raw) in enumerate(rows):
        for c in wanted:
            table[c][k] = _number(raw[index[c]], line, c)
    for c in ("chord_m", "width_m"):
        bad = np.flatnonzero(table[c] <= 0)
        if bad.size:
            raise ValueError(f"line {lines[bad[0]]}, column {c!r}: must be positive, "
                             f"got {table[c][bad[0]]}")
    if "mass_kg" in table:
        bad = np.flatnonzero(table["mass_kg"] < 0)
        if bad.size:
            raise ValueError(f"line {lines[bad[0]]}, column 'mass_kg': must be ≥ 0, "
                             f"got {table['mass_kg'][bad[0]]}")
    seg = table["segment"]
    bad = np.flatnonzero((seg != np.round(seg)) | (seg < 0))
    if bad.size:
        raise ValueError(f"line {lines[bad[0]]}, column 'segment': must be an integer ≥ 0, "
                         f"got {seg[bad[0]]}")
    seg = seg.astype(int)
    n_seg = int(seg.max()) + 1
    times = np.unique(table["time_s"])
    t_index = np.searchsorted(times, table["time_s"])
    filled = np.full((n_seg, times.size), -1)
    for k in range(len(rows)):
        if filled[seg[k], t_index[k]] >= 0:
            raise ValueError(f"line {lines[k]}: segment {seg[k]} at time_s {times[t_index[k]]} "
                             f"repeats line {lines[filled[seg[k], t_index[k]]]}")
        filled[seg[k], t_index[k]] = k
    gaps = np.argwhere(filled < 0)
    if gaps.size:
        i, j = gaps[0]
        raise ValueError(f"{path}: segment {i} has no row at time_s {times[j]} "
                         f"(every segment needs every sample time)")
    if times.size > 1:
        dt = np.diff(times)
        uneven = np.flatnonzero(np.abs(dt - dt[0]) > 1e-6 * max(dt[0], 1e-12))
        if uneven.size:
            k = filled[0, uneven[0] + 1]
            raise ValueError(f"line {lines[k]}, column 'time_s': samples must be uniform in time "
                             f"(step {dt[0]:.6g} s, here {dt[uneven[0]]:.6g} s)")
    freq = frequency_hz if frequency_hz is not None else freq_comment
    if freq is None:
        if times.size < 2:
            raise ValueError(f"{path}: one sample time: give frequency_hz")
        freq = 1.0 / (times.size * (times[1] - times[0]))
    if not (np.isfinite(freq) and freq > 0):
        raise ValueError(f"frequency_hz must be positive, got {freq}")
    values = np.stack([table[c][filled] for c in CHANNELS], axis=1)  # (N, 9, n_t)
    phase = (times - times[0]) * freq
    coef, rms = fit_series(phase, values, int(harmonics))
    drift, stderr = _drift(phase, values, int(harmonics))
    span = np.maximum(np.ptp(values, axis=-1), 1e-12)
    bad = (np.abs(drift) > periodic_tol * span) & (np.abs(drift) > 6.0 * stderr)
    if bad.any():
        i, c = np.argwhere(bad)[0]
        raise ValueError(f"{path}: segment {i}, column {CHANNELS[c]!r}: not periodic at "
                         f"{freq:.4g} Hz — the samples drift by {drift[i, c]:.3g} over the "
                         f"record, {abs(drift[i, c]) / span[i, c]:.0%} of the channel's range "
                         f"(tolerance {periodic_tol:.0%}; the {harmonics}-harmonic fit leaves "
                         f"an RMS residual of {rms[i, c]:.3g})")
    masses = None
    if "mass_kg" in table:
        masses = np.empty(n_seg)
        for i in range(n_seg):
            m = table["mass_kg"][filled[i]]
            if np.ptp(m) > 0:
                k = filled[i][int(np.argmax(m != m[0]))]
                raise ValueError(f"line {lines[k]}, column 'mass_kg': segment {i}'s mass must "
                                 f"be the same in every row ({m[0]} and {table['mass_kg'][k]})")
            masses[i] = m[0]
    return WingKinematics(coefficients=coef, frequency_hz=float(freq), residual_rms=rms,
                          masses=masses, source=str(path)).check()


def write_kinematics(path, times, values, masses=None, frequency_hz: float | None = None) -> None:
    """Write samples ``values (N, 9, n_t)`` at ``times`` in the layout :func:`load_kinematics` reads."""
    values = np.asarray(values, dtype=float)
    cols = list(COLUMNS) + (["mass_kg"] if masses is not None else [])
    lines = [] if frequency_hz is None else [f"# frequency_hz: {frequency_hz!r}"]
    lines.append(",".join(cols))
    for j, t in enumerate(np.asarray(times, dtype=float)):
        for i in range(values.shape[0]):
            cells = [repr(float(t)), str(i)] + [repr(float(v)) for v in values[i, :, j]]
            if masses is not None:
                cells.append(repr(float(masses[i])))
            lines.append(",".join(cells))
    tmp = pathlib.Path(str(path) + ".tmp")
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(path)
