"""ConcordeS-class delta wing (VDMNav Appendix A, eq. (21)-(26)): two elevons, propeller."""

from __future__ import annotations

from vdm_estimator.platforms.base import VdmPlatform


class ConcordeS(VdmPlatform):
    """Delta-wing platform over ``generated.concordes_full`` (40) / ``concordes_reduced`` (26)."""

    name = "concordes"
