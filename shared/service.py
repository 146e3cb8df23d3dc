"""Service base shared by every VDMNav Zenoh process.

A :class:`Service` owns, for one process:

- a liveliness token ``vdmnav/<vehicle>/alive/<name>``;
- a :class:`~shared.messages.Status` sample on ``vdmnav/<vehicle>/status/<name>`` once a second
  (counters ``received``, ``rejected``, ``late``, ``dropped`` plus any the service adds; metrics
  ``proc_mean_ms``, ``proc_max_ms`` over the last period) and a queryable on the same key that
  replies with the latest status;
- an inbox: subscriber callbacks only push ``(key, payload)`` into a bounded queue (a busy
  pure-Python thread delays callbacks, so callbacks stay tiny); the main thread drains it;
- publishers that are reliable and block under congestion by default (sensors and commands must
  not be dropped silently);
- systemd notifications (:mod:`shared.sd_notify`, when run under systemd): ``READY=1`` once
  declared, ``WATCHDOG=1`` from the loop (with each status, at least every ``WatchdogSec``/2), so
  a loop that hangs is restarted by systemd.

:func:`main` is the thin process entry: parse shared arguments, install SIGTERM/SIGINT handlers
that set a stop event, open the session (closed in ``finally``), call the service's
``run(config, session)`` and return 0.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import queue
import signal
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any, Self

import zenoh

from shared import keys
from shared.errors import run_guarded
from shared.gpstime import gps_now_ns as gps_now_ns  # re-exported: status and command stamps
from shared.limits import BAD_ACTUATORS, BAD_SIGMA, OUT_OF_RANGE, SampleLimits, check
from shared.messages import Message, MessageError, Status
from shared.sd_notify import Notifier
from shared.stamp_guard import FUTURE, StampGuard

try:  # the fast codec (byte-identical, ~10x faster) when present
    from shared.flightlog_codec import decode, encode
except ImportError:  # pragma: no cover
    from shared.messages import decode, encode
from shared.zenoh_session import (
    ZenohSettings,
    add_zenoh_args,
    load_yaml,
    open_session,
    settings_from_args,
)

log = logging.getLogger(__name__)

STATUS_PERIOD_S = 1.0
INBOX_SIZE = 100_000
MAX_BATCH = 200  # items between two flushes at most (see Service.spin)
GAP = ""  # inbox key of the marker put after dropped samples (no Zenoh key is empty)
_LOG_FIRST_REJECTS = 5
_LOG_EVERY_REJECT = 1000
#: largest payload a service decodes [bytes] (the largest message, a VdmInit, is ~2 KB)
MAX_PAYLOAD_BYTES = 65_536
#: kinds whose stamp moves a service's flight clock (checked by its StampGuard)
STAMPED_KINDS = frozenset({"imu", "gnss_pos", "gnss_vel", "baro", "airspeed", "rpm", "cc"})
#: reasons a payload is rejected (each a status counter; ``rejected`` is their sum)
MALFORMED, WRONG_KIND, OVERSIZE = "malformed", "wrong_kind", "oversize"
REJECT_REASONS = (MALFORMED, WRONG_KIND, OVERSIZE, FUTURE, OUT_OF_RANGE, BAD_SIGMA, BAD_ACTUATORS)


def alive_key(service: str, vehicle: str = keys.DEFAULT_VEHICLE) -> str:
    """Liveliness token key of one service: ``vdmnav/<vehicle>/alive/<service>``."""
    return keys.key(f"alive/{service}", vehicle)


@dataclass
class ServiceConfig:
    """What a service's ``run`` receives: identity, options and the stop event."""

    name: str
    vehicle: str = keys.DEFAULT_VEHICLE
    zenoh: ZenohSettings = field(default_factory=ZenohSettings)
    options: dict[str, Any] = field(default_factory=dict)
    args: argparse.Namespace = field(default_factory=argparse.Namespace)
    stop: threading.Event = field(default_factory=threading.Event)

    def get(self, name: str, default: Any = None) -> Any:
        """An option: the command-line value if given (not None), else the YAML section's value,
        else ``default``."""
        value = getattr(self.args, name, None)
        if value is not None:
            return value
        return self.options.get(name, default)


