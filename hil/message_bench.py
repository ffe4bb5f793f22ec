"""``hil bench --messaging``: what one message costs between two processes, per way of
receiving it.

A pinger and an echo process exchange 64-byte messages over zenoh on this machine, one at
a time (a round trip is one message each way, as a master's frame and a drive's reply),
for each way a process of the rig could receive:

* ``callback``: zenoh-python's default callback subscriber, which runs the callback on a
  Python thread of its own; the pinger hands each reply to its main thread (a condition
  variable), the echo replies from the callback;
* ``native_callback``: the callback on zenoh's own network thread
  (``Callback(..., indirect=False)``), handed over or replied from there alike;
* ``channel``: a :class:`zenoh.handlers.FifoChannel` read with ``recv()`` by the process's
  own loop thread, which blocks in Rust with the GIL released;
* ``poll``: the same channel read with ``try_recv()`` in a loop that never sleeps;

and for each way over TCP on loopback and over a unix socket (``unixsock-stream``; for
peers on one host only); the rig's way (``channel``) also over TLS with mutual
authentication on loopback (``tls``, with certificates of a throw-away CA), the price
of a secure rig (``--tls``). Figures per variant: round trips per second, each side's CPU per
round trip [µs] (one message received and one sent), and the round trip's p50 and p99
[µs]. Each variant runs ``repeats`` times in rotation with the others, and the medians
are given, because this machine's speed drifts within minutes.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import zenoh

from contract.session import (
    LOOPBACK_ADDRESS,
    TLS_CA_FILE,
    SessionConfig,
    TlsIdentity,
    open_session,
    tcp_endpoint,
)

VARIANTS = ("callback", "native_callback", "channel", "poll")
"""Ways of receiving, as the module docstring describes them."""

TRANSPORTS = ("tcp", "unixsock-stream")
"""Links between the two processes."""

SECURE_VARIANTS = ("channel/tls",)
"""Measured over TLS too (each costs a rotation of its own)."""

PAYLOAD = bytes(64)
"""What each message carries (a frame of six RxPDOs is 80 bytes)."""

PING_KEY = "message_bench/ping"
PONG_KEY = "message_bench/pong"
STOP_PAYLOAD = b"stop"

CONNECT_TIMEOUT_S = 30.0
"""How long the pinger waits for the echo's first answer [s]."""

REPLY_TIMEOUT_S = 5.0
"""How long one round trip may take before the variant is given up [s]."""


class BenchError(RuntimeError):
    """A variant could not be measured (the echo never answered, or stopped answering)."""


def _cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def _callback_handler(variant: str, callback):
    if variant == "native_callback":
        return zenoh.handlers.Callback(callback, indirect=False)
    return callback


def _tls(directory: str | None, identity: str) -> TlsIdentity | None:
    return None if directory is None else TlsIdentity.from_directory(directory, identity)


def echo(endpoint: str, variant: str, tls: str | None = None) -> None:
    """Answer every ping with a pong until the stop message; print the CPU it took."""
    session = open_session(SessionConfig(connect=(endpoint,), tls=_tls(tls, "plant")))
    publisher = session.declare_publisher(PONG_KEY, express=True)
    done = threading.Event()
    started: list[float] = []

    def answer(payload: bytes) -> None:
        if payload == STOP_PAYLOAD:
            done.set()
            return
        if not started:
            started.append(_cpu_s())
        publisher.put(payload)

    try:
        if variant in ("callback", "native_callback"):
            subscriber = session.declare_subscriber(
                PING_KEY,
                _callback_handler(variant, lambda sample: answer(sample.payload.to_bytes())),
            )
            done.wait()
        else:
            subscriber = session.declare_subscriber(PING_KEY, zenoh.handlers.FifoChannel(256))
            while not done.is_set():
                if variant == "channel":
                    sample = subscriber.handler.recv()
                else:
                    sample = subscriber.handler.try_recv()
                    if sample is None:
                        continue
                answer(sample.payload.to_bytes())
        cpu_s = _cpu_s() - (started[0] if started else _cpu_s())
        subscriber.undeclare()
        print(json.dumps({"cpu_s": cpu_s}), flush=True)
    finally:
        session.close()


def _round_trip(variant: str, session: zenoh.Session):
    """The ping publisher, a function that sends one ping and returns when its pong is back
    (False after ``timeout_s``), one that forgets the pongs that came unasked, and the pong
    subscriber (undeclared when dropped: keep it)."""
    publisher = session.declare_publisher(PING_KEY, express=True)
    if variant in ("callback", "native_callback"):
        arrived = threading.Condition()
        pending = [0]

        def on_pong(_sample) -> None:
            with arrived:
                pending[0] += 1
                arrived.notify()

        subscriber = session.declare_subscriber(PONG_KEY, _callback_handler(variant, on_pong))

        def round_trip(timeout_s: float = REPLY_TIMEOUT_S) -> bool:
            with arrived:
                publisher.put(PAYLOAD)
                if not arrived.wait_for(lambda: pending[0] > 0, timeout_s):
                    return False
                pending[0] -= 1
                return True

        def forget() -> None:
            with arrived:
                pending[0] = 0

        return publisher, round_trip, forget, subscriber
    subscriber = session.declare_subscriber(PONG_KEY, zenoh.handlers.FifoChannel(256))
    handler = subscriber.handler

    def forget() -> None:
        while handler.try_recv() is not None:
            pass

    if variant == "channel":

        def round_trip(timeout_s: float = REPLY_TIMEOUT_S) -> bool:
            # recv() has no timeout of its own: an alarm bounds it (see _alarm).
            publisher.put(PAYLOAD)
            handler.recv()
            return True

        return publisher, round_trip, forget, subscriber

    def round_trip(timeout_s: float = REPLY_TIMEOUT_S) -> bool:
        publisher.put(PAYLOAD)
        deadline = time.monotonic() + timeout_s
        while handler.try_recv() is None:
            if time.monotonic() > deadline:
                return False
        return True

    return publisher, round_trip, forget, subscriber


