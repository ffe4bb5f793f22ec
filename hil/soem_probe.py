"""A SOEM master's process data loop through pysoem, timed: ``hil bench``'s probe.

Usage (in the master's namespace): python -m hil.soem_probe INTERFACE CYCLE_NS SECONDS

Configures the slaves as any pysoem application does (``config_init``, ``config_map``,
``config_dc``, SYNC0 on every slave at the cycle), goes to OP, then exchanges the
process data every cycle for SECONDS and prints one JSON line: the round trip of each
exchange as pysoem sees it (``send_processdata`` to ``receive_processdata``, p50, p99,
max [µs]), how many exchanges came back with the full working counter, and how often the
loop itself woke up later than half a cycle. :class:`ProcessDataLoop` is the loop, also
for the tests' master.
"""

from __future__ import annotations

import json
import sys
import threading
import time

RECEIVE_TIMEOUT_US = 2000
"""pysoem's default wait for a frame to come back [µs]."""


class ProcessDataLoop:
    """Exchanges the process data of ``master`` every ``cycle_s``, in a thread.

    ``outputs()`` is called before each exchange to fill the slaves' outputs (under
    :attr:`lock`); :meth:`figures` gives the timing so far.
    """

    def __init__(self, master, cycle_s: float, outputs=None, keep: int = 200_000) -> None:
        self.master = master
        self.cycle_s = cycle_s
        self.lock = threading.Lock()
        self.paused = False
        """While True, no frame is sent (a master that stopped)."""
        self._outputs = outputs
        self._keep = keep
        self._running = False
        self._thread: threading.Thread | None = None
        self.exchanges = 0
        self.complete = 0
        self.late_wakeups = 0
        self.round_trips_ns: list[int] = []

    def start(self) -> None:
        self._running = True
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._running = False
        if self._thread is not None:
            self._thread.join(timeout=2)

    def reset(self) -> None:
        """Forget the figures so far."""
        with self.lock:
            self.exchanges = self.complete = self.late_wakeups = 0
            self.round_trips_ns.clear()

    def _run(self) -> None:
        expected = self.master.expected_wkc
        deadline = time.perf_counter()
        while self._running:
            deadline += self.cycle_s
            if not self.paused:
                with self.lock:
                    if self._outputs is not None:
                        self._outputs()
                started = time.perf_counter_ns()
                self.master.send_processdata()
                working_counter = self.master.receive_processdata(RECEIVE_TIMEOUT_US)
                elapsed = time.perf_counter_ns() - started
                with self.lock:
                    self.exchanges += 1
                    self.complete += working_counter == expected
                    if len(self.round_trips_ns) < self._keep:
                        self.round_trips_ns.append(elapsed)
            delay = deadline - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            else:
                if -delay > self.cycle_s / 2:
                    self.late_wakeups += 1
                deadline = time.perf_counter()

    def figures(self) -> dict:
        """Round trips (p50, p99, max [µs]), exchanges, complete ones, late wake-ups."""
        with self.lock:
            times = sorted(self.round_trips_ns)
            figures = {
                "exchanges": self.exchanges,
                "complete": self.complete,
                "late_wakeups": self.late_wakeups,
            }
        if times:
            figures["round_trip_us"] = {
                "p50": round(times[len(times) // 2] / 1e3, 1),
                "p99": round(times[min(len(times) - 1, len(times) * 99 // 100)] / 1e3, 1),
                "max": round(times[-1] / 1e3, 1),
            }
        return figures


def configure(master, cycle_ns: int) -> tuple[int, bool]:
    """config_init, config_map, config_dc and SYNC0 at ``cycle_ns``: the slave count and
    whether distributed clocks were found."""
    import pysoem

    count = master.config_init()
    master.config_map()
    clocks = bool(master.config_dc())
    for slave in master.slaves:
        slave.dc_sync(True, cycle_ns)
    if master.state_check(pysoem.SAFEOP_STATE, 2_000_000) != pysoem.SAFEOP_STATE:
        raise RuntimeError("the slaves did not reach SAFE-OP")
    return count, clocks


def request_operational(loop: ProcessDataLoop) -> int:
    """With the process data running, ask for OP; the state reached."""
    import pysoem

    time.sleep(10 * loop.cycle_s)
    loop.master.state = pysoem.OP_STATE
    loop.master.write_state()
    return loop.master.state_check(pysoem.OP_STATE, 2_000_000)


def main() -> int:
    import pysoem

    interface, cycle_ns, seconds = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
    master = pysoem.Master()
    master.open(interface)
    master.always_release_gil = True
    try:
        count, _clocks = configure(master, cycle_ns)
        loop = ProcessDataLoop(master, cycle_ns * 1e-9)
        loop.start()
        state = request_operational(loop)
        loop.reset()
        time.sleep(seconds)
        loop.stop()
        print(json.dumps({"slaves": count, "state": state, **loop.figures()}), flush=True)
    finally:
        master.state = pysoem.INIT_STATE
        master.write_state()
        master.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
