"""Bat (*Cynopterus brachyotis*): articulated segment wings, bones, forward flight, uncertainty.

Modules: :mod:`~flapjax.vehicles.bat.preset` (parameters, :func:`vehicle`),
:mod:`~flapjax.vehicles.bat.synthetic` (:func:`synthetic_kinematics`),
:mod:`~flapjax.vehicles.bat.data` (:func:`load_kinematics`, the CSV layout),
:mod:`~flapjax.vehicles.bat.inertia` (:func:`wing_points`, :func:`wing_mass_properties`),
:mod:`~flapjax.vehicles.bat.loads` (:func:`segment_loads`),
:mod:`~flapjax.vehicles.bat.studies` (:func:`camber_study`, :func:`monte_carlo`),
:mod:`~flapjax.vehicles.bat.flight` (the articulated free flight) and
:mod:`~flapjax.vehicles.bat.cli` (the command-line section).  Registering the
preset imports nothing heavy; the names below load their modules on first use.
"""

from __future__ import annotations

import importlib

from flapjax.vehicles.registry import Preset, register

TITLE = "Bat (Cynopterus brachyotis): articulated segment wings, forward flight"
SECTIONS = ("effectiveness", "sweep", "simulate", "montecarlo")

PRESET = register(Preset(name="bat", builder="flapjax.vehicles.bat.preset:vehicle",
                         title=TITLE, sections=SECTIONS, cli="flapjax.vehicles.bat.cli"))

#: public name → the submodule that defines it
_LAZY = {
    **{n: "flapjax.vehicles.bat.preset"
       for n in ("BODY_AXES", "DEFAULTS", "BatVehicle", "flight_velocity", "trunk", "vehicle")},
    "synthetic_kinematics": "flapjax.vehicles.bat.synthetic",
    **{n: "flapjax.vehicles.bat.data" for n in ("WingKinematics", "load_kinematics",
                                                "write_kinematics")},
    **{n: "flapjax.vehicles.bat.inertia" for n in ("BoneMasses", "segment_frames", "wing_mass_properties",
                                                   "wing_point_velocities", "wing_points")},
    **{n: "flapjax.vehicles.bat.loads" for n in ("loads_wrench", "segment_loads")},
    **{n: "flapjax.vehicles.bat.studies" for n in ("camber_study", "monte_carlo",
                                                   "perturbed_vehicle")},
    "monte_carlo_flight": "flapjax.vehicles.bat.uncertainty",
    **{n: "flapjax.vehicles.bat.flight"
       for n in ("InverseDynamics", "forward_run", "inverse_dynamics", "level_flight_state",
                 "monte_carlo_loop", "monte_carlo_runs")},
}

__all__ = ["PRESET", "SECTIONS", "TITLE", *_LAZY]


def __getattr__(name):
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(_LAZY[name]), name)
