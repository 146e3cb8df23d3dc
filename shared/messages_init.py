"""Helpers for the VDM initial-state message :class:`shared.messages.VdmInit`."""

from __future__ import annotations

import numpy as np

from shared import keys
from shared.messages import Matrix, VdmInit

INIT_SUFFIX = keys.NAV_GIINAV_INIT

__all__ = ["INIT_SUFFIX", "VdmInit", "empty_matrix"]


def empty_matrix() -> Matrix:
    """A 0x0 float64 matrix (an absent optional matrix)."""
    return np.zeros((0, 0), dtype=np.float64)
