"""Second stage of :func:`vdm_estimator.identify.solver.fit`: the moment equations refitted
with gust-resolving air data (:mod:`.airdata`) or the log's reference wind.

In turbulence the force slopes are not determined by the flight (errors in variables); when
the config has a prior for them they are held at it, with the same axis's nuisance rate /
control terms at zero, for the inversion of the force equation only (the reported force fit
is the segment-wind one, its slopes flagged).  Each moment equation keeps whichever air data
explain it better (robust residual scale): the segment wind in calm air, the accelerometer's
in turbulence.
"""

from __future__ import annotations

import numpy as np

from vdm_estimator.identify.airdata import MIN_RELIABILITY, fine_wind, reliability
from vdm_estimator.identify.preprocess import IdentificationError, Samples
from vdm_estimator.identify.regressors import GROUPS, Geometry, PlatformModel, air_data
from vdm_estimator.identify.solver import (
    Arr,
    FitResult,
    IntArr,
    Prior,
    _finish,
    _State,
    blocks_for_wind,
    huber_irls,
)

#: Force slopes per angle (their estimates are errors-in-variables attenuated in turbulence).
SLOPES: dict[str, tuple[str, ...]] = {"alpha": ("C_Fz_alpha",), "beta": ("C_Fy1", "C_Fy_beta")}
#: Relative 1-sigma floor of coefficients fitted with accelerometer air data: the remaining
#: angle errors (~0.004 rad alpha, ~0.006 rad beta in simulated light turbulence) attenuate
#: the rate derivatives by 0-14 % consistently over the flight, which neither the formal sigma
#: nor the block jackknife sees.
AIR_DATA_REL_SIGMA = 0.05


def _explained(y: Arr, r: Arr) -> float:
    """Explained variance ``1 - SSR / SST`` (nan without variance)."""
    sst = float(np.sum((y - np.mean(y)) ** 2))
    return 1.0 - float(np.sum(r * r)) / sst if sst > 0 else float("nan")


def _held_slopes(
    model: PlatformModel, priors: dict[str, Prior], rel: dict[str, float]
) -> list[int]:
    """Force columns to hold when an angle's inertial estimate is mostly gust: its slopes (at
    their a-priori value; only when the config has one) and the same body axis's nuisance
    rate / control terms (at zero: estimated with gust-corrupted angles they absorb the gust
    response and would bias the accelerometer angle, hence the moment rate derivatives)."""
    cols = model.columns("force")
    _, sig = priors["force"]
    out: list[int] = []
    for angle, names in SLOPES.items():
        if rel[angle] >= MIN_RELIABILITY:
            continue
        slopes = [cols.index(n) for n in names if n in cols]
        if not any(np.isfinite(sig[k]) for k in slopes):
            continue
        axis = "nuis:Fz:" if angle == "alpha" else "nuis:Fy:"
        out += [k for k in slopes if np.isfinite(sig[k])]
        out += [k for k, n in enumerate(cols) if n.startswith(axis) and not n.endswith(":one")]
    return out


def fine_air_fit(
    s: Samples, seg: IntArr, edges: Arr, W: Arr, model: PlatformModel, geo: Geometry,
    y: dict[str, Arr], thetas: dict[str, Arr], st: _State, nc: int, air: str,
) -> FitResult:  # fmt: skip
    """Refit with gust-resolving air data (the moments; with a reference wind, all groups)."""
    rel, held = None, []
    turbulent: tuple[str, ...] = ()
    if air == "reference":
        if s.wind_ref is None:
            raise IdentificationError(
                "--air-data reference: the flight has no reference wind "
                "(simulator logs only, with --nav-source reference)"
            )
        wind = s.wind_ref
    elif air == "accelerometer":
        F_b = y["force"].reshape(-1, 3)
        wind, src = fine_wind(s, W[seg], model, geo, thetas["force"], F_b)
        rel = reliability(s, W[seg], wind, seg, geo)
        turbulent = tuple(a for a in SLOPES if rel[a] < MIN_RELIABILITY)
        held = _held_slopes(model, st.priors, rel)
        if held:  # refit the force equation with those columns held (moved to the target)
            mu, _ = st.priors["force"]
            mu = np.where(np.isfinite(mu), mu, 0.0)
            A = blocks_for_wind(s, W, seg, model, geo)["force"]
            free = np.setdiff1d(np.arange(A.shape[1]), held)
            pm, ps = st.priors["force"]
            yh = y["force"] - A[:, held] @ mu[held]
            th, _, _ = huber_irls(A[:, free], yh, (pm[free], ps[free]))
            theta_inv = mu.copy()  # for the inversion only: the report keeps the force fit
            theta_inv[free] = th
            wind, src = fine_wind(s, W[seg], model, geo, theta_inv, F_b)
            rel = reliability(s, W[seg], wind, seg, geo)
        air = f"accelerometer (airspeed: {src})"
    else:
        raise IdentificationError(f"unknown air-data source {air!r}")
    blocks = model.design(
        air_data(np.einsum("nji,nj->ni", s.R_nb, s.v_n - wind), geo.rho), s.omega, s.act, geo
    )
    seg_blocks = blocks_for_wind(s, W, seg, model, geo)
    seg_ev = {g: _explained(y[g], y[g] - seg_blocks[g] @ thetas[g]) for g in GROUPS}
    fixed, used = {}, {}
    for grp in GROUPS if air == "reference" else GROUPS[1:]:
        th, w, sc = huber_irls(blocks[grp], y[grp], st.priors[grp])
        # Keep the segment-wind fit when it explains the equation better (calm air, or an
        # accelerometer air data worse than the inertial one): the regressors' errors show
        # up as residual.
        if air == "reference" or sc < st.scales[grp]:
            thetas[grp], st.weights[grp], st.scales[grp] = th, w, sc
            fixed[grp], used[grp] = blocks[grp], air
        else:
            used[grp] = "segment wind"
    res = _finish(s, seg, edges, W, model, geo, y, thetas, st, nc, fixed)
    if air != "reference":
        for grp in fixed:  # air-data error floor (see AIR_DATA_REL_SIGMA)
            g = res.groups[grp]
            g.sigmas = np.maximum(g.sigmas, AIR_DATA_REL_SIGMA * np.abs(g.values))
    res.air_data, res.reliability = ", ".join(f"{g} {a}" for g, a in used.items()), rel
    res.slope_from_prior = tuple(model.columns("force")[k] for k in held)
    res.turbulent_angles, res.segment_explained = turbulent, seg_ev
    return res
