"""Rerun output of the GCS bridge: a saved ``.rrd`` and/or a served viewer, with a blueprint.

Entities (timeline ``flight_time``, seconds since the first reference sample)::

    world                      view coordinates (NED: FRD-like right-handed z down; ENU: z up)
    world/<source>             Points3D, one per solution (the blueprint shows all up to the cursor)
    error/<source>/horizontal  Scalars [m], horizontal error against the reference
    error/<source>/sigma_h     Scalars [m], the solution's horizontal 1-sigma
    status/outage              Scalars: 1 from an outage command's start, 0 from its end (a
                               stop command, or the end of a timed outage)
    status/vdm/coasting        Scalars: the VDM's coasting flag, at each change

Sources: ``reference``, ``gnss``, ``giinav``, ``vdm``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import numpy.typing as npt
import rerun as rr
import rerun.blueprint as rrb

COLORS = {
    "reference": (200, 200, 200),
    "gnss": (255, 200, 0),
    "giinav": (80, 160, 255),
    "vdm": (255, 60, 60),
}
TIMELINE = "flight_time"


def blueprint() -> rrb.Blueprint:
    """3D trajectories on the left, horizontal-error plots (paper Fig. 5-6 style) on the right."""
    trail = rr.VisibleTimeRange(
        TIMELINE,
        start=rr.TimeRangeBoundary.infinite(),
        end=rr.TimeRangeBoundary.cursor_relative(seconds=0.0),
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(name="Trajectories", origin="/world", time_ranges=[trail]),
            rrb.Vertical(
                rrb.TimeSeriesView(
                    name="Horizontal error [m]", origin="/error", contents="/error/*/horizontal"
                ),
                rrb.TimeSeriesView(name="Horizontal 1-sigma [m]", contents="/error/*/sigma_h"),
                rrb.TimeSeriesView(name="GNSS outage / VDM coasting", origin="/status"),
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


class RerunLog:
    """One recording stream with a file sink and/or a gRPC server sink."""

    def __init__(
        self,
        rrd: str | Path | None,
        serve_port: int | None = None,
        frame: str = "ned",
        recording_id: str | None = None,
    ) -> None:
        if rrd is None and serve_port is None:
            raise ValueError("gcs_bridge: give an .rrd path and/or a serve port")
        self.rec = rr.RecordingStream("vdmnav", recording_id=recording_id)
        sinks: list[rr.FileSink | rr.GrpcServerSink] = []
        if rrd is not None:
            sinks.append(rr.FileSink(str(rrd)))
        self.server: rr.GrpcServerSink | None = None
        if serve_port is not None:
            self.server = rr.GrpcServerSink("127.0.0.1", serve_port)
            sinks.append(self.server)
        self.rec.set_sinks(*sinks, default_blueprint=blueprint())
        coords = (
            rr.ViewCoordinates.RIGHT_HAND_Z_DOWN
            if frame == "ned"
            else (rr.ViewCoordinates.RIGHT_HAND_Z_UP)
        )
        self.rec.log("world", coords, static=True)
        for src, color in COLORS.items():
            self.rec.log(
                f"error/{src}/horizontal", rr.SeriesLines(colors=[color], names=[src]), static=True
            )

    @property
    def uri(self) -> str | None:
        """URI a viewer connects to (``rerun <uri>``) when serving."""
        return self.server.uri if self.server is not None else None

    def _time(self, t_s: float) -> None:
        self.rec.set_time(TIMELINE, duration=t_s)

    def position(self, source: str, t_s: float, p: npt.NDArray[np.float64]) -> None:
        """One trajectory point [m] in the display frame."""
        self._time(t_s)
        self.rec.log(
            f"world/{source}",
            rr.Points3D([p], colors=[COLORS.get(source, (255, 255, 255))], radii=[0.8]),
        )

    def scalar(self, path: str, t_s: float, value: float) -> None:
        """One time-series value."""
        self._time(t_s)
        self.rec.log(path, rr.Scalars([value]))

    def close(self) -> None:
        """Flush and disconnect the sinks (completes the ``.rrd``)."""
        self.rec.flush()
        self.rec.disconnect()
