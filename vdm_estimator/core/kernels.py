"""Numba kernels of the EKF hot path (no Python overhead per matrix operation)."""

from __future__ import annotations

import numba
import numpy as np
import numpy.typing as npt

Arr = npt.NDArray[np.float64]


@numba.njit(cache=True)
def joseph_update(
    P: Arr,
    H: Arr,
    R: Arr,
    y: Arr,
    gate: float,
    force: bool,
    dx_out: Arr,
    gain_mask: Arr,
    proj0: int,
    proj: Arr,
    proj_rows: int,
) -> tuple[bool, float]:  # pragma: no cover - compiled
    """Gated Kalman update in Joseph form, in place on ``P`` (n, n).

    ``gain_mask`` (n,) multiplies the rows of ``K``: 1 estimates an element, 0 makes it a
    consider parameter (Schmidt-Kalman: used with its covariance, never corrected; the Joseph
    form below is the exact covariance of any gain, so ``P`` stays honest). ``proj0 >= 0``:
    the three gain rows from ``proj0`` are multiplied by ``proj`` (3, 3) in the columns of the
    first ``proj_rows`` measurement elements, a projector that makes one direction of that
    block a consider direction for those elements the same way (the heading of a body-frame
    attitude error against the accelerometer rows of the IMU: ``core/ekf.py``).

    ``S = H P H^T + R``; ``nis = y^T S^-1 y``; if ``nis <= gate`` (or ``force``):
    ``K = P H^T S^-1``, ``P <- (I - K H) P (I - K H)^T + K R K^T``, ``dx = K y``. The Joseph
    product is evaluated in its exactly expanded form ``P - K B^T - B K^T + K S K^T``
    (``B = P H^T``), which keeps its symmetry and its second-order insensitivity to errors in
    ``K`` at ``O(n^2 m)`` instead of ``O(n^3)`` cost.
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
    # K = B S^-1 with B = P H^T, by the Cholesky factor: K^T = S^-1 B^T
    Kt = np.empty((m, n))
    v = np.empty(m)
    for c in range(n):
        for i in range(m):  # forward: L v = B[c]
            acc = PHt[c, i]
            for k in range(i):
                acc -= L[i, k] * v[k]
            v[i] = acc / L[i, i]
        for i in range(m - 1, -1, -1):  # backward: L^T kt = v
            acc = v[i]
            for k in range(i + 1, m):
                acc -= L[k, i] * Kt[k, c]
            Kt[i, c] = acc / L[i, i]
        if gain_mask[c] != 1.0:
            for i in range(m):
                Kt[i, c] *= gain_mask[c]
    if proj0 >= 0:
        for i in range(min(proj_rows, m)):
            k0, k1, k2 = Kt[i, proj0], Kt[i, proj0 + 1], Kt[i, proj0 + 2]
            for r in range(3):
                Kt[i, proj0 + r] = proj[r, 0] * k0 + proj[r, 1] * k1 + proj[r, 2] * k2
    # Joseph form (I-KH) P (I-KH)^T + K R K^T, expanded exactly (valid for any K):
    # P - K B^T - B K^T + K S K^T, at O(n^2 m) cost
    KS = np.zeros((n, m))
    for i in range(n):
        for a in range(m):
            acc = 0.0
            for b in range(m):
                acc += Kt[b, i] * S[b, a]
            KS[i, a] = acc
    for i in range(n):
        for j in range(i, n):
            acc = P[i, j]
            for a in range(m):
                acc += -Kt[a, i] * PHt[j, a] - PHt[i, a] * Kt[a, j] + KS[i, a] * Kt[a, j]
            P[i, j] = acc
            P[j, i] = acc
    for i in range(n):
        acc = 0.0
        for a in range(m):
            acc += Kt[a, i] * y[a]
        dx_out[i] = acc
    return True, nis


@numba.njit(cache=True)
def covariance_predict(P: Arr, F: Arr, G: Arr, qc: Arr, dt: float) -> None:  # pragma: no cover
    """``P <- Phi P Phi^T + G diag(qc) G^T dt`` with ``Phi = I + F dt + F^2 dt^2 / 2``, in place.

    Phi is stored row-sparse (the VDM Jacobian is mostly zeros), so the two products cost
    ``O(nnz(Phi) n)`` instead of ``O(n^3)``. The result is symmetrised.
    """
    n = P.shape[0]
    nw = G.shape[1]
    # row-sparse structure of F: the F^2 term costs O(nnz(F) x row nnz), and every element of
    # Phi is summed in the same order (k ascending) as by dense loops over F
    fcols = np.empty((n, n), dtype=np.int64)
    fcnt = np.zeros(n, dtype=np.int64)
    for k in range(n):
        c = 0
        for j in range(n):
            if F[k, j] != 0.0:
                fcols[k, c] = j
                c += 1
        fcnt[k] = c
    Phi = np.zeros((n, n))
    for i in range(n):
        for a in range(fcnt[i]):
            k = fcols[i, a]
            fik = F[i, k]
            Phi[i, k] += fik * dt
            for b in range(fcnt[k]):
                j = fcols[k, b]
                Phi[i, j] += 0.5 * dt * dt * fik * F[k, j]
        Phi[i, i] += 1.0
    # row-sparse structure of Phi
    cols = np.empty((n, n), dtype=np.int64)
    vals = np.empty((n, n))
    cnt = np.zeros(n, dtype=np.int64)
    for i in range(n):
        c = 0
        for j in range(n):
            if Phi[i, j] != 0.0:
                cols[i, c] = j
                vals[i, c] = Phi[i, j]
                c += 1
        cnt[i] = c
    M = np.zeros((n, n))  # M = Phi P
    for i in range(n):
        for c in range(cnt[i]):
            k = cols[i, c]
            v = vals[i, c]
            for j in range(n):
                M[i, j] += v * P[k, j]
    # P' = M Phi^T (upper triangle, mirrored)
    for i in range(n):
        for j in range(i, n):
            acc = 0.0
            for c in range(cnt[j]):
                acc += M[i, cols[j, c]] * vals[j, c]
            P[i, j] = acc
            P[j, i] = acc
    # + G diag(qc) G^T dt, column by column of the (sparse) G. First order: the second-order
    # terms (F Q + Q F^T) dt^2 / 2 + F Q F^T dt^3 / 3 were measured (docs/estimator.md, round 6)
    # and made every long outage worse with this tuning (rtf15 474 -> 936 m)
    rows = np.zeros(n, dtype=np.int64)
    for w in range(nw):
        r = 0
        for i in range(n):
            if G[i, w] != 0.0:
                rows[r] = i
                r += 1
        s = qc[w] * dt
        for a in range(r):
            ia = rows[a]
            ga = G[ia, w] * s
            for b in range(r):
                P[ia, rows[b]] += ga * G[rows[b], w]


@numba.njit(cache=True)
def rk4_combine(x: Arr, k: Arr, dt: float, q0: int) -> None:  # pragma: no cover - compiled
    """``x += dt/6 (k0 + 2 k1 + 2 k2 + k3)``, then renormalise ``x[q0:q0+4]`` (q0 < 0: none)."""
    c = dt / 6.0
    for i in range(x.shape[0]):
        x[i] += c * (k[0, i] + 2.0 * k[1, i] + 2.0 * k[2, i] + k[3, i])
    if q0 >= 0:
        normalise_quat(x, q0)


@numba.njit(cache=True)
def rk4_stage(x: Arr, k: Arr, h: float, out: Arr) -> None:  # pragma: no cover - compiled
    """``out = x + h k``."""
    for i in range(x.shape[0]):
        out[i] = x[i] + h * k[i]


@numba.njit(cache=True)
def normalise_quat(x: Arr, q0: int) -> None:  # pragma: no cover - compiled
    """Renormalise the quaternion ``x[q0:q0+4]`` in place."""
    n = np.sqrt(x[q0] ** 2 + x[q0 + 1] ** 2 + x[q0 + 2] ** 2 + x[q0 + 3] ** 2)
    for i in range(4):
        x[q0 + i] /= n


@numba.njit(cache=True)
def save_if_finite(x: Arr, P: Arr, x_good: Arr, P_good: Arr) -> bool:  # pragma: no cover
    """The numerical guard's check and save in one call: if ``x`` and the diagonal of ``P`` are
    all finite, copy them into ``x_good``, ``P_good`` and return True; else touch nothing and
    return False. (Same result as ``np.isfinite(x).all() and np.isfinite(np.diag(P)).all()``
    followed by the two copies, without the temporaries.)"""
    for i in range(x.shape[0]):
        if not np.isfinite(x[i]):
            return False
    for i in range(P.shape[0]):
        if not np.isfinite(P[i, i]):
            return False
    x_good[:] = x
    P_good[:, :] = P
    return True