class _Alarm:
    """Bounds a blocking ``recv()`` of the main thread: after ``timeout_s`` SIGALRM raises
    BenchError, which zenoh-python delivers from inside ``recv()`` (it checks for signals
    every 100 ms)."""

    def __init__(self, timeout_s: float, what: str) -> None:
        self.timeout_s = timeout_s
        self.what = what

    def _ring(self, *_args) -> None:
        raise BenchError(f"{self.what}: no answer within {self.timeout_s:g} s")

    def __enter__(self) -> _Alarm:
        self._previous = signal.signal(signal.SIGALRM, self._ring)
        signal.setitimer(signal.ITIMER_REAL, self.timeout_s)
        return self

    def __exit__(self, *_exc) -> None:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, self._previous)


def _wait_for_echo(session: zenoh.Session, child: subprocess.Popen, what: str) -> None:
    """Until the echo answers a ping, seen on a probe subscriber of its own (the variant's
    subscriber sees those pongs too, and forgets them before the measurement)."""
    probe = session.declare_subscriber(PONG_KEY, zenoh.handlers.FifoChannel(256))
    publisher = session.declare_publisher(PING_KEY)
    deadline = time.monotonic() + CONNECT_TIMEOUT_S
    try:
        while probe.handler.try_recv() is None:
            if time.monotonic() > deadline or child.poll() is not None:
                raise BenchError(f"{what}: the echo never answered")
            publisher.put(PAYLOAD)
            time.sleep(0.05)
        time.sleep(0.2)  # the last pings' pongs are in
    finally:
        probe.undeclare()
        publisher.undeclare()


def measure(transport: str, variant: str, seconds: float, directory: Path) -> dict:
    """One variant over one transport: the figures of the module docstring."""
    tls = None
    if transport in ("tcp", "tls"):
        from hil.launcher import free_base_port

        endpoint = tcp_endpoint(LOOPBACK_ADDRESS, free_base_port(count=1), transport)
        if transport == "tls":
            certificates = directory / "message-bench-tls"
            tls = str(certificates)
            if not (certificates / TLS_CA_FILE).exists():
                from hil.certificates import make_certificates

                make_certificates(certificates, days=1)
    else:
        endpoint = f"unixsock-stream/{directory / f'bench-{os.getpid()}-{time.monotonic_ns()}'}"
    session = open_session(SessionConfig(listen=(endpoint,), tls=_tls(tls, "master")))
    command = [sys.executable, "-m", "hil.message_bench", "--echo", endpoint, variant]
    child = subprocess.Popen(
        [*command, *(("--tls", tls) if tls else ())], stdout=subprocess.PIPE, text=True
    )
    try:
        publisher, round_trip, forget, _subscriber = _round_trip(variant, session)
        what = f"{variant} over {transport}"
        _wait_for_echo(session, child, what)
        forget()
        with _Alarm(seconds + 2 * REPLY_TIMEOUT_S, what):
            for _ in range(200):
                round_trip()
            latencies = []
            cpu_start, start = _cpu_s(), time.perf_counter()
            while time.perf_counter() - start < seconds:
                sent = time.perf_counter_ns()
                if not round_trip():
                    raise BenchError(f"{what}: a pong did not come back")
                latencies.append(time.perf_counter_ns() - sent)
            elapsed, cpu = time.perf_counter() - start, _cpu_s() - cpu_start
        publisher.put(STOP_PAYLOAD)
        output, _ = child.communicate(timeout=30)
        echo_cpu = json.loads(output.strip().splitlines()[-1])["cpu_s"]
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
        session.close()
    count = len(latencies)
    latencies.sort()
    return {
        "round_trips_per_s": count / elapsed,
        "sender_cpu_us_per_round_trip": cpu / count * 1e6,
        "echo_cpu_us_per_round_trip": echo_cpu / count * 1e6,
        "round_trip_p50_us": latencies[count // 2] / 1e3,
        "round_trip_p99_us": latencies[min(count - 1, int(count * 0.99))] / 1e3,
    }


def run_message_bench(seconds: float = 3.0, repeats: int = 3, progress=None) -> dict:
    """Every variant over every transport, ``repeats`` times in rotation; the medians."""
    runs: dict[str, list[dict]] = {}
    with tempfile.TemporaryDirectory(prefix="hil-bench-") as directory:
        for _ in range(repeats):
            names = [f"{v}/{t}" for t in TRANSPORTS for v in VARIANTS] + list(SECURE_VARIANTS)
            for name in names:
                variant, transport = name.split("/", 1)
                if progress is not None:
                    progress(name)
                runs.setdefault(name, []).append(
                    measure(transport, variant, seconds, Path(directory))
                )
    figures = {
        name: {key: round(statistics.median(r[key] for r in results), 1) for key in results[0]}
        for name, results in runs.items()
    }
    best = max(figures, key=lambda name: figures[name]["round_trips_per_s"])
    return {"messages": figures, "fastest": best, "repeats": repeats, "seconds": seconds}


def main() -> int:
    parser = argparse.ArgumentParser(prog="python -m hil.message_bench", description=__doc__)
    parser.add_argument("--echo", nargs=2, metavar=("ENDPOINT", "VARIANT"))
    parser.add_argument("--tls", default=None, help="the echo's TLS directory")
    parser.add_argument("--seconds", type=float, default=3.0)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    if args.echo:
        echo(*args.echo, tls=args.tls)
        return 0
    print(json.dumps(run_message_bench(args.seconds, args.repeats), indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
