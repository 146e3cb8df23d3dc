"""Rerun output of the GCS bridge: a saved ``.rrd`` and/or a served viewer, with a blueprint.

Time base: every entity is logged on the timeline ``gps_time``, a rerun *duration* timeline
whose value is the sample's own stamp ``t_ns`` (GPS time, integer ns: ``docs/conventions.md``)
exactly, as ``np.timedelta64(t_ns, "ns")``. It is the flight's clock, not the bridge's, so every
bridge (two at once, one started late, one restarted) puts the same sample, outage start and
end at the same time. (A duration, not a rerun timestamp: rerun reads a timestamp as UTC since
1970, which GPS time is not; the flight logs count it from 1980-01-06.) Read back from an
``.rrd``, the ``gps_time`` column is Arrow ``duration[ns]``: cast it to int64 for the stamp.

Entities::

    world                      view coordinates (NED: FRD-like right-handed z down; ENU: z up)
    world/<source>             Points3D, one per solution (the blueprint shows all up to the cursor)
    error/<source>/horizontal  Scalars [m], horizontal error against the reference
    error/<source>/sigma_h     Scalars [m], the solution's horizontal 1-sigma
    status/outage              Scalars: 1 from an outage command's start, 0 from its end (a
                               stop command, or the end of a timed outage)
    status/vdm/coasting        Scalars: the VDM's coasting flag, at each change

Sources: ``reference``, ``gnss``, ``giinav``, ``vdm``. Serving: see
:mod:`services.gcs_bridge.serve_address`.

Memory: the ``.rrd`` is written without rerun's footer (``FileSink(write_footer=False)``). The
footer is a manifest of every chunk, kept in memory until the file is closed: with the batcher
flushing every 200 ms that grew the bridge by ~1.7-2 MB per minute of wall time, whatever the
replay speed (``python -m services.bench soak``, ``docs/services.md``). Without it the file is
a valid RRD read by the viewer and ``RrdReader`` as before, only random access is slower;
``rerun rrd optimize`` adds the footer afterwards. ``footer=True`` keeps the old behaviour.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import numpy.typing as npt
import rerun as rr
import rerun.blueprint as rrb

from services.gcs_bridge.serve_address import ServeAddress

COLORS = {
    "reference": (200, 200, 200),
    "gnss": (255, 200, 0),
    "giinav": (80, 160, 255),
    "vdm": (255, 60, 60),
}
#: rerun's live-view server sink: ``RelayServerSink`` (rerun 0.47 renamed ``GrpcServerSink``, a
#: deprecated alias since, to be removed); the old name on an older SDK
SERVER_SINK = rr.RelayServerSink if hasattr(rr, "RelayServerSink") else rr.GrpcServerSink
TIMELINE = "gps_time"  # duration timeline: the samples' GPS stamp [ns] (module docstring)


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
    """One recording stream with a file sink and/or a gRPC server sink listening on ``serve``
    (exactly that address: :mod:`services.gcs_bridge.serve_address`)."""

    def __init__(
        self,
        rrd: str | Path | None,
        serve: ServeAddress | None = None,
        frame: str = "ned",
        recording_id: str | None = None,
        footer: bool = False,
    ) -> None:
        if rrd is None and serve is None:
            raise ValueError("gcs_bridge: give an .rrd path and/or an address to serve on")
        self.rec = rr.RecordingStream("vdmnav", recording_id=recording_id)
        sinks: list[rr.FileSink | rr.RelayServerSink] = []
        if rrd is not None:
            sinks.append(rr.FileSink(str(rrd), write_footer=footer))  # module doc: memory
        self.serve = serve
        self.server = SERVER_SINK(serve.host, serve.port) if serve is not None else None
        if self.server is not None:
            sinks.append(self.server)
        try:  # the sinks open here: the file is created, the server listens
            self.rec.set_sinks(*sinks, default_blueprint=blueprint())
        except RuntimeError as exc:  # e.g. "Failed to listen: Address already in use ..."
            what = [f"recording {rrd}"] * (rrd is not None) + [f"serving on {serve}"] * bool(serve)
            raise OSError(f"rerun ({', '.join(what)}): {exc}") from exc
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
        """URL a viewer connects to (``rerun --connect URL``) when serving. (Not the SDK's
        ``RelayServerSink.uri``: that one names ``0.0.0.0`` and leaves IPv6 unbracketed.)"""
        return self.serve.url if self.serve is not None else None

    def _time(self, t_ns: int) -> None:
        self.rec.set_time(TIMELINE, duration=np.timedelta64(int(t_ns), "ns"))

    def position(self, source: str, t_ns: int, p: npt.NDArray[np.float64]) -> None:
        """One trajectory point [m] in the display frame at GPS time ``t_ns``."""
        self._time(t_ns)
        self.rec.log(
            f"world/{source}",
            rr.Points3D([p], colors=[COLORS.get(source, (255, 255, 255))], radii=[0.8]),
        )

    def scalar(self, path: str, t_ns: int, value: float) -> None:
        """One time-series value at GPS time ``t_ns``."""
        self._time(t_ns)
        self.rec.log(path, rr.Scalars([value]))

    def close(self) -> None:
        """Flush and disconnect the sinks (completes the ``.rrd``)."""
        self.rec.flush()
        self.rec.disconnect()
