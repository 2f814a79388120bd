"""What a study computes at each point, and the one jitted batch that computes it.

An :class:`Analysis` names the per-point function and its outputs:

``"wrench"``
    the cycle-averaged wrench, six outputs ``Fx Fy Fz`` (N) ``Mx My Mz`` (N·m),
    body axes about the CoM (:func:`~flapjax.analysis.averaging.averaged_wrench`);
``"effectiveness"``
    ``B[output, input]``, the control effectiveness (SI per SI input unit,
    :func:`~flapjax.analysis.effectiveness.control_effectiveness`);
``"trim"``
    the hover trim (:mod:`flapjax.analysis.trim`): each free variable's trimmed
    value, ``status`` (a :class:`~flapjax.status.Status` code, names in the
    variable's ``flag_meanings``), ``converged``, the ``residual`` (N, N·m) and
    ``iterations``; a point that does not trim keeps its status, never dropped;
a callable ``f(vehicle, u) -> {name: array}``
    any traceable function of the vehicle and the control vector (an array
    result is named ``value``); units from ``f.units`` (a dict) where given.

:func:`evaluate` maps the per-point function over a chunk of points with
:func:`flapjax.analysis.sweep.map_sharded` (``lax.map`` in vectorised steps of
``batch`` rows, the rows split over the local devices on a mesh axis
``"design"``), the vehicle of each point rebuilt from its row of leaves when
physical parameters vary (:mod:`flapjax.study.params`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import inspect
from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np

from flapjax import status as st
from flapjax.analysis.averaging import averaged_wrench
from flapjax.analysis.effectiveness import WRENCH_NAMES, WRENCH_UNITS, control_effectiveness
from flapjax.analysis.sweep import map_sharded
from flapjax.analysis.trim import make_problem
from flapjax.analysis.trim_result import ATTITUDE_NAMES
from flapjax.analysis.trim_solve import TrimProblem, _initial, solve

NAMES = ("wrench", "effectiveness", "trim")


@dataclasses.dataclass(frozen=True)
class Output:
    """One output variable: extra dimensions (name, coordinate values), unit, dtype, fill."""

    name: str
    dims: tuple[tuple[str, tuple], ...] = ()
    unit: str = ""
    dtype: str = "float64"
    fill: object = float("nan")
    attrs: tuple[tuple[str, object], ...] = ()


@dataclasses.dataclass(frozen=True)
class Analysis:
    name: str
    n_samples: int
    method: str
    problem: TrimProblem | None = None
    fn: Callable | None = None
    outputs: tuple[Output, ...] = ()

    def point(self, vehicle, u) -> dict:
        """The outputs at one point (traced)."""
        if self.name == "wrench":
            w = averaged_wrench(vehicle, u, self.n_samples, method=self.method)
            return {n: w[i] for i, n in enumerate(WRENCH_NAMES)}
        if self.name == "effectiveness":
            return {"B": control_effectiveness(vehicle, u, self.n_samples,
                                               method=self.method).matrix}
        if self.name == "trim":
            r = solve(self.problem, vehicle, u, _initial(self.problem, u))
            out = {n: r.x[i] for i, n in enumerate(self.problem.free)}
            return {**out, "status": r.status._value.astype(jnp.int32), "converged": r.converged,
                    "residual": r.residual, "iterations": r.iterations.astype(jnp.int32)}
        out = self.fn(vehicle, u)
        return dict(out) if isinstance(out, dict) else {"value": out}

    def describe(self) -> dict:
        """What decides the numbers (stored, and compared when a study resumes)."""
        doc = {"analysis": self.name, "n_samples": self.n_samples, "method": self.method}
        if self.problem is not None:
            doc["trim"] = repr(self.problem)
        if self.fn is not None:
            try:
                source = inspect.getsource(self.fn)
            except (OSError, TypeError):
                source = ""
            doc["function"] = f"{getattr(self.fn, '__module__', '')}." \
                              f"{getattr(self.fn, '__qualname__', repr(self.fn))}"
            doc["source_sha256"] = hashlib.sha256(source.encode()).hexdigest()[:16]
        return doc


def _trim_outputs(vehicle, problem):
    c = vehicle.controls
    free = tuple(Output(n, unit="rad" if n in ATTITUDE_NAMES else c.units[c.index(n)],
                        attrs=(("long_name", f"trimmed {n}"),)) for n in problem.free)
    names = tuple(st._NAMES[k] for k in sorted(st._NAMES))
    return free + (
        Output("status", unit="1", dtype="int32", fill=-1,
               attrs=(("flag_values", tuple(sorted(st._NAMES))), ("flag_meanings", " ".join(names)),
                      ("long_name", "trim status (flapjax.status.Status); -1: not computed"))),
        Output("converged", unit="1", dtype="bool", fill=False),
        Output("residual", dims=(("output", WRENCH_NAMES),), unit="N, N*m",
               attrs=(("long_name", "trim residual, body axes about the CoM"),)),
        Output("iterations", unit="1", dtype="int32", fill=-1),
    )


def make_analysis(vehicle, analysis, design_controls, *, n_samples, method, free=None) -> Analysis:
    """Check ``analysis`` and the options; the trim's problem is set up here (concrete)."""
    n_samples = int(n_samples)
    if n_samples < 2:
        raise ValueError(f"n_samples must be ≥ 2, got {n_samples}")
    if callable(analysis):
        return _callable_analysis(vehicle, analysis, n_samples, method)
    if analysis not in NAMES:
        raise ValueError(f"unknown analysis {analysis!r}; use one of {', '.join(NAMES)} "
                         "or a function f(vehicle, u)")
    if free is not None and analysis != "trim":
        raise ValueError(f"free= applies to the trim analysis only, not {analysis!r}")
    if analysis == "wrench":
        outs = tuple(Output(n, unit=u) for n, u in zip(WRENCH_NAMES, WRENCH_UNITS, strict=True))
        return Analysis("wrench", n_samples, method, outputs=outs)
    if analysis == "effectiveness":
        units = "N or N*m per SI unit of the input (output_units, input_units)"
        out = Output("B", dims=(("output", WRENCH_NAMES), ("input", vehicle.controls.names)),
                     unit=units, attrs=(("output_units", WRENCH_UNITS),
                                        ("input_units", vehicle.controls.units)))
        return Analysis("effectiveness", n_samples, method, outputs=(out,))
    return _trim_analysis(vehicle, design_controls, n_samples, method, free)


