"""Sine and cosine for the compiled kernels, branch-free so that loops over envs vectorise.

:func:`sincos` reduces x = k·π/2 + r, |r| ≤ π/4, with π/2 split in three parts (Cody–Waite) and
evaluates the fdlibm minimax polynomials of sin and cos on r; the quadrant k picks and signs the
pair with selects instead of branches. Both kernels (the scalar one of the single env and the
structure-of-arrays one of the batch, :mod:`flexbase_env.batch_kernel`) take every sine and
cosine from here, so they agree bit for bit; against libm the error is within 1 ulp for the
angles of this model (|x| up to ~1e5 rad; tests/test_batch_kernel.py).
"""

from __future__ import annotations

import numpy as np
from numba import njit

_PIO2_1 = 1.57079632673412561417e00  # first 33 bits of π/2
_PIO2_2 = 6.07710050650619224932e-11  # next 33 bits
_PIO2_3 = 2.02226624879595063154e-21  # the rest
_TWO_OVER_PI = 6.36619772367581382433e-01
_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10
_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def sincos(x):
    """(sin x, cos x); NaN for a non-finite x."""
    k = np.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - k * _PIO2_1) - k * _PIO2_2) - k * _PIO2_3
    z = r * r
    sp = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    cp = 1.0 - 0.5 * z + z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    half = k * 0.5
    odd = half != np.floor(half)
    quarter = k * 0.25
    frac = quarter - np.floor(quarter)  # 0, 1/4, 1/2, 3/4 for the quadrants 0..3
    s0 = cp if odd else sp
    c0 = sp if odd else cp
    s = -s0 if frac >= 0.5 else s0
    c = -c0 if (frac == 0.25 or frac == 0.5) else c0
    return s, c
