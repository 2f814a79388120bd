"""The figure of an identification: the fitted model against the data, and the residuals.

Top row: each channel's model value (fitted parameters) against the measured one
at every sample, with the line of equality (mN for forces, mN·mm for moments, mm
and degrees for a trajectory's poses).
Bottom row: the residuals (data − model) against the sample index, with ±1
residual RMS.  The title names the fitted values and their standard errors.
"""

from __future__ import annotations

import numpy as np

from flapjax.figures import pyplot, styled, wrap

#: SI unit → (scale, the unit plotted)
_SHOWN = {"N": (1e3, "mN"), "N*m": (1e6, "mN·mm"), "m": (1e3, "mm"), "rad": (180 / np.pi, "°")}


@styled
def fit_figure(result, data=None, title: str = ""):
    """Model vs data (top) and residuals (bottom) for each of the six channels."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 6, figsize=(15.0, 5.6))
    predicted = np.asarray(result.predicted).reshape(-1, 6)  # a series: every sample
    residuals = np.asarray(result.residuals).reshape(-1, 6)
    measured = predicted + residuals
    for k, name in enumerate(result.channels):
        s, unit = _SHOWN.get(result.channel_units[k], (1.0, result.channel_units[k]))
        y, m, r = measured[:, k] * s, predicted[:, k] * s, residuals[:, k] * s
        ax = axes[0, k]
        ax.plot(y, m, "o", ms=3, color="C0", label="samples")
        lo, hi = float(min(y.min(), m.min())), float(max(y.max(), m.max()))
        pad = 0.05 * (hi - lo) if hi > lo else 1.0
        ax.plot([lo - pad, hi + pad], [lo - pad, hi + pad], "-", color="0.4", lw=0.8,
                label="model = data")
        ax.set_xlabel(f"measured {name} ({unit})")
        ax.set_ylabel(f"model {name} ({unit})")
        ax.set_title(name)
        ax = axes[1, k]
        ax.plot(np.arange(r.size), r, "o", ms=3, color="C1")
        rms = result.residual_rms[name] * s
        for sign in (-1.0, 1.0):
            ax.axhline(sign * rms, color="0.4", lw=0.8, ls="--")
        ax.axhline(0.0, color="0.2", lw=0.6)
        ax.set_xlabel("sample (time index)" if result.channels[0] == "x" else
                      "sample (design index)" if np.ndim(result.predicted) == 2
                      else "sample (design × phase index)")
        ax.set_ylabel(f"residual {name} ({unit})")
    axes[0, 0].legend(loc="upper left", fontsize="small")
    fitted = ", ".join(f"{n} = {result.values[n]:.5g} ± {result.std[n]:.2g}"
                       + (f" {result.units[n]}" if result.units[n] not in ("", "1") else "")
                       for n in result.names)
    head = title or "Identification: fitted model against the data (top), residuals (bottom)"
    fig.suptitle(wrap(f"{head}\n{fitted}; dashed: ±1 residual RMS", 15.0))
    return fig
