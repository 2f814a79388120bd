"""Control design on a linear model: continuous LQR and the python-control export.

Default weights are Bryson's rule on the model's characteristic scales
(:func:`flapjax.analysis.scales.bryson_weights`), the same weights the
sampled-data design of :func:`flapjax.simulate.discrete_lqr` uses.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from flapjax.analysis.scales import bryson_weights


class LQRSolution(tuple):
    """``(K, S, E)`` as from ``control.lqr``: gain (m, n), Riccati solution, closed-loop poles.

    ``δu = −K δx`` with ``K`` over all of the model's inputs (rows of inputs
    left out of the design are zero).
    """

    def __new__(cls, K, S, E):
        return super().__new__(cls, (K, S, E))

    K = property(lambda self: self[0])
    S = property(lambda self: self[1])
    E = property(lambda self: self[2])


def lqr(model, Q=None, R=None, *, inputs=None) -> LQRSolution:
    """Continuous LQR for ``model`` (cost ∫ δxᵀQδx + δuᵀRδu dt).

    Defaults are Bryson's rule on the model's characteristic scales,
    ``Q = diag(1/state_scale²)``, ``R = diag(1/input_scale²)``; ``inputs``
    restricts the design to named inputs (``R`` then sized for those).
    Raises ``ValueError`` if the Riccati equation has no stabilising
    solution (an uncontrollable unstable mode) or a closed-loop pole is not
    in the open left half-plane.
    """
    idx = list(range(model.n_inputs)) if inputs is None else [model.input_index(n) for n in inputs]
    b = model.B[:, idx]
    q, r = bryson_weights(model.state_scale, model.input_scale[idx], Q, R)
    n, m = model.n_states, len(idx)
    if q.shape != (n, n):
        raise ValueError(f"Q must have shape ({n}, {n}), got {q.shape}")
    if r.shape != (m, m):
        raise ValueError(f"R must have shape ({m}, {m}), got {r.shape}")
    try:
        s = scipy.linalg.solve_continuous_are(model.A, b, q, r)
    except (np.linalg.LinAlgError, ValueError) as err:
        used = ", ".join(model.input_names[i] for i in idx)
        raise ValueError(f"LQR: no stabilising Riccati solution ({err}); "
                         f"is every unstable mode controllable by {used}?") from None
    k_sub = np.linalg.solve(r, b.T @ s)
    k = np.zeros((model.n_inputs, n))
    k[idx] = k_sub
    e = np.linalg.eigvals(model.A - model.B @ k)
    if not np.all(e.real < 0):
        worst = e[np.argmax(e.real)]
        raise ValueError(f"LQR: closed-loop pole {worst:.4g} is not stable")
    return LQRSolution(k, s, e)


def to_statespace(model):
    """``control.StateSpace`` with all states as outputs (C = I, D = 0), signals named."""
    import control

    n = model.n_states
    return control.ss(
        model.A, model.B, np.eye(n), np.zeros((n, model.n_inputs)),
        states=list(model.state_names), inputs=list(model.input_names),
        outputs=list(model.state_names), name=model.vehicle_name or "flapjax",
    )
