"""A coefficient model scaled: ``(k_L C_L(α), k_D C_D(α))`` of any model (the factors array leaves).

Presets whose published fit has no free amplitude (the hawkmoth's Usherwood
fit) expose these factors as parameters, so a fit to measured forces or a
design study can move them; ``k = 1`` is the published model.
"""

from __future__ import annotations

from flapjax.aero.coefficients import AbstractCoefficients


class Scaled(AbstractCoefficients):
    """``base`` with its lift and drag coefficients multiplied by ``lift`` and ``drag``."""

    base: AbstractCoefficients
    lift: float = 1.0
    drag: float = 1.0

    def __call__(self, alpha):
        c_l, c_d = self.base(alpha)
        return self.lift * c_l, self.drag * c_d
