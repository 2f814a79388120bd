"""What a vehicle says about itself: the metadata a preset attaches to the vehicle it builds.

Analyses read defaults from ``vehicle.info`` (never by importing a module named
after the vehicle), so a renamed or hand-built vehicle keeps or sets its own.
A :class:`VehicleInfo` is static (hashable): changing it recompiles nothing
that depends only on arrays.
"""

from __future__ import annotations

import dataclasses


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