def _trim_analysis(vehicle, design_controls, n_samples, method, free):
    problem = make_problem(vehicle, free, vehicle.controls.nominal, n_samples=n_samples,
                           method=method)
    moved = sorted(set(problem.free) & set(design_controls))
    if moved:
        raise ValueError(f"design variable(s) {', '.join(moved)} are free inputs of the trim "
                         f"(free: {', '.join(problem.free)}); vary other inputs or set free=")
    c = vehicle.controls
    a_l, a_r = np.asarray(c.A_left), np.asarray(c.A_right)
    if any(not np.array_equal(a_l[:, c.index(n)], a_r[:, c.index(n)]) for n in design_controls):
        # an asymmetric input breaks the left/right symmetry the default equations rely on
        problem = make_problem(vehicle, free, c.nominal, n_samples=n_samples, method=method,
                               equations=WRENCH_NAMES)
    return Analysis("trim", n_samples, method, problem=problem,
                    outputs=_trim_outputs(vehicle, problem))


def _callable_analysis(vehicle, fn, n_samples, method):
    u = jax.ShapeDtypeStruct((vehicle.controls.size,), jnp.float64)
    shapes = jax.eval_shape(lambda x: Analysis("callable", n_samples, method, fn=fn).point(
        vehicle, x), u)
    units = dict(getattr(fn, "units", None) or {})
    outs = []
    for name, s in shapes.items():
        dims = tuple((f"{name}_dim{k}", tuple(range(n))) for k, n in enumerate(s.shape))
        kind = np.dtype(s.dtype)
        fill = float("nan") if kind.kind == "f" else (False if kind.kind == "b" else -1)
        outs.append(Output(str(name), dims=dims, unit=str(units.get(name, "")),
                           dtype=kind.name, fill=fill))
    return Analysis("callable", n_samples, method, fn=fn, outputs=tuple(outs))


def evaluate(vehicle, leaves, us, analysis: Analysis, positions, batch, devices):
    """``analysis.point`` at every row of ``us`` (traced; called through ``dispatch.call``).

    ``leaves``: per-point stacked array leaves replacing the vehicle's leaves
    at ``positions`` (indices into its flattened leaves), or ``()``; or, with
    ``positions`` a rebuild ``f(vehicle, row) -> vehicle`` (the preset's
    traceable builder, :class:`flapjax.study.params.Rebuild`), one leaf: the
    parameter rows.
    """
    flat, treedef = jax.tree_util.tree_flatten(vehicle)

    def one(row):
        lv, u = row
        v = vehicle
        if callable(positions):
            v = positions(vehicle, lv[0])
        elif positions:
            new = list(flat)
            for p, x in zip(positions, lv, strict=True):
                new[p] = x
            v = jax.tree_util.tree_unflatten(treedef, new)
        return analysis.point(v, u)

    return map_sharded(one, (tuple(leaves), us), batch, devices, axis="design")


def array_positions(vehicle) -> tuple[int, ...]:
    """Indices of the array leaves among the vehicle's flattened leaves."""
    leaves = jax.tree_util.tree_leaves(vehicle)
    return tuple(i for i, x in enumerate(leaves) if isinstance(x, (jax.Array, np.ndarray)))
