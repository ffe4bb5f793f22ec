"""A SOEM master (pysoem) driven line by line, for the EtherCAT segment's tests.

Usage: python -m tests.integration.soem_master INTERFACE CYCLE_NS

Reads one JSON request per line on stdin and answers one JSON line on stdout. While the
process data runs (after ``op``), a thread exchanges the process data every cycle; the
other requests use the mailbox and the state registers as a user's application would.
This is the third-party master of the tests: everything it sees comes over the wire.
"""

from __future__ import annotations

import json
import struct
import sys
import threading
import time

import pysoem

INPUTS = struct.Struct("<HbiihH")
OUTPUTS = struct.Struct("<Hbh")
MODE_CST = 10


class Master:
    def __init__(self, interface: str, cycle_ns: int) -> None:
        self.master = pysoem.Master()
        self.master.open(interface)
        self.master.always_release_gil = True  # the process data thread beside the mailbox
        self.cycle_s = cycle_ns * 1e-9
        self.cycle_ns = cycle_ns
        self.outputs = [(0, MODE_CST, 0)] * 6
        self.running = False
        self.paused = False
        self.lock = threading.Lock()
        self.exchanges = 0
        self.complete = 0
        self.round_trips_ns: list[int] = []
        self.thread: threading.Thread | None = None

    def init(self, _request) -> dict:
        count = self.master.config_init()
        slaves = [
            {"name": s.name, "vendor": s.man, "product": s.id, "revision": s.rev}
            for s in self.master.slaves
        ]
        iomap = self.master.config_map()
        sizes = [[len(s.output), len(s.input)] for s in self.master.slaves]
        dc = self.master.config_dc()
        for slave in self.master.slaves:
            slave.dc_sync(True, self.cycle_ns)
        state = self.master.state_check(pysoem.SAFEOP_STATE, 2_000_000)
        return {
            "count": count,
            "slaves": slaves,
            "iomap": iomap,
            "sizes": sizes,
            "dc": bool(dc),
            "state": state,
            "expected_wkc": self.master.expected_wkc,
        }

    def sdo_read(self, request) -> dict:
        slave = self.master.slaves[request["slave"] - 1]
        try:
            return {"data": slave.sdo_read(request["index"], request["subindex"]).hex()}
        except pysoem.SdoError as error:
            return {"abort": error.abort_code}

    def sdo_read_many(self, request) -> dict:
        """Each of ``reads`` ([slave, index, subindex]): hex data, or the abort code."""
        results = []
        for slave, index, subindex in request["reads"]:
            results.append(self.sdo_read({"slave": slave, "index": index, "subindex": subindex}))
        return {"results": results}

    def sdo_write(self, request) -> dict:
        slave = self.master.slaves[request["slave"] - 1]
        try:
            slave.sdo_write(request["index"], request["subindex"], bytes.fromhex(request["data"]))
            return {"ok": True}
        except pysoem.SdoError as error:
            return {"abort": error.abort_code}

    def op(self, _request) -> dict:
        self.running = True
        self.thread = threading.Thread(target=self._cycle, daemon=True)
        self.thread.start()
        time.sleep(10 * self.cycle_s)
        self.master.state = pysoem.OP_STATE
        self.master.write_state()
        state = self.master.state_check(pysoem.OP_STATE, 2_000_000)
        return {"state": state, **self.states(None)}

    def states(self, _request) -> dict:
        self.master.read_state()
        return {
            "al": [s.state for s in self.master.slaves],
            "al_status_code": [s.al_status for s in self.master.slaves],
        }

    def set_outputs(self, request) -> dict:
        controlwords = request.get("controlwords") or [request["controlword"]] * 6
        with self.lock:
            self.outputs = [
                (controlword, MODE_CST, torque)
                for controlword, torque in zip(controlwords, request["torques"], strict=True)
            ]
        return {"ok": True}

    def inputs(self, _request) -> dict:
        with self.lock:
            values = [INPUTS.unpack(bytes(s.input)) for s in self.master.slaves]
            exchanged, complete = self.exchanges, self.complete
        return {
            "statusword": [v[0] for v in values],
            "mode_display": [v[1] for v in values],
            "position": [v[2] for v in values],
            "velocity": [v[3] for v in values],
            "torque": [v[4] for v in values],
            "error_code": [v[5] for v in values],
            "exchanges": exchanged,
            "complete": complete,
            "dc_time_ns": self.master.dc_time,
        }

    def pause(self, request) -> dict:
        self.paused = True
        time.sleep(request["seconds"])
        self.paused = False
        return {"ok": True}

    def timing(self, _request) -> dict:
        with self.lock:
            times = sorted(self.round_trips_ns)
            exchanged, complete = self.exchanges, self.complete
        if not times:
            return {"exchanges": 0}
        return {
            "exchanges": exchanged,
            "complete": complete,
            "p50_us": times[len(times) // 2] / 1e3,
            "p99_us": times[min(len(times) - 1, len(times) * 99 // 100)] / 1e3,
            "max_us": times[-1] / 1e3,
        }

    def reset_timing(self, _request) -> dict:
        with self.lock:
            self.round_trips_ns.clear()
            self.exchanges = self.complete = 0
        return {"ok": True}

    def _cycle(self) -> None:
        expected = self.master.expected_wkc
        deadline = time.perf_counter()
        while self.running:
            deadline += self.cycle_s
            if not self.paused:
                with self.lock:
                    for slave, output in zip(self.master.slaves, self.outputs, strict=True):
                        slave.output = OUTPUTS.pack(*output)
                started = time.perf_counter_ns()
                self.master.send_processdata()
                working_counter = self.master.receive_processdata(2000)
                elapsed = time.perf_counter_ns() - started
                with self.lock:
                    self.exchanges += 1
                    self.complete += working_counter == expected
                    if len(self.round_trips_ns) < 200_000:
                        self.round_trips_ns.append(elapsed)
            delay = deadline - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            else:
                deadline = time.perf_counter()

    def close(self, _request) -> dict:
        self.running = False
        if self.thread is not None:
            self.thread.join(timeout=2)
        self.master.state = pysoem.INIT_STATE
        self.master.write_state()
        self.master.close()
        return {"ok": True}


def main() -> int:
    master = Master(sys.argv[1], int(sys.argv[2]))
    handlers = {
        "init": master.init,
        "sdo_read": master.sdo_read,
        "sdo_read_many": master.sdo_read_many,
        "sdo_write": master.sdo_write,
        "op": master.op,
        "states": master.states,
        "outputs": master.set_outputs,
        "inputs": master.inputs,
        "pause": master.pause,
        "timing": master.timing,
        "reset_timing": master.reset_timing,
        "close": master.close,
    }
    for line in sys.stdin:
        request = json.loads(line)
        try:
            reply = handlers[request["op"]](request)
        except Exception as error:  # the test reads the reason
            reply = {"error": f"{type(error).__name__}: {error}"}
        print(json.dumps(reply), flush=True)
        if request["op"] == "close":
            break
    return 0


if __name__ == "__main__":
    sys.exit(main())
