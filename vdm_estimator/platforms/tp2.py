"""TP2-class conventional fixed wing (VDMNav eq. (7)-(15)): aileron, elevator, rudder, propeller."""

from __future__ import annotations

from vdm_estimator.platforms.base import VdmPlatform


class Tp2(VdmPlatform):
    """Conventional platform over ``generated.tp2_full`` (47 states) / ``tp2_reduced`` (26)."""

    name = "tp2"
