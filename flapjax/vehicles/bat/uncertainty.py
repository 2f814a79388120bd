"""Monte Carlo of the bat's cycle averages together with the spread of its free flight.

:func:`monte_carlo_flight` draws the same keys for :func:`flapjax.vehicles.bat.studies.monte_carlo`
(the cycle-averaged wrench) and for the articulated free flight
(:func:`flapjax.vehicles.bat.flight.monte_carlo_runs`: each draw's vehicle and flight speed from
:func:`~flapjax.vehicles.bat.studies.perturbed_vehicle`, flown ``n_beats`` wingbeats from level
flight), and adds the mean and standard deviation of the final position (W) and velocity (B).
"""

from __future__ import annotations

import jax
import numpy as np

from flapjax.vehicles.bat.studies import COEFFICIENT_SD, MARKER_NOISE, SPEED_SD, monte_carlo

STATES = {"position_w_m": slice(0, 3), "velocity_b_m_s": slice(7, 10)}


def monte_carlo_flight(vehicle, n: int, key, n_beats: int = 2, scale: float = 1.0,
                       marker_noise: float = MARKER_NOISE, speed_sd: float = SPEED_SD,
                       coefficient_sd: float = COEFFICIENT_SD, n_samples: int = 32):
    """:func:`~flapjax.vehicles.bat.studies.monte_carlo` plus ``"trajectory"``: final-state spread."""
    from flapjax.vehicles.bat.flight import monte_carlo_runs

    sd = dict(scale=scale, marker_noise=marker_noise, speed_sd=speed_sd,
              coefficient_sd=coefficient_sd)
    out = monte_carlo(vehicle, n, key, n_samples=n_samples, **sd)
    runs = monte_carlo_runs(vehicle, jax.random.split(key, int(n)), n_beats=int(n_beats), **sd)
    final = np.asarray(runs["final_states"])
    out["trajectory"] = {
        "n_beats": int(n_beats),
        **{name: {"mean": final[:, s].mean(axis=0).tolist(),
                  "std": final[:, s].std(axis=0, ddof=1).tolist()} for name, s in STATES.items()},
    }
    return out
