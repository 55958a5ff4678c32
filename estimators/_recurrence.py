"""The first-order linear recurrence y_k = a_k y_{k−1} + c_k, vectorised.

Both causal filters of the estimators (q̇ and the EFOGM residual) are of this form.
Constant a: ``scipy.signal.lfilter``. Varying a (sample jitter, or just the float
rounding of long time axes): in chunks over which A_j = Π_{i≤j} a_i stays above
e^{−600}, y_j = A_j (y_start + Σ_{i≤j} c_i / A_i), then chunk by chunk. Agrees with the
plain loop to ~1e-14 relative.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import lfilter

__all__ = ["first_order_recurrence"]


def first_order_recurrence(a: np.ndarray, c: np.ndarray, y0: np.ndarray) -> np.ndarray:
    """a (N,) in [0, 1], c (N, m), y0 (m,) → y (N, m) with y_k = a_k y_{k−1} + c_k, y_{−1} = y0."""
    a = np.asarray(a, dtype=float)
    c = np.asarray(c, dtype=float)
    y0 = np.asarray(y0, dtype=float)
    n = a.size
    if n == 0:
        return np.zeros_like(c)
    if np.ptp(a) == 0.0:
        y, _ = lfilter([1.0], [1.0, -a[0]], c, axis=0, zi=(a[0] * y0)[None, :])
        return y
    y = np.empty_like(c)
    decay = -np.log(np.maximum(a, 1e-300)).max()
    chunk = int(max(1, min(n, 600.0 // decay))) if decay > 0 else n
    start = y0
    for i in range(0, n, chunk):
        ac = np.cumprod(a[i:i + chunk])
        if ac[-1] < 1e-280:  # a step with a ≈ 0 inside: plain loop for this chunk
            for k in range(i, min(i + chunk, n)):
                start = a[k] * start + c[k]
                y[k] = start
            continue
        seg = ac[:, None] * (start + np.cumsum(c[i:i + chunk] / ac[:, None], axis=0))
        y[i:i + chunk] = seg
        start = seg[-1]
    return y
