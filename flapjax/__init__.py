"""flapjax — a differentiable blade-element simulator for flapping- and revolving-wing MAVs.

Data flow (every stage a pure function of explicit inputs)::

    controls u ──► kinematics ──► aero (blade elements) ──► wrench on body ──► analysis
    (named flat    angles, rates    per-strip forces,        F, M about CoM     cycle average,
     array, SI)    per wing         summed per wing          in body frame B    jacfwd, sweep

Importing flapjax enables JAX's float64 mode (``jax_enable_x64``): every
result is computed in double precision.  With ``FLAPJAX_CACHE_DIR`` set, it
also keeps compiled programs there (JAX's persistent compilation cache), so a
second process — a notebook, a script, the command line — reuses them.  Conventions (frames, signs, units)
are stated once, in :mod:`flapjax.frames`.
"""

import os

import jax

jax.config.update("jax_enable_x64", True)
if os.environ.get("FLAPJAX_CACHE_DIR"):  # keep compiled code between processes (CI, notebooks)
    jax.config.update("jax_compilation_cache_dir", os.environ["FLAPJAX_CACHE_DIR"])
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 1.0)

from flapjax import actuators, vehicles  # noqa: E402
from flapjax.aero.wrench import wrench  # noqa: E402
from flapjax.analysis.averaging import averaged_wrench, cycle_average, quadrature  # noqa: E402
from flapjax.analysis.effectiveness import Effectiveness, control_effectiveness  # noqa: E402
from flapjax.analysis.linearize import LinearModel, linearize, lqr, modes  # noqa: E402
from flapjax.analysis.optimize import optimize_kinematics  # noqa: E402
from flapjax.analysis.periodic import (  # noqa: E402
    compare_averaging,
    periodic_orbit,
    periodic_steady_state,
)
from flapjax.analysis.stability import stability_derivatives  # noqa: E402
from flapjax.analysis.sweep import sweep, sweep_batch  # noqa: E402
from flapjax.analysis.trim import TrimError, TrimResult, hover_trim  # noqa: E402
from flapjax.simulate import Trajectory, lqr_controller, simulate  # noqa: E402
from flapjax.status import ConvergenceError, IntegrationError, ShootingError, Status  # noqa: E402
from flapjax.vehicle import AbstractThruster, Surface, Vehicle  # noqa: E402
from flapjax.vehicles import get as vehicle  # noqa: E402

__all__ = [
    "AbstractThruster",
    "ConvergenceError",
    "Effectiveness",
    "IntegrationError",
    "LinearModel",
    "ShootingError",
    "Status",
    "TrimError",
    "TrimResult",
    "Trajectory",
    "Surface",
    "Vehicle",
    "averaged_wrench",
    "compare_averaging",
    "control_effectiveness",
    "cycle_average",
    "hover_trim",
    "linearize",
    "lqr_controller",
    "lqr",
    "modes",
    "periodic_orbit",
    "periodic_steady_state",
    "optimize_kinematics",
    "quadrature",
    "simulate",
    "stability_derivatives",
    "sweep",
    "sweep_batch",
    "vehicle",
    "vehicles",
    "actuators",
    "wrench",
]
__version__ = "0.1.0"
