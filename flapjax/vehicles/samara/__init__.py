"""Samara-inspired revolving-wing drone (Bai et al. 2022): preset, rotor, dynamics, stability, control.

Modules, lowest first (each imports only those before it):

* :mod:`~flapjax.vehicles.samara.preset` — parameters with provenance, the tip
  propellers, the component mass model and :func:`vehicle`;
* :mod:`~flapjax.vehicles.samara.rotor` — rotor coefficients and stability
  derivatives from blade-element momentum theory, hover, figures of merit;
* :mod:`~flapjax.vehicles.samara.dynamics` — the full model of the spinning vehicle;
* :mod:`~flapjax.vehicles.samara.reduced` — the reduced near-hover model and the
  closed-form (Routh–Hurwitz) passive-stability criterion;
* :mod:`~flapjax.vehicles.samara.stability` — stability maps, their figure, the
  ``flapjax stability`` document;
* :mod:`~flapjax.vehicles.samara.controller` — the NDI/INDI control laws;
* :mod:`~flapjax.vehicles.samara.closed_loop` — the loop closed on the full and
  averaged models, step metrics, the ``flapjax simulate samara`` run;
* :mod:`~flapjax.vehicles.samara.cli` — the preset's command-line section
  (loaded by the command line only).

The public names of all but the last are re-exported here, so
``from flapjax.vehicles import samara; samara.flight_parameters()`` works.
"""

from __future__ import annotations

from flapjax.vehicles.registry import Preset, register
from flapjax.vehicles.samara.closed_loop import (
    averaged_closed_loop_eigenvalues,
    floquet_exponents,
    lateral_step,
    reduced_lateral_step,
    simulate_doc,
    step_figure,
    step_metrics,
    tilt,
)
from flapjax.vehicles.samara.controller import (
    ALTITUDE_POLE,
    CONTROL_DT,
    LATERAL_POLE,
    OUTPUT_HEIGHT,
    ControllerMemory,
    NDIGains,
    altitude_thrust,
    averaged_plant,
    design_matrices,
    design_plant,
    inclination,
    lateral_force,
    output_matrix,
    transmission_zeros,
)
from flapjax.vehicles.samara.dynamics import (
    FlightParameters,
    body_forces,
    flight_parameters,
    full_linearisation,
    hover_state,
    vector_field,
)
from flapjax.vehicles.samara.preset import (
    DEFAULTS,
    PUBLISHED,
    REFERENCE,
    SECTIONS,
    TITLE,
    TRIM_EQUATIONS,
    TRIM_FREE,
    TipPropellers,
    component_model,
    planform,
    spinning_inertia,
    vehicle,
)
from flapjax.vehicles.samara.reduced import (
    I_CROSS,
    REDUCED_FIELDS,
    ReducedModel,
    passive_stability,
    reduced_linear_model,
    routh_hurwitz_terms,
)
from flapjax.vehicles.samara.rotor import (
    N_SAMPLES,
    RotorDerivatives,
    bemt_figures_of_merit,
    closed_form_hover,
    figures_of_merit,
    hover_controls,
    hover_spin_rate,
    induced_velocity,
    rotor_coefficients,
    rotor_derivatives,
    rotor_wrench,
)
from flapjax.vehicles.samara.stability import (
    default_maps,
    stability_doc,
    stability_figure,
    stability_map,
)

PRESET = register(Preset(name="samara", builder=vehicle, title=TITLE, sections=SECTIONS,
                         reference=REFERENCE, cli="flapjax.vehicles.samara.cli"))

__all__ = [
    "ALTITUDE_POLE", "CONTROL_DT", "DEFAULTS", "I_CROSS", "LATERAL_POLE", "N_SAMPLES",
    "OUTPUT_HEIGHT", "PRESET", "PUBLISHED", "REDUCED_FIELDS", "REFERENCE", "SECTIONS", "TITLE",
    "TRIM_EQUATIONS", "TRIM_FREE", "ControllerMemory", "FlightParameters", "NDIGains",
    "ReducedModel", "RotorDerivatives", "TipPropellers", "altitude_thrust",
    "averaged_closed_loop_eigenvalues", "averaged_plant", "bemt_figures_of_merit", "body_forces",
    "closed_form_hover", "component_model", "default_maps", "design_matrices", "design_plant",
    "figures_of_merit", "flight_parameters", "floquet_exponents", "full_linearisation",
    "hover_controls", "hover_spin_rate", "hover_state", "inclination", "induced_velocity",
    "lateral_force", "lateral_step", "output_matrix", "passive_stability", "planform",
    "reduced_lateral_step", "reduced_linear_model", "rotor_coefficients", "rotor_derivatives",
    "rotor_wrench", "routh_hurwitz_terms", "simulate_doc", "spinning_inertia", "stability_doc",
    "stability_figure", "stability_map", "step_figure", "step_metrics", "tilt",
    "transmission_zeros", "vector_field", "vehicle",
]