class Service:
    """Liveliness, status, inbox and publishers of one service process (see module doc)."""

    def __init__(self, session: zenoh.Session, config: ServiceConfig) -> None:
        self.session = session
        self.config = config
        self.name = config.name
        self.vehicle = config.vehicle
        self.stop = config.stop
        self.counters: dict[str, int] = {"received": 0, "rejected": 0, "late": 0, "dropped": 0}
        self.counters.update(dict.fromkeys(REJECT_REASONS, 0))
        #: plausibility limits and the flight-clock guard applied by :meth:`decode`
        self.limits = SampleLimits()
        host = config.get("host_clock_ahead_s")
        self.stamps = StampGuard(
            float(config.get("max_ahead_s", 2.0)),
            int(config.get("jump_confirm", 10)),
            None if host is None else float(host),
            gps_now_ns,
        )
        self.metrics: dict[str, float] = {}
        self._proc_sum = 0.0
        self._proc_n = 0
        self._proc_max = 0.0
        size = int(config.get("inbox_size", INBOX_SIZE))
        if size < 1:
            raise ValueError(f"{self.name}: inbox_size must be >= 1, got {size}")
        self.inbox_size = size
        self._inbox: queue.Queue[tuple[str, bytes]] = queue.Queue(size)
        self._gap = False  # a sample was dropped and no gap marker is queued yet
        self._subs: list[Any] = []
        self._pubs: dict[str, zenoh.Publisher] = {}
        self._status_key = keys.status_key(self.name, self.vehicle)
        self._status_bytes = encode(Status(t_ns=gps_now_ns(), source=self.name))
        self._next_status = time.monotonic()
        self._token = session.liveliness().declare_token(alive_key(self.name, self.vehicle))
        self._status_pub = session.declare_publisher(self._status_key)
        self._queryable = session.declare_queryable(self._status_key, self._on_query)
        #: systemd notifications (``READY=1`` now, ``WATCHDOG=1`` from the loop's status)
        self.notifier = Notifier()
        self._next_watchdog = 0.0
        self._stopped = False
        self.publish_status()
        self.notifier.ready()

    # ---- keys and publishing -------------------------------------------------------------
    def key(self, suffix: str) -> str:
        """Full key of a suffix for this service's vehicle."""
        return keys.key(suffix, self.vehicle)

    def publisher(self, suffix: str, *, block: bool = True) -> zenoh.Publisher:
        """A (cached) reliable publisher; ``block=False`` drops under congestion instead."""
        pub = self._pubs.get(suffix)
        if pub is None:
            cc = zenoh.CongestionControl.BLOCK if block else zenoh.CongestionControl.DROP
            pub = self.session.declare_publisher(
                self.key(suffix), congestion_control=cc, reliability=zenoh.Reliability.RELIABLE
            )
            self._pubs[suffix] = pub
        return pub

    def publish(self, suffix: str, msg: Message) -> bool:
        """Encode and put ``msg`` on ``vdmnav/<vehicle>/<suffix>``. A message the codec refuses
        (non-finite numbers: never sent) is counted ``unpublishable``, logged, and False."""
        try:
            payload = encode(msg)
        except MessageError as exc:
            self.count("unpublishable")
            n = self.counters["unpublishable"]
            if n <= _LOG_FIRST_REJECTS or n % _LOG_EVERY_REJECT == 0:
                log.error("%s: not publishing #%d on %s: %s", self.name, n, suffix, exc)
            return False
        self.publisher(suffix).put(payload)
        return True

    # ---- inbox -----------------------------------------------------------------------------
    def subscribe(self, suffix: str) -> None:
        """Subscribe to ``vdmnav/<vehicle>/<suffix>`` (wildcards allowed) into the inbox.

        A sample that finds the inbox full is dropped and counted. (Blocking the callback
        instead, for end-to-end flow control, deadlocks: measured here, a session whose
        delivery thread waits also blocks its own puts through the router.)"""
        counters = self.counters
        enqueue = self._enqueue

        def on_sample(sample: zenoh.Sample) -> None:
            if len(sample.payload) > MAX_PAYLOAD_BYTES:
                counters[OVERSIZE] += 1  # not copied; folded into ``rejected`` by status()
                return
            enqueue(str(sample.key_expr), sample.payload.to_bytes())

        self._subs.append(self.session.declare_subscriber(self.key(suffix), on_sample))

    def _enqueue(self, key: str, payload: bytes) -> None:
        """Subscriber callbacks: put one sample into the inbox, or count it ``dropped``.

        After a drop, the next sample that fits is preceded by a gap marker (:data:`GAP`): the
        main thread then re-learns its flight clock from that sample (``StampGuard.resync``),
        so the stamps after the lost ones are not mistaken for far-future ones."""
        try:
            if self._gap:
                self._inbox.put_nowait((GAP, b""))
                self._gap = False
            self._inbox.put_nowait((key, payload))
        except queue.Full:
            self.counters["dropped"] += 1
            self._gap = True

    def backlog(self) -> int:
        """Samples waiting in the inbox (0: the service has caught up)."""
        return self._inbox.qsize()

    def subscribe_ordered(self, prefix: str, suffixes: Iterable[str]) -> None:
        """Subscribe to several keys under ``prefix`` through ONE subscriber on
        ``vdmnav/<vehicle>/<prefix>/**`` whose callback keeps only ``suffixes``.

        Use it for streams whose relative order matters: measured here, samples of separate
        subscribers reach the inbox in a varying order (each subscriber's callback runs on its
        own), while one subscriber delivers a publisher's samples in publish order."""
        want = frozenset(suffixes)
        bad = [s for s in want if not s.startswith(prefix + "/")]
        if bad:
            raise ValueError(f"{self.name}: {bad} are not under {prefix!r}")
        counters = self.counters
        enqueue = self._enqueue
        cut = len(self.key(""))

        def on_sample(sample: zenoh.Sample) -> None:
            key = str(sample.key_expr)
            if key[cut:] not in want:
                return
            if len(sample.payload) > MAX_PAYLOAD_BYTES:
                counters[OVERSIZE] += 1
                return
            enqueue(key, sample.payload.to_bytes())

        self._subs.append(self.session.declare_subscriber(self.key(prefix + "/**"), on_sample))

    def decode(
        self,
        payload: bytes,
        where: str,
        cls: type[Message] | None = None,
        *,
        check_values: bool = True,
    ) -> Message | None:
        """Decode a payload; None (counted with its reason, logged rate-limited) if it is
        too large, malformed, of another type than ``cls``, or (``check_values``) beyond the
        plausibility limits (:mod:`shared.limits`) or stamped in the future
        (:mod:`shared.stamp_guard`, the kinds of ``STAMPED_KINDS``)."""
        if len(payload) > MAX_PAYLOAD_BYTES:
            self.counters[OVERSIZE] += 1  # folded into ``rejected`` by status()
            self._log(OVERSIZE, where, f"{len(payload)} bytes > {MAX_PAYLOAD_BYTES}")
            return None
        try:
            msg = decode(payload)
        except MessageError as exc:
            self.reject(MALFORMED, where, str(exc))
            return None
        if cls is not None and not isinstance(msg, cls):
            self.reject(WRONG_KIND, where, f"expected {cls.KIND}, got {msg.KIND}")
            return None
        if check_values:
            bad = check(msg, self.limits)
            if bad is not None:
                self.reject(bad[0], where, bad[1])
                return None
            if msg.KIND in STAMPED_KINDS:
                why = self.stamps.check(msg.t_ns)
                if why is not None:
                    self.reject(FUTURE, where, why)
                    return None
        return msg

    def reject(self, reason: str, where: str, detail: str) -> None:
        """Count a rejected sample under ``reason`` (and ``rejected``) and log it (the first
        five and every 1000th rejection)."""
        self.count(reason)
        self.counters["rejected"] += 1
        self._log(reason, where, detail)

    def _log(self, reason: str, where: str, detail: str) -> None:
        n = self.counters["rejected"] + self.counters[OVERSIZE]
        if n <= _LOG_FIRST_REJECTS or n % _LOG_EVERY_REJECT == 0:
            log.warning(
                "%s: rejected payload #%d on %s (%s): %s", self.name, n, where, reason, detail
            )

    def spin(
        self,
        handler: Callable[[str, bytes], None],
        timeout_s: float = 0.1,
        flush: Callable[[], None] | None = None,
        max_batch: int = MAX_BATCH,
    ) -> int:
        """Handle inbox items for up to ``timeout_s`` (returns on the first idle wait); publish
        status when due. Returns the number of items handled.

        ``flush`` (optional) runs after an item when the inbox is empty, or after ``max_batch``
        items without one: a service that batches (e.g. steps its filter once per burst of
        samples) does its heavy work there. Its time is counted in that item's processing time.
        """
        n = 0
        batch = 0
        deadline = time.monotonic() + timeout_s
        while not self.stop.is_set():
            wait = deadline - time.monotonic()
            try:
                key, payload = (
                    self._inbox.get(timeout=max(wait, 0.0))
                    if wait > 0
                    else (self._inbox.get_nowait())
                )
            except queue.Empty:
                break
            if key == GAP:
                self.stamps.resync()  # samples were lost just before the next one
                continue
            self.counters["received"] += 1
            t0 = time.perf_counter()
            handler(key, payload)
            batch += 1
            if flush is not None and (batch >= max_batch or self._inbox.empty()):
                flush()
                self.metrics["batch_max"] = max(self.metrics.get("batch_max", 0.0), batch)
                batch = 0
            self.record_processing(time.perf_counter() - t0)
            n += 1
            if time.monotonic() >= self._next_status:
                self.publish_status()
        if flush is not None and batch:
            flush()  # stopped mid-batch
        if time.monotonic() >= self._next_status:
            self.publish_status()
        return n

    def run_forever(
        self,
        handler: Callable[[str, bytes], None],
        tick: Callable[[], None] | None = None,
        flush: Callable[[], None] | None = None,
    ) -> None:
        """Spin until the stop event is set, calling ``tick()`` between spins (and ``flush``
        as :meth:`spin` does)."""
        while not self.stop.is_set():
            self.spin(handler, 0.1, flush)
            if tick is not None:
                tick()

    # ---- status ----------------------------------------------------------------------------
    def count(self, name: str, n: int = 1) -> None:
        """Add ``n`` to a counter (created at 0)."""
        self.counters[name] = self.counters.get(name, 0) + n

    def record_processing(self, dt_s: float) -> None:
        """Account one processing duration [s] into the status metrics."""
        self._proc_sum += dt_s
        self._proc_n += 1
        self._proc_max = max(self._proc_max, dt_s)

    def status(self) -> Status:
        """The current status sample (counters and metrics snapshot)."""
        metrics = dict(self.metrics)
        metrics["proc_mean_ms"] = 1e3 * self._proc_sum / self._proc_n if self._proc_n else 0.0
        metrics["proc_max_ms"] = 1e3 * self._proc_max
        metrics["inbox"] = float(self._inbox.qsize())
        counters = dict(self.counters)
        # oversize payloads are counted by the subscriber callbacks too (never copied)
        counters["rejected"] += counters[OVERSIZE]
        counters["clock_jumps"] = self.stamps.jumps
        counters["clock_resyncs"] = self.stamps.resyncs
        return Status(t_ns=gps_now_ns(), source=self.name, counters=counters, metrics=metrics)

    def publish_status(self) -> None:
        """Publish the status now and reset the per-period processing metrics."""
        payload = encode(self.status())
        self._status_bytes = payload
        self._status_pub.put(payload)
        self._proc_sum, self._proc_n, self._proc_max = 0.0, 0, 0.0
        now = time.monotonic()
        self._next_status = now + STATUS_PERIOD_S
        period = self.notifier.watchdog_s
        if period is not None and now >= self._next_watchdog:
            # the loop runs (spin publishes status at least every STATUS_PERIOD_S): keep-alive
            self.notifier.watchdog()
            self._next_watchdog = now + min(period, STATUS_PERIOD_S)

    def _on_query(self, query: zenoh.Query) -> None:
        query.reply(self._status_key, self._status_bytes)

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Publish a last status and undeclare everything (the session stays open)."""
        if self.notifier.enabled and not self._stopped:
            self.notifier.stopping()
            self.notifier.close()
        self._stopped = True
        if self.session.is_closed():
            return
        try:
            self.publish_status()
        finally:
            for sub in self._subs:
                sub.undeclare()
            self._queryable.undeclare()
            self._token.undeclare()


# ---- process entry ---------------------------------------------------------------------------
RunFn = Callable[[ServiceConfig, zenoh.Session], None]


def add_service_args(parser: argparse.ArgumentParser) -> None:
    """Shared arguments of every service: zenoh settings, ``--vehicle``, ``--log-level``."""
    add_zenoh_args(parser)
    parser.add_argument("--vehicle", default=None, help="vehicle id (default uav1)")
    parser.add_argument("--log-level", default="INFO", help="python logging level")
    parser.add_argument(
        "--inbox-size", dest="inbox_size", type=int, help="inbox capacity (default 100000)"
    )


def config_from_args(name: str, args: argparse.Namespace) -> ServiceConfig:
    """Build the :class:`ServiceConfig`: YAML ``--config`` (``vehicle``, ``zenoh`` and a section
    named after the service), then command-line overrides."""
    data = load_yaml(args.config) if getattr(args, "config", None) else {}
    options = data.get(name) or {}
    if not isinstance(options, dict):
        raise ValueError(f"config {args.config}: section {name!r} must be a mapping")
    vehicle = getattr(args, "vehicle", None) or data.get("vehicle") or keys.DEFAULT_VEHICLE
    keys.key("x", vehicle)  # validates the id
    return ServiceConfig(
        name=name, vehicle=vehicle, zenoh=settings_from_args(args), options=options, args=args
    )


def install_signal_handlers(stop: threading.Event) -> None:
    """SIGTERM and SIGINT set ``stop`` (the main loop then returns and the session closes)."""

    def handler(signum: int, _frame: Any) -> None:
        log.info("signal %d: stopping", signum)
        stop.set()

    signal.signal(signal.SIGTERM, handler)
    signal.signal(signal.SIGINT, handler)


def main(name: str, args: argparse.Namespace, run: RunFn) -> int:
    """Run one service process to completion; returns the exit code (0 on a clean stop, 1
    with one line on stderr for a bad argument, configuration or file: ``shared.errors``)."""

    def go() -> int:
        logging.basicConfig(
            level=str(getattr(args, "log_level", "INFO")).upper(),
            format=f"%(asctime)s {name} %(levelname)s %(message)s",
        )
        config = config_from_args(name, args)
        install_signal_handlers(config.stop)
        with open_session(config.zenoh) as session:
            run(config, session)
        return 0

    return run_guarded(name, go)


def add_service_parser(
    subparsers: Any,
    command: str,
    help_text: str,
    build: Callable[[argparse.ArgumentParser], None],
    entry: Callable[[argparse.Namespace], int],
) -> None:
    """Register ``vdmnav <command>`` for a service: shared arguments, ``build``'s, ``entry``."""
    p = subparsers.add_parser(command, help=help_text)
    add_service_args(p)
    build(p)
    p.set_defaults(func=entry)


def main_of(name: str, module: str, args: argparse.Namespace) -> int:
    """:func:`main` with the ``run`` of ``module`` (imported only now: the service's heavy
    dependencies stay out of ``vdmnav --help``)."""
    return main(name, args, importlib.import_module(module).run)


def standalone(name: str, build: Callable[[argparse.ArgumentParser], None], run: RunFn) -> int:
    """``python -m services.<name>``: a parser with shared args plus ``build``'s, then
    :func:`main`."""
    parser = argparse.ArgumentParser(prog=f"python -m services.{name}")
    add_service_args(parser)
    build(parser)
    return main(name, parser.parse_args(), run)
