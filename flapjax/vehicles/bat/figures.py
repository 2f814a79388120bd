"""The bat's figures: lift and thrust over the wingbeat, with and without camber."""

from __future__ import annotations

import numpy as np

from flapjax.figures import pyplot, styled
from flapjax.vehicles.bat.studies import cycle_forces


@styled
def forces_figure(vehicle, u=None, n: int = 64):
    """Lift and thrust (N) against the wingbeat phase in level flight; cambered and flat membrane."""
    u = np.asarray(vehicle.controls.nominal if u is None else u, dtype=float)
    flat = u.copy()
    flat[vehicle.controls.index("camber_scale")] = 0.0
    fig, axes = pyplot().subplots(1, 2, figsize=(9.0, 3.6))
    for controls, label, style in ((u, "cambered", "-"), (flat, "flat membrane", "--")):
        phase, lift, thrust = cycle_forces(vehicle, controls, n)
        axes[0].plot(phase, lift, style, lw=1.0, label=f"{label} (mean {lift[:-1].mean():.3f} N)")
        axes[1].plot(phase, thrust, style, lw=1.0, label=f"{label} (mean {thrust[:-1].mean():.3f} N)")
    axes[0].axhline(float(vehicle.weight), color="0.4", lw=0.8, ls=":", label="weight")
    for ax, label in zip(axes, ("lift F_z (N)", "thrust F_x (N)"), strict=True):
        ax.set(xlabel="wingbeat phase t f (cycles; downstroke first)", ylabel=label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"{vehicle.name}: aerodynamic force over one wingbeat at "
                 f"{float(vehicle.flight_speed):.2f} m/s, both wings")
    return fig
