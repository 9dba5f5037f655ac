"""Episodes under a given γ schedule (one γ per env step), many at once: the oracle's inner loop.

:func:`run_schedules` runs one full episode per row of ``gammas`` from the same initial state
with the env's own compiled step (:func:`flexbase_env.simulator.step`), and returns the figures
the harness scores a run by: the time-integrated base energy Σ_k E_f,k · dt (the
``Ef_integral`` of :func:`flexbase_env.metrics.episode_metrics`), the peak robot joint speed
(the ends of every control period) and the status (instability ends the episode, as in the env).
The rows run through the structure-of-arrays kernel (:func:`flexbase_env.batch_kernel.
run_schedules_soa`, bit-identical to :func:`run_schedules`, the scalar reference), in blocks
spread over numba's threads.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .batch_kernel import run_schedules_soa
from .params import D_EF, D_THD_PEAK, N_DIAG, P_DT, P_NCTRL
from .simulator import OK, step


@njit(cache=True, nogil=True)
def run_schedule(prm, x0, gammas, hard_limit, sigma_tol):
    """One episode of ``len(gammas)`` env steps from x0 with γ_k = gammas[k]: returns
    (Σ E_f dt, peak |θ̇_i| in rad/s, status of the last step, steps run)."""
    x = x0.copy()
    diag = np.zeros(N_DIAG)
    dt = prm[P_DT] * prm[P_NCTRL]
    ef = 0.0
    peak = 0.0
    for k in range(gammas.shape[0]):
        st = step(prm, x, k, gammas[k], hard_limit, sigma_tol, diag)
        ef += diag[D_EF]
        v = diag[D_THD_PEAK]
        peak = v if v > peak else peak
        if st != OK:
            return ef * dt, peak, st, k + 1
    return ef * dt, peak, OK, gammas.shape[0]


@njit(cache=True, nogil=True, parallel=True)
def run_schedules(prm, x0, gammas, hard_limit, sigma_tol, ef_integral, peak, status, steps):
    """:func:`run_schedule` for every row i of ``gammas`` (n, n_steps); results in the
    output arrays (length n)."""
    for i in prange(gammas.shape[0]):
        e, p, s, n = run_schedule(prm, x0, gammas[i], hard_limit, sigma_tol)
        ef_integral[i] = e
        peak[i] = p
        status[i] = s
        steps[i] = n


def evaluate_schedules(
    prm: np.ndarray, x0: np.ndarray, gammas: np.ndarray, hard_limit: float, sigma_tol: float
) -> dict[str, np.ndarray]:
    """Run every row of ``gammas`` (n, n_steps; values in [0, 1]) and return the arrays
    ``Ef_integral`` (J·s), ``peak_speed`` (rad/s), ``status`` and ``steps``."""
    g = np.ascontiguousarray(np.clip(np.atleast_2d(np.asarray(gammas, np.float64)), 0.0, 1.0))
    if not np.isfinite(g).all():
        raise ValueError("gammas: every γ must be a finite number in [0, 1]")
    n = g.shape[0]
    out = {
        "Ef_integral": np.zeros(n),
        "peak_speed": np.zeros(n),
        "status": np.zeros(n, np.int64),
        "steps": np.zeros(n, np.int64),
    }
    run_schedules_soa(
        prm,
        np.asarray(x0, np.float64),
        g,
        float(hard_limit),
        float(sigma_tol),
        out["Ef_integral"],
        out["peak_speed"],
        out["status"],
        out["steps"],
    )
    return out
