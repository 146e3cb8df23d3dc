"""What the ground station is told about the estimator's state (no I/O).

- :func:`estimator_flags`: ESTIMATOR_STATUS ``flags`` (``ESTIMATOR_STATUS_FLAGS``) from the
  solution's health bits (:data:`vdm_estimator.core.health.FLAGS`) and its coasting flag:

  ================================  =========================================================
  solution                          ESTIMATOR_STATUS flags
  ================================  =========================================================
  healthy                           ATTITUDE, VELOCITY_HORIZ/VERT, POS_HORIZ_REL/ABS,
                                    POS_VERT_ABS, PRED_POS_HORIZ_REL/ABS
  ``numeric`` or ``runaway``        none (the solution is unusable)
  ``position_bound``                the horizontal position flags cleared
  any other reset-counting bit      PRED_POS_HORIZ_REL/ABS cleared (a reset is coming)
  ``imu_innovation``                also ACCEL_ERROR (the IMU disagrees with the model)
  advisory bits only                as healthy (reported by STATUSTEXT)
  coasting                          GPS_GLITCH (no GNSS accepted); the position flags stay:
                                    the dead-reckoned position is the product, its accuracy
                                    is ``pos_horiz_accuracy``
  ================================  =========================================================

- :class:`Announcer`: STATUSTEXT lines on changes of coasting, health bits, health resets and
  filter mode, at most one per ``min_period_s``. A change pending while rate-limited is
  replaced by the newer state of the same topic, and dropped when the state returns to what
  was last announced, so a flapping flag never floods the link.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from pymavlink.dialects.v20 import common as mav

from shared.messages import NavSolution
from vdm_estimator.core import health as hm

VALID = (
    mav.ESTIMATOR_ATTITUDE | mav.ESTIMATOR_VELOCITY_HORIZ | mav.ESTIMATOR_VELOCITY_VERT
    | mav.ESTIMATOR_POS_HORIZ_REL | mav.ESTIMATOR_POS_HORIZ_ABS | mav.ESTIMATOR_POS_VERT_ABS
    | mav.ESTIMATOR_PRED_POS_HORIZ_REL | mav.ESTIMATOR_PRED_POS_HORIZ_ABS
)  # fmt: skip
HORIZ_POS = (
    mav.ESTIMATOR_POS_HORIZ_REL | mav.ESTIMATOR_POS_HORIZ_ABS
    | mav.ESTIMATOR_PRED_POS_HORIZ_REL | mav.ESTIMATOR_PRED_POS_HORIZ_ABS
)  # fmt: skip
PRED_POS = mav.ESTIMATOR_PRED_POS_HORIZ_REL | mav.ESTIMATOR_PRED_POS_HORIZ_ABS
STATUSTEXT_MAX = 50  # bytes of one STATUSTEXT


def estimator_flags(health: int, coasting: bool) -> int:
    """ESTIMATOR_STATUS ``flags`` of a solution (table in the module doc)."""
    if health & (hm.NUMERIC | hm.RUNAWAY):
        return 0
    flags = VALID
    if health & hm.POSITION_BOUND:
        flags &= ~HORIZ_POS
    if health & hm.RESET_FLAGS:
        flags &= ~PRED_POS
    if health & hm.IMU_INNOVATION:
        flags |= mav.ESTIMATOR_ACCEL_ERROR
    if coasting:
        flags |= mav.ESTIMATOR_GPS_GLITCH
    return flags


def _health_text(flags: int) -> tuple[int, str]:
    if flags == 0:
        return mav.MAV_SEVERITY_INFO, "VDM healthy"
    sev = mav.MAV_SEVERITY_WARNING if flags & hm.RESET_FLAGS else mav.MAV_SEVERITY_NOTICE
    return sev, "VDM unhealthy: " + ",".join(hm.flag_names(flags))


@dataclass
class Announcer:
    """Rate-limited STATUSTEXT lines on estimator changes (see the module doc)."""

    min_period_s: float = 1.0
    #: the state last announced per topic; the start values are the quiet ones (a first
    #: solution that is coasting or unhealthy is announced, the first mode always)
    shown: dict[str, Any] = field(
        default_factory=lambda: {"mode": None, "coasting": False, "health": 0, "resets": 0}
    )
    pending: dict[str, tuple[Any, int, str]] = field(default_factory=dict)
    next_s: float = float("-inf")

    def observe(self, sol: NavSolution) -> None:
        """Queue the changes ``sol`` shows against what was announced."""
        self._set("mode", sol.mode, mav.MAV_SEVERITY_NOTICE,
                  f"VDM mode {sol.mode} ({sol.n_state} states)")  # fmt: skip
        if sol.coasting:
            self._set("coasting", True, mav.MAV_SEVERITY_WARNING, "VDM coasting: no GNSS")
        else:
            self._set("coasting", False, mav.MAV_SEVERITY_INFO, "VDM GNSS back: coasting ended")
        self._set("health", sol.health, *_health_text(sol.health))
        self._set("resets", sol.health_resets, mav.MAV_SEVERITY_WARNING,
                  f"VDM health reset #{sol.health_resets}")  # fmt: skip

    def _set(self, topic: str, state: Any, severity: int, text: str) -> None:
        if state == self.shown[topic]:
            self.pending.pop(topic, None)
        else:
            self.pending[topic] = (state, severity, text)

    def due(self, now_s: float) -> tuple[int, bytes] | None:
        """The next line to send now (severity, text of at most 50 bytes), or None."""
        if not self.pending or now_s < self.next_s:
            return None
        topic = next(iter(self.pending))
        state, severity, text = self.pending.pop(topic)
        self.shown[topic] = state
        self.next_s = now_s + self.min_period_s
        return severity, text.encode()[:STATUSTEXT_MAX]
