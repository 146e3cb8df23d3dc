"""One valid sample of every message type (used by the flight-log tests)."""

from __future__ import annotations

import numpy as np

from shared import keys
from shared import messages as m

T0 = 1_400_000_000_000_000_000  # GPS ns, a date in 2024


def samples(t: int = T0) -> list[tuple[str, m.Message]]:
    """(key suffix, message) for every kind in ``MESSAGE_TYPES``."""
    return [
        (keys.IMU, m.ImuSample(t, "imu", (0.1, -0.2, -9.81), (0.01, 0.02, -0.03), 0.01)),
        (keys.GNSS_POS, m.GnssPos(t, "gnss", (0.82, 0.11, 412.5), (1.0, 1.0, 2.5))),
        (keys.GNSS_VEL, m.GnssVel(t, "gnss", (21.0, -3.0, 0.5), (0.1, 0.1, 0.2))),
        (keys.BARO, m.Baro(t, "baro", 410.0, 0.5)),
        (keys.AIRSPEED, m.Airspeed(t, "pitot", 22.5, 0.4)),
        (keys.RPM, m.Rpm(t, "esc", 5400.0, 30.0)),
        (keys.CC_RAW, m.ControlCommandRaw(0, "ap", 123_456_789, (0.6, 0.1, -0.2, 0.0))),
        (keys.CC, m.ControlCommand(t, "ts", (0.6, 0.1, -0.2, 0.0))),
        (keys.TIME_SYNC, m.TimeSync(t, "ap", 123_000_000)),
        (
            keys.REFERENCE_TRUTH,
            m.Reference(
                t,
                "sim",
                (0.82, 0.11, 400.0),
                (20.0, 1.0, 0.0),
                (1.0, 0.0, 0.0, 0.0),
                (0.0, 0.01, 0.0),
                (3.0, -1.0, 0.0),
                (1.0, 0.0, 0.0, 0.0),
            ),
        ),
        (
            keys.NAV_VDM,
            m.NavSolution(
                t,
                "vdm",
                (0.82, 0.11, 400.0),
                (20.0, 1.0, 0.0),
                (1.0, 0.0, 0.0, 0.0),
                (1.0, 1.0, 2.0),
                (0.1, 0.1, 0.1),
                (0.01, 0.01, 0.02),
                (3.0, -1.0, 0.0),
                42,
                "vdm",
            ),
        ),
        (keys.CMD_GNSS_OUTAGE, m.GnssOutageCommand(t, "cli", True, 300.0)),
        (keys.CMD_REDUCE_STATE, m.ReduceStateCommand(t, "cli")),
        ("ack/ingest", m.CommandAck(t, "ingest", keys.CMD_GNSS_OUTAGE, t - 5, "cli", True, "")),
        (
            keys.status_key("vdm").split("/", 2)[2],
            m.Status(t, "vdm", {"fused": 12, "rejected": 0}, {"nis": float("nan"), "x": 1.5}),
        ),
        (keys.key("cov").split("/", 2)[2], m.MatrixMessage(t, "vdm", "P", np.eye(3) * 2.0)),
        (
            keys.NAV_GIINAV_INIT,
            m.VdmInit(
                t,
                "giinav",
                (0.82, 0.11, 400.0),
                (20.0, 1.0, 0.0),
                (1.0, 0.0, 0.0, 0.0),
                (0.0, 0.0, 0.01),
                (0.0, 1e-5, 0.0),
                np.eye(15) * 0.5,
                (3.0, -1.0, 0.0),
                np.eye(3),
                (0.0, 0.01, 0.0),
            ),  # fmt: skip
        ),
    ]
