"""What a vehicle says about itself: the metadata a preset attaches to the vehicle it builds.

Analyses read defaults from ``vehicle.info`` (never by importing a module named
after the vehicle), so a renamed or hand-built vehicle keeps or sets its own.
A :class:`VehicleInfo` is static (hashable): changing it recompiles nothing
that depends only on arrays.  An :class:`Origin` records the preset and the
physical parameters a vehicle was built from (array leaves, so a batch of
vehicles built by ``jax.vmap`` over the preset's builder carries its batch of
parameters).
"""

from __future__ import annotations

import dataclasses

import equinox as eqx


@dataclasses.dataclass(frozen=True)
class VehicleInfo:
    """Static metadata of a vehicle.

    ``title``: one line for listings.  ``body_axes``: which body axes its
    wrenches, inertia and hinges are expressed in.  ``trim_inputs``: the
    default free inputs of :func:`flapjax.hover_trim`; ``trim_equations``: the
    wrench components a trim solves (default: chosen by symmetry).
    ``design_inputs``: the default inputs of :func:`flapjax.optimize_kinematics`.
    ``sections``: the report/CLI sections that apply to it (e.g. ``"trim"``,
    ``"linearize"``, ``"floquet"``).
    """

    title: str = ""
    body_axes: str = "body axes (x forward, y left, z up)"
    trim_inputs: tuple[str, ...] | None = None
    trim_equations: tuple[str, ...] | None = None
    design_inputs: tuple[str, ...] | None = None
    sections: tuple[str, ...] = ()

    def replace(self, **fields) -> VehicleInfo:
        return dataclasses.replace(self, **fields)


class Origin(eqx.Module):
    """The preset and physical parameters a vehicle was built from.

    ``preset``: the registry name; ``values``: every float parameter of the
    preset (its defaults with the overrides applied), SI, as array leaves, so
    that vehicles built with other values share one structure (nothing
    recompiles); ``static``: the parameters that are not numbers (switches,
    tuples) and the builder's structural options (``n_strips``), as
    ``(name, value)`` pairs.  The overrides are the values that differ from the
    preset's defaults (:func:`flapjax.vehicles.registry.provenance`).  A vehicle
    changed after it was built (``eqx.tree_at``, ``Vehicle.replace``) keeps its
    origin: whoever rebuilds from it compares the result with the vehicle
    (:func:`flapjax.study.params.resolve` does).
    """

    preset: str = eqx.field(static=True)
    values: dict
    static: tuple = eqx.field(static=True, default=())
