"""Numba kernels of the EKF hot path (no Python overhead per matrix operation)."""

from __future__ import annotations

import numba
import numpy as np
import numpy.typing as npt

Arr = npt.NDArray[np.float64]


@numba.njit(cache=True)
def joseph_update(
    P: Arr, H: Arr, R: Arr, y: Arr, gate: float, force: bool, dx_out: Arr
) -> tuple[bool, float]:  # pragma: no cover - compiled
    """Gated Kalman update in Joseph form, in place on ``P`` (n, n).

    ``S = H P H^T + R``; ``nis = y^T S^-1 y``; if ``nis <= gate`` (or ``force``):
    ``K = P H^T S^-1``, ``P <- (I - K H) P (I - K H)^T + K R K^T`` (symmetrised), ``dx = K y``.
    Returns ``(accepted, nis)``; a non-positive-definite ``S`` is rejected with ``nis = inf``.
    """
    n = P.shape[0]
    PHt = P @ H.T
    S = H @ PHt + R
    m = S.shape[0]
    # Cholesky by hand (no exception path inside numba)
    L = np.zeros((m, m))
    for i in range(m):
        for j in range(i + 1):
            acc = S[i, j]
            for k in range(j):
                acc -= L[i, k] * L[j, k]
            if i == j:
                if acc <= 0.0:
                    return False, np.inf
                L[i, i] = np.sqrt(acc)
            else:
                L[i, j] = acc / L[j, j]
    w = np.zeros(m)
    for i in range(m):
        acc = y[i]
        for k in range(i):
            acc -= L[i, k] * w[k]
        w[i] = acc / L[i, i]
    nis = 0.0
    for i in range(m):
        nis += w[i] * w[i]
    if not np.isfinite(nis) or (nis > gate and not force):
        return False, nis
    Sinv = np.linalg.inv(S)
    K = PHt @ Sinv
    A = -K @ H
    for i in range(n):
        A[i, i] += 1.0
    Pn = A @ P @ A.T + K @ R @ K.T
    for i in range(n):
        for j in range(i, n):
            v = 0.5 * (Pn[i, j] + Pn[j, i])
            P[i, j] = v
            P[j, i] = v
    dx_out[:] = K @ y
    return True, nis
