"""Full -> reduced state (VDMNav Sec. IV-D): coefficients leave the state, frozen into ``p``.

The reduced platform is the same airframe over its ``<name>_reduced`` generated module, with the
coefficient values of the full state's current estimate written into its parameter vector. The
state and covariance are projected block by block (by name), so the estimate does not jump: every
kept element and every kept (cross-)covariance is copied unchanged.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from vdm_estimator.core.history import IndexProjection
from vdm_estimator.core.manager import Converter
from vdm_estimator.core.model import Arr
from vdm_estimator.layout import Layout, Model, load_model
from vdm_estimator.platforms.base import VdmPlatform


def block_indices(
    src: dict[str, tuple[int, int]], dst: dict[str, tuple[int, int]]
) -> npt.NDArray[np.int64]:
    """Indices into ``src`` of every element of ``dst``'s blocks, in ``dst`` order."""
    missing = [b for b in dst if b not in src]
    if missing:
        raise ValueError(f"reduction: blocks {missing} of the target layout are not in the source")
    idx: list[int] = []
    for b, (_, size) in dst.items():
        s0, s_size = src[b]
        if s_size != size:
            raise ValueError(f"reduction: block {b!r} has size {s_size} -> {size}")
        idx.extend(range(s0, s0 + size))
    return np.array(idx, dtype=np.int64)


def projection(full: Layout, reduced: Layout) -> Converter:
    """Converter ``(x, P) -> (x_red, P_red)`` selecting the reduced layout's blocks."""
    ix = block_indices(dict(full.state_blocks), dict(reduced.state_blocks))
    idx = block_indices(dict(full.error_blocks), dict(reduced.error_blocks))
    return IndexProjection(ix, idx)


def reduce_platform(
    full: VdmPlatform, x: Arr, model: Model | None = None
) -> tuple[VdmPlatform, Converter]:
    """Reduced platform with coefficients frozen at their estimates in ``x``, and the converter.

    ``model`` is the preloaded reduced generated model (loaded here when None).
    """
    if full.reduced:
        raise ValueError(f"reduce_platform: platform {full.name} is already reduced")
    model = model or load_model(full.name, "reduced")
    red = type(full)(model, full.cfg, overrides=full.coefficient_estimates(x))
    return red, projection(full.layout, red.layout)
