"""GiiNav: conventional INS/GNSS navigation, in-air alignment and the comparison baselines.

Public API: :class:`GiiNav`, :class:`GiiNavSolution`, :class:`VdmInitialState`,
:class:`GiiNavConfig`, :class:`ImuNoise`. Frames/units follow ``docs/conventions.md``.
"""

from vdm_estimator.giinav.config import GiiNavConfig, ImuNoise
from vdm_estimator.giinav.navigator import GiiNav, GiiNavSolution, VdmInitialState

__all__ = ["GiiNav", "GiiNavConfig", "GiiNavSolution", "ImuNoise", "VdmInitialState"]
