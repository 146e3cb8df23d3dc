"""Joint estimation of the VDM coefficients and a piecewise-constant wind.

Model (VDMNav eq. (4), (8)): ``m f_b = [F_T, 0, 0] + R_bw^T F_w`` and
``M = I omega_dot + omega x (I omega)``, each linear in the coefficients given the air data
``V_b = R_nb^T (v_n - w_n)`` (:mod:`.regressors`).  The wind enters nonlinearly, so it is
estimated by variable projection: for a trial wind the coefficients are the weighted linear
least-squares solution, and the wind (constant per segment) minimises the remaining robustly
weighted residual (Gauss-Newton / trust region, ``scipy.optimize.least_squares``).  Weights are
Huber IRLS weights, with a per-equation scale from the median absolute deviation.  The final
1-sigma uncertainties come from the joint Jacobian in coefficients *and* wind, inflated for the
residuals' lag-1 autocorrelation (an AR(1) effective sample size).  By default the moment
equations are then refitted with gust-resolving air data (:mod:`.gustfit`, :mod:`.airdata`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.optimize import least_squares

from vdm_estimator.config import PlatformConfig
from vdm_estimator.identify.preprocess import Samples
from vdm_estimator.identify.regressors import GROUPS, Geometry, PlatformModel, air_data

Arr = npt.NDArray[np.float64]
IntArr = npt.NDArray[np.intp]
HUBER_K = 3.0  # only gross outliers: manoeuvre transients carry larger model error, not blunders


@dataclass
class GroupFit:
    """Fit of one equation group: coefficient values/sigmas (names order), residual RMS in the
    group's unit (N or N m), explained variance (1 - SSR/SST), condition number of the
    column-normalised design, fraction of down-weighted rows."""

    group: str
    names: tuple[str, ...]
    values: Arr
    sigmas: Arr
    rms: float
    explained: float
    cond: float
    outlier_fraction: float
    inflation: float


@dataclass
class FitResult:
    """All groups, the segment wind (n_seg, 3) [m/s] with 1-sigma, and segment edges [s]."""

    groups: dict[str, GroupFit]
    wind: Arr
    wind_sigma: Arr
    seg_edges: Arr
    n_samples: int
    air_data: str = "segment wind"  #: moment air data: segment wind / accelerometer / reference
    reliability: dict[str, float] | None = None  #: non-gust fraction of alpha / beta variance
    slope_from_prior: tuple[str, ...] = ()  #: force columns held (prior / zero: turbulence)
    turbulent_angles: tuple[str, ...] = ()  #: angles whose inertial estimate is mostly gust
    segment_explained: dict[str, float] | None = None  #: explained variance, segment air data

    def values(self) -> dict[str, float]:
        return {
            n: float(v)
            for g in self.groups.values()
            for n, v in zip(g.names, g.values, strict=False)
        }

    def sigmas(self) -> dict[str, float]:
        return {
            n: float(s)
            for g in self.groups.values()
            for n, s in zip(g.names, g.sigmas, strict=False)
        }


def geometry(cfg: PlatformConfig, h_m: float | None = None) -> Geometry:
    """Reference geometry of a platform config, with the density the VDM uses at height ``h_m``
    (the flight's mean height; None: the configured ``rho``). One density per flight: the
    heights of a calibration flight move the ISA density by about 1 % per 100 m."""
    return Geometry(S=cfg.S, b=cfg.b, c=cfg.c, D=cfg.D, rho=cfg.density(h_m))


def targets(s: Samples, cfg: PlatformConfig) -> dict[str, Arr]:
    """Measured body force ``m f_b`` (3N,) [N] and moments ``I omega_dot + omega x I omega``
    (N,) [N m] per axis (eq. (4), (8))."""
    inertia = np.array(cfg.inertia)
    M = s.omega_dot @ inertia.T + np.cross(s.omega, s.omega @ inertia.T)
    return {"force": (cfg.mass * s.f_b).reshape(-1), "Mx": M[:, 0], "My": M[:, 1], "Mz": M[:, 2]}


def segment_index(t: Arr, seg_s: float) -> tuple[IntArr, Arr]:
    """Per-sample wind segment index and segment edges [s] (segments of about ``seg_s``)."""
    span = float(t[-1] - t[0])
    n_seg = max(1, int(round(span / seg_s))) if seg_s > 0 else 1
    edges = np.linspace(t[0], t[-1], n_seg + 1)
    idx = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, n_seg - 1)
    return np.asarray(idx, dtype=np.intp), np.asarray(edges, dtype=np.float64)


def blocks_for_wind(
    s: Samples, wind: Arr, seg: IntArr, model: PlatformModel, geo: Geometry
) -> dict[str, Arr]:
    """Design matrices with the air data of the segment winds ``wind`` (n_seg, 3)."""
    V_b = np.einsum("nji,nj->ni", s.R_nb, s.v_n - wind[seg])
    return model.design(air_data(V_b, geo.rho), s.omega, s.act, geo)


def _col_scale(A: Arr) -> Arr:
    n = np.linalg.norm(A, axis=0)
    return np.where(n > 0, n, 1.0)


Prior = tuple[Arr, Arr]  #: (mean, 1-sigma) per column; sigma inf = no prior


def weighted_lstsq(A: Arr, y: Arr, w: Arr, prior: Prior | None = None, scale: float = 1.0) -> Arr:
    """Weighted least squares with column equilibration (rank-safe via lstsq).

    Minimises ``sum w (y - A theta)^2 / scale^2 + sum ((theta - mu) / sigma)^2`` (the second
    sum over columns with a finite a-priori ``sigma``)."""
    sw = np.sqrt(w)
    cs = _col_scale(A)
    Aw, yw = (A / cs) * sw[:, None], y * sw
    if prior is not None:
        mu, sig = prior
        k = np.flatnonzero(np.isfinite(sig) & (sig > 0))
        if k.size:
            P = np.zeros((k.size, A.shape[1]))
            P[np.arange(k.size), k] = scale / sig[k] / cs[k]
            Aw, yw = np.vstack([Aw, P]), np.concatenate([yw, scale / sig[k] * mu[k]])
    theta, *_ = np.linalg.lstsq(Aw, yw, rcond=1e-12)
    return np.asarray(theta / cs)


def robust_scale(r: Arr) -> float:
    """1.4826 * median absolute deviation (floored to keep weights finite)."""
    mad = 1.4826 * float(np.median(np.abs(r - np.median(r))))
    return max(mad, 1e-9 * (float(np.std(r)) + 1e-12), 1e-12)


def huber_irls(
    A: Arr, y: Arr, prior: Prior | None = None, iters: int = 15
) -> tuple[Arr, Arr, float]:
    """Huber M-estimate: coefficients, final weights (len(y),), robust residual scale."""
    w = np.ones_like(y)
    theta = weighted_lstsq(A, y, w)
    scale = robust_scale(y - A @ theta)
    theta = weighted_lstsq(A, y, w, prior, scale)
    for _ in range(iters):
        r = (y - A @ theta) / scale
        w = np.minimum(1.0, HUBER_K / np.maximum(np.abs(r), 1e-12))
        new = weighted_lstsq(A, y, w, prior, scale)
        done = np.allclose(new, theta, rtol=1e-9, atol=1e-12)
        theta = new
        scale = robust_scale(y - A @ theta)
        if done:
            break
    return theta, w, scale


def _jackknife(blocks: dict[str, Arr], y: dict[str, Arr], st: _State, n: int, k: int = 8) -> Arr:
    """Delete-one-block jackknife sigma of every coefficient (wind and weights held), over
    ``k`` contiguous time blocks: captures how much the estimate depends on which manoeuvres
    are in the data (model-structure error), which the formal covariance does not."""
    edges = np.linspace(0, n, k + 1).astype(int)
    out = []
    for grp in GROUPS:
        A, yy, w = blocks[grp], y[grp], st.weights[grp]
        per = 3 if grp == "force" else 1
        est = []
        for i in range(k):
            keep = np.ones(n, bool)
            keep[edges[i] : edges[i + 1]] = False
            rows = np.repeat(keep, per)
            est.append(weighted_lstsq(A[rows], yy[rows], w[rows], st.priors[grp], st.scales[grp]))
        e = np.array(est)
        out.append(np.sqrt((k - 1) / k * np.sum((e - e.mean(axis=0)) ** 2, axis=0)))
    return np.concatenate(out)


def _ar1_inflation(r: Arr, stride: int) -> float:
    """Variance inflation (1 + rho) / (1 - rho) for lag-1 autocorrelation rho (per axis)."""
    rhos = []
    for k in range(stride):
        x = r[k::stride] - np.mean(r[k::stride])
        den = float(np.dot(x, x))
        if den > 0 and x.size > 2:
            rhos.append(float(np.dot(x[1:], x[:-1])) / den)
    rho = float(np.clip(np.mean(rhos) if rhos else 0.0, 0.0, 0.98))
    return (1.0 + rho) / (1.0 - rho)


@dataclass
class _State:
    weights: dict[str, Arr]
    scales: dict[str, float]
    priors: dict[str, Prior]


_Ctx = tuple[Samples, IntArr, PlatformModel, Geometry, dict[str, Arr], _State, int]


def _vp_residual(wflat: Arr, ctx: _Ctx) -> Arr:
    """Variable-projection residual: coefficients solved for the trial wind (N, E[, D])."""
    s, seg, model, geo, y, st, nc = ctx
    W = np.zeros((seg.max() + 1, 3))
    W[:, :nc] = wflat.reshape(-1, nc)
    blocks = blocks_for_wind(s, W, seg, model, geo)
    out = []
    for grp in GROUPS:
        A, w = blocks[grp], st.weights[grp]
        theta = weighted_lstsq(A, y[grp], w, st.priors[grp], st.scales[grp])
        out.append(np.sqrt(w) * (y[grp] - A @ theta) / st.scales[grp])
    return np.concatenate(out)


def _refit(
    blocks: dict[str, Arr], y: dict[str, Arr], priors: dict[str, Prior]
) -> tuple[dict[str, Arr], _State]:
    thetas, st = {}, _State({}, {}, priors)
    for grp in GROUPS:
        thetas[grp], st.weights[grp], st.scales[grp] = huber_irls(blocks[grp], y[grp], priors[grp])
    return thetas, st


def make_priors(
    model: PlatformModel, prior: dict[str, tuple[float, float]] | None
) -> dict[str, Prior]:
    """Per-group (mean, sigma) arrays over the fitted columns; no prior -> sigma inf."""
    out: dict[str, Prior] = {}
    for grp in GROUPS:
        cols = model.columns(grp)
        mu = np.array([(prior or {}).get(c, (0.0, np.inf))[0] for c in cols], dtype=float)
        sig = np.array([(prior or {}).get(c, (0.0, np.inf))[1] for c in cols], dtype=float)
        out[grp] = (mu, sig)
    return out


def fit(
    s: Samples,
    cfg: PlatformConfig,
    model: PlatformModel,
    wind_segment_s: float = 120.0,
    wind0: Arr | None = None,
    outer: int = 3,
    vertical_wind: bool = False,
    prior: dict[str, tuple[float, float]] | None = None,
    air: str = "accelerometer",
) -> FitResult:
    """Estimate all coefficients and the segment winds from aligned samples.

    The vertical wind is held at zero unless ``vertical_wind`` (a constant vertical wind
    trades against the angle of attack and is rarely determined).  ``prior`` maps coefficient
    names to a-priori (value, 1-sigma): a Gaussian prior (MAP estimate); columns without one
    are estimated from the data alone.

    ``air`` selects the moment equations' air data: ``segment`` (the segment wind),
    ``accelerometer`` (a gust-resolving wind from the force equation, :mod:`.airdata`) or
    ``reference`` (the log's reference wind: every group refitted with it)."""
    priors = make_priors(model, prior)
    geo = geometry(cfg, s.h_mean)
    y = targets(s, cfg)
    seg, edges = segment_index(s.t, wind_segment_s)
    n_seg = edges.size - 1
    W = np.zeros((n_seg, 3)) if wind0 is None else np.tile(np.asarray(wind0, float), (n_seg, 1))
    thetas, st = _refit(blocks_for_wind(s, W, seg, model, geo), y, priors)
    nc = 3 if vertical_wind else 2
    for _ in range(outer):
        ctx = (s, seg, model, geo, y, st, nc)
        sol = least_squares(_vp_residual, W[:, :nc].ravel(), args=(ctx,), x_scale=1.0)
        W[:, :nc] = sol.x.reshape(-1, nc)
        thetas, st = _refit(blocks_for_wind(s, W, seg, model, geo), y, priors)
    if air == "segment":
        return _finish(s, seg, edges, W, model, geo, y, thetas, st, nc)
    from vdm_estimator.identify.gustfit import fine_air_fit

    return fine_air_fit(s, seg, edges, W, model, geo, y, thetas, st, nc, air)


def _finish(
    s: Samples, seg: IntArr, edges: Arr, W: Arr, model: PlatformModel, geo: Geometry,
    y: dict[str, Arr], thetas: dict[str, Arr], st: _State, nc: int,
    fixed: dict[str, Arr] | None = None,
) -> FitResult:  # fmt: skip
    """Joint covariance of (coefficients, wind) and the per-group statistics.  ``fixed``: design
    blocks of groups fitted with gust-resolving air data (no segment-wind columns)."""
    fixed = fixed or {}
    blocks = {**blocks_for_wind(s, W, seg, model, geo), **fixed}
    n_th = sum(blocks[g].shape[1] for g in GROUPS)
    wcols = [k for k in range(W.size) if k % 3 < nc]
    n_w = len(wcols)
    rows, infl = [], {}
    col = 0
    res0 = {}
    for grp in GROUPS:
        A = blocks[grp]
        r = y[grp] - A @ thetas[grp]
        res0[grp] = r
        infl[grp] = _ar1_inflation(r, 3 if grp == "force" else 1)
        J = np.zeros((A.shape[0], n_th + n_w))
        J[:, col : col + A.shape[1]] = A
        rows.append((grp, J, np.sqrt(st.weights[grp]) / st.scales[grp]))
        col += A.shape[1]
    eps = 1e-3
    for j, k in enumerate(wcols):
        Wp = W.ravel().copy()
        Wp[k] += eps
        bp = blocks_for_wind(s, Wp.reshape(-1, 3), seg, model, geo)
        for grp, J, _ in rows:
            if grp in fixed:
                continue
            J[:, n_th + j] = (bp[grp] @ thetas[grp] - blocks[grp] @ thetas[grp]) / eps
    Jw = np.vstack([J * (sw * np.sqrt(1.0 / infl[g]))[:, None] for g, J, sw in rows])
    col = 0
    for grp in GROUPS:  # a-priori rows
        _, sg = st.priors[grp]
        for jp in np.flatnonzero(np.isfinite(sg) & (sg > 0)).tolist():
            row = np.zeros((1, n_th + n_w))
            row[0, col + jp] = 1.0 / sg[jp]
            Jw = np.vstack([Jw, row])
        col += blocks[grp].shape[1]
    cs = _col_scale(Jw)
    cov = np.linalg.pinv((Jw / cs).T @ (Jw / cs), rcond=1e-14) / np.outer(cs, cs)
    sig = np.sqrt(np.maximum(np.diag(cov), 0.0))
    sig[:n_th] = np.maximum(sig[:n_th], _jackknife(blocks, y, st, s.t.size))
    groups, col = {}, 0
    for grp in GROUPS:
        A, r, n = blocks[grp], res0[grp], blocks[grp].shape[1]
        sst = float(np.sum((y[grp] - np.mean(y[grp])) ** 2))
        groups[grp] = GroupFit(
            group=grp, names=model.columns(grp), values=thetas[grp], sigmas=sig[col : col + n],
            rms=float(np.sqrt(np.mean(r * r))),
            explained=1.0 - float(np.sum(r * r)) / sst if sst > 0 else float("nan"),
            cond=float(np.linalg.cond(A / _col_scale(A))),
            outlier_fraction=float(np.mean(st.weights[grp] < 1.0)), inflation=infl[grp],
        )  # fmt: skip
        col += n
    wsig = np.zeros(W.size)
    wsig[wcols] = sig[n_th:]
    return FitResult(groups, W, wsig.reshape(-1, 3), edges, s.t.size)
