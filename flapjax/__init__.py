"""flapjax — a differentiable blade-element simulator for flapping- and revolving-wing MAVs.

Data flow (every stage a pure function of explicit inputs)::

    controls u ──► kinematics ──► aero (blade elements) ──► wrench on body ──► analysis
    (named flat    angles, rates    per-strip forces,        F, M about CoM     cycle average,
     array, SI)    per wing         summed per wing          in body frame B    jacfwd, sweep

Importing flapjax enables JAX's float64 mode (``jax_enable_x64``): every
result is computed in double precision.  On a CPU it also asks JAX for one
device per core, over which batched work splits its rows
(:func:`flapjax.config.default_cpu_devices`; ``FLAPJAX_CPU_DEVICES=1`` for one).
With ``FLAPJAX_CACHE_DIR`` set, it also keeps compiled programs there (JAX's
persistent compilation cache), so a second process — a notebook, a script, the
command line — reuses them.  Conventions (frames, signs, units) are stated
once, in :mod:`flapjax.frames`.

The public names below are loaded on first use (PEP 562 ``__getattr__``), so
``import flapjax`` and the command line's ``--help`` do not import JAX; x64 is
switched on through ``JAX_ENABLE_X64`` before JAX loads (or through its config
if JAX is already imported).
"""

import importlib
import os
import sys
import types

from flapjax import config as _config  # os and sys only: importing it loads no JAX

_config.enable_x64()
try:
    _config.default_cpu_devices()
except ValueError as _err:
    if os.path.basename(sys.argv[0] if sys.argv else "") == "flapjax":  # the command line
        print(f"flapjax: error: {_err}", file=sys.stderr)  # its one-line errors, status 2
        raise SystemExit(2) from None
    raise
if os.environ.get("FLAPJAX_CACHE_DIR"):
    _config.enable_compilation_cache(os.environ["FLAPJAX_CACHE_DIR"])

#: public name → the module that defines it (``None``: the name is that module)
_PUBLIC = {
    "actuators": ("flapjax.actuators", None),
    "vehicles": ("flapjax.vehicles", None),
    "wrench": ("flapjax.aero.wrench", "wrench"),
    **{n: ("flapjax.analysis.averaging", n)
       for n in ("averaged_wrench", "cycle_average", "quadrature", "tethered_wrench_series")},
    **{n: ("flapjax.analysis.effectiveness", n) for n in ("Effectiveness", "control_effectiveness")},
    **{n: ("flapjax.analysis.linearize", n) for n in ("LinearModel", "linearize", "lqr", "modes")},
    "optimize_kinematics": ("flapjax.analysis.optimize", "optimize_kinematics"),
    **{n: ("flapjax.analysis.periodic", n)
       for n in ("compare_averaging", "periodic_orbit", "periodic_steady_state")},
    "stability_derivatives": ("flapjax.analysis.stability", "stability_derivatives"),
    **{n: ("flapjax.analysis.sweep", n) for n in ("sweep", "sweep_batch")},
    **{n: ("flapjax.analysis.trim", n) for n in ("TrimError", "TrimResult", "hover_trim")},
    **{n: ("flapjax.simulate", n) for n in ("Trajectory", "lqr_controller", "simulate")},
    **{n: ("flapjax.flight", n) for n in ("Flight", "fly", "initial_state")},
    **{n: ("flapjax.control.base", n)
       for n in ("AbstractController", "WingbeatMean", "CosineHold", "Schedule")},
    **{n: ("flapjax.study.design", n) for n in ("grid", "random_design")},
    **{n: ("flapjax.study.run", n) for n in ("open_study", "study")},
    **{n: ("flapjax.status", n)
       for n in ("ConvergenceError", "IntegrationError", "ShootingError", "Status")},
    **{n: ("flapjax.vehicle", n) for n in ("AbstractThruster", "Surface", "Vehicle")},
    "vehicle": ("flapjax.vehicles", "get"),
    **{n: ("flapjax.vehicles.parameters", n) for n in ("Parameter", "parameters")},
    **{n: ("flapjax.study.identify", n) for n in ("Identification", "identify")},
    "fit_coefficients": ("flapjax.study.coefficients", "fit_coefficients"),
}

__all__ = sorted(_PUBLIC)
__version__ = "0.1.0"


class _Package(types.ModuleType):
    """``flapjax.vehicle`` and ``flapjax.simulate`` stay functions when their submodules load.

    Two public functions share their names with submodules (``flapjax/vehicle.py``,
    ``flapjax/simulate.py``).  Eager imports used to rebind the names after the
    submodules; loading lazily, the import system would otherwise set the
    attributes to the modules when they are first imported.
    """

    def __setattr__(self, name, value):
        if isinstance(value, types.ModuleType) and _PUBLIC.get(name, (None, None))[1]:
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package


def __getattr__(name):
    try:
        module, attr = _PUBLIC[name]
    except KeyError:
        raise AttributeError(f"module 'flapjax' has no attribute {name!r}") from None
    value = importlib.import_module(module)
    value = value if attr is None else getattr(value, attr)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_PUBLIC))
