"""Samara-inspired revolving-wing drone (Bai et al. 2022): preset, rotor, dynamics, stability, control.

Modules, lowest first (each imports only those before it):

* :mod:`~flapjax.vehicles.samara.preset` — parameters with provenance, the tip
  propellers, the component mass model and :func:`vehicle`;
* :mod:`~flapjax.vehicles.samara.rotor` — rotor coefficients and stability
  derivatives from blade-element momentum theory, hover, figures of merit;
* :mod:`~flapjax.vehicles.samara.dynamics` — the publication's full model of the spinning
  vehicle (lumped rotor coefficients and derivatives);
* :mod:`~flapjax.vehicles.samara.spinning` — the same vehicle on the generic free-flight
  dynamics: a blade held on the spinning body, blade elements at every instant;
* :mod:`~flapjax.vehicles.samara.reduced` — the reduced near-hover model and the
  closed-form (Routh–Hurwitz) passive-stability criterion;
* :mod:`~flapjax.vehicles.samara.stability` — stability maps, their figure, the
  ``flapjax stability`` document;
* :mod:`~flapjax.vehicles.samara.controller` — the NDI/INDI control laws;
* :mod:`~flapjax.vehicles.samara.closed_loop` — the loop closed on the full and
  averaged models, step metrics, the ``flapjax simulate samara`` run;
* :mod:`~flapjax.vehicles.samara.cli` — the preset's command-line section
  (loaded by the command line only).

The public names of all but the last are re-exported here, loaded on first
use (so registering the preset imports neither JAX nor these modules), and
``from flapjax.vehicles import samara; samara.flight_parameters()`` works.
"""

from __future__ import annotations

import importlib

from flapjax.vehicles.registry import Preset, register

TITLE = "Samara-inspired revolving-wing drone (Bai et al., Sci. Robot. 7, eabg5913, 2022)."
SECTIONS = ("effectiveness", "sweep", "trim", "linearize", "stability", "simulate")
REFERENCE = {"spin_rate": 18.8}  # the published hover spin rate (rad/s), preset.PUBLISHED

PRESET = register(Preset(name="samara", builder="flapjax.vehicles.samara.preset:vehicle",
                         title=TITLE, sections=SECTIONS, reference=REFERENCE,
                         cli="flapjax.vehicles.samara.cli"))

#: public name → the submodule that defines it
_LAZY = {
    **dict.fromkeys((
        "averaged_closed_loop_eigenvalues", "floquet_exponents", "lateral_step",
        "reduced_lateral_step", "simulate_doc", "step_figure", "step_metrics", "tilt"),
        "flapjax.vehicles.samara.closed_loop"),
    **dict.fromkeys((
        "ALTITUDE_POLE", "CONTROL_DT", "LATERAL_POLE", "OUTPUT_HEIGHT", "ControllerMemory",
        "NDIGains", "altitude_thrust", "averaged_plant", "design_matrices", "design_plant",
        "inclination", "lateral_force", "output_matrix", "transmission_zeros"),
        "flapjax.vehicles.samara.controller"),
    **dict.fromkeys((
        "FlightParameters", "body_forces", "flight_parameters", "full_linearisation",
        "hover_state", "vector_field"),
        "flapjax.vehicles.samara.dynamics"),
    **dict.fromkeys(("OnSpinning", "blade_element_step"), "flapjax.vehicles.samara.blade_loop"),
    **dict.fromkeys(("HoverModes", "hover_modes", "lumped_modes", "lumped_span_damping"),
                    "flapjax.vehicles.samara.modes"),
    **dict.fromkeys((
        "DEFAULTS", "PUBLISHED", "TRIM_EQUATIONS", "TRIM_FREE", "TipPropellers",
        "component_model", "planform", "spinning_inertia", "vehicle"),
        "flapjax.vehicles.samara.preset"),
    **dict.fromkeys((
        "I_CROSS", "REDUCED_FIELDS", "ReducedModel", "passive_stability", "reduced_linear_model",
        "routh_hurwitz_terms"),
        "flapjax.vehicles.samara.reduced"),
    **dict.fromkeys((
        "N_SAMPLES", "RotorDerivatives", "bemt_figures_of_merit", "closed_form_hover",
        "figures_of_merit", "hover_controls", "hover_spin_rate", "induced_velocity",
        "rotor_coefficients", "rotor_derivatives", "rotor_wrench"),
        "flapjax.vehicles.samara.rotor"),
    **dict.fromkeys((
        "default_maps", "stability_doc", "stability_figure", "stability_map"),
        "flapjax.vehicles.samara.stability"),
    **dict.fromkeys((
        "SpinningHover", "full_state", "spinning_hover", "spinning_vehicle", "thrust_controls"),
        "flapjax.vehicles.samara.spinning"),
}

__all__ = sorted(["PRESET", "REFERENCE", "SECTIONS", "TITLE", *_LAZY])


def __getattr__(name):
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(_LAZY[name]), name)
