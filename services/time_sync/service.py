"""Time-sync service: autopilot -> GPS clock model, control commands re-tagged in GPS time.

Subscribes ``time/sync`` (:class:`TimeSync` clock pairs) and ``autopilot/cc/raw``
(:class:`ControlCommandRaw`); publishes ``autopilot/cc`` (:class:`ControlCommand`, GPS time) and
``time/model``: a :class:`Status` whose counters hold ``t_ap_ref_ns``, ``t_gps_ref_ns``, ``n``,
``rejected``, ``resets`` and whose metrics hold ``offset_s``, ``scale_ppm``, ``residual_s``,
``sigma_offset_s``, ``sigma_scale_ppm`` (see :mod:`services.time_sync.rls` for the model).
Commands that arrive before the model is valid are held (up to ``hold`` of them) and then
re-tagged; overflow counts as ``dropped``.
"""

from __future__ import annotations

import logging
from collections import deque

import zenoh

from services.time_sync.rls import ClockModel
from shared import keys
from shared.messages import ControlCommand, ControlCommandRaw, Status, TimeSync
from shared.service import WRONG_KIND, Service, ServiceConfig

log = logging.getLogger(__name__)


class TimeSyncService(Service):
    """Clock model plus command re-tagging (see module doc)."""

    def __init__(self, session: zenoh.Session, config: ServiceConfig) -> None:
        super().__init__(session, config)
        self.model = ClockModel(
            sigma_s=float(config.get("sigma_s", 1e-3)),
            forget=float(config.get("forget", 0.9995)),
            gate_sigma=float(config.get("gate_sigma", 5.0)),
        )
        self.held: deque[ControlCommandRaw] = deque()
        self.hold = int(config.get("hold", 500))
        self.last_cc_ap_ns = -1
        self.counters.update(published=0, pairs=0, outliers=0)
        self.subscribe(keys.TIME_SYNC)
        self.subscribe(keys.CC_RAW)

    def handle(self, key: str, payload: bytes) -> None:
        """Inbox handler for clock pairs and raw commands."""
        msg = self.decode(payload, key)
        if isinstance(msg, TimeSync):
            self.on_pair(msg)
        elif isinstance(msg, ControlCommandRaw):
            self.on_cc(msg)
        elif msg is not None:
            self.reject(WRONG_KIND, key, f"unexpected {msg.KIND}")

    def on_pair(self, msg: TimeSync) -> None:
        """Update the model and publish it; release held commands once valid."""
        self.counters["pairs"] += 1
        if not self.model.update(msg.t_ap_ns, msg.t_ns):
            self.counters["outliers"] += 1
        self.publish(keys.TIME_MODEL, self.model_status(msg.t_ns))
        while self.model.valid and self.held:
            self.retag(self.held.popleft())

    def on_cc(self, msg: ControlCommandRaw) -> None:
        """Re-tag now or hold until the model is valid."""
        if msg.t_ap_ns < self.last_cc_ap_ns:
            self.count("late")
        self.last_cc_ap_ns = max(self.last_cc_ap_ns, msg.t_ap_ns)
        if self.model.valid:
            self.retag(msg)
            return
        if len(self.held) >= self.hold:
            self.held.popleft()
            self.count("dropped")
        self.held.append(msg)

    def retag(self, msg: ControlCommandRaw) -> None:
        """Publish one command in GPS time."""
        t = self.model.to_gps_ns(msg.t_ap_ns)
        self.publish(keys.CC, ControlCommand(t_ns=t, source=msg.source, u=msg.u))
        self.counters["published"] += 1

    def status(self) -> Status:
        """Status with the clock model's gate rejections and resets folded in."""
        model = getattr(self, "model", None)  # status is first published by the base constructor
        if model is not None:
            self.counters["model_rejected"] = int(model.rejected)
            self.counters["model_resets"] = int(model.resets)
        return super().status()

    def model_status(self, t_ns: int) -> Status:
        """The clock model as a :class:`Status` sample (layout in the module doc)."""
        m = self.model
        s_off, s_scale = m.sigma()
        return Status(
            t_ns=t_ns,
            source=self.name,
            counters={
                "t_ap_ref_ns": m.t_ap_ref,
                "t_gps_ref_ns": m.t_gps_ref,
                "n": m.n,
                "rejected": m.rejected,
                "resets": m.resets,
            },
            metrics={
                "offset_s": m.offset_s,
                "scale_ppm": m.scale_ppm,
                "residual_s": m.last_residual_s,
                "sigma_offset_s": s_off,
                "sigma_scale_ppm": s_scale,
            },
        )


def run(config: ServiceConfig, session: zenoh.Session) -> None:
    """Run until the stop event."""
    with TimeSyncService(session, config) as svc:
        svc.run_forever(svc.handle)
