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
import time
import traceback

import pysoem

from hil.soem_probe import ProcessDataLoop, configure, request_operational

INPUTS = struct.Struct("<HbiihH")
OUTPUTS = struct.Struct("<Hbh")
MODE_CST = 10


class Master:
    def __init__(self, interface: str, cycle_ns: int) -> None:
        self.master = pysoem.Master()
        self.master.open(interface)
        self.master.always_release_gil = True  # the process data thread beside the mailbox
        self.cycle_ns = cycle_ns
        self.outputs = [(0, MODE_CST, 0)] * 6
        self.loop = ProcessDataLoop(self.master, cycle_ns * 1e-9, self._fill)

    def _fill(self) -> None:
        for slave, output in zip(self.master.slaves, self.outputs, strict=True):
            slave.output = OUTPUTS.pack(*output)

    def init(self, _request) -> dict:
        count, clocks = configure(self.master, self.cycle_ns)
        return {
            "count": count,
            "slaves": [
                {"name": s.name, "vendor": s.man, "product": s.id, "revision": s.rev}
                for s in self.master.slaves
            ],
            "iomap": sum(len(s.output) + len(s.input) for s in self.master.slaves),
            "sizes": [[len(s.output), len(s.input)] for s in self.master.slaves],
            "dc": clocks,
            "state": self.master.state_check(pysoem.SAFEOP_STATE, 50_000),
            "expected_wkc": self.master.expected_wkc,
        }

    def init_with_startup(self, request) -> dict:
        """Bring-up as a start-up SDO list does it (IgH, ros2_control, TwinCAT's
        InitCmds): the clocks first, then in PRE-OP (SOEM's PO2SO hook) each slave's
        ``startup`` writes ([index, subindex, hex]) and its SYNC0, then the mapping and
        SAFE-OP; the state reached and each slave's AL status code."""
        count = self.master.config_init()
        clocks = bool(self.master.config_dc())
        writes = [
            (index, subindex, bytes.fromhex(data)) for index, subindex, data in request["startup"]
        ]

        def start_up(slave) -> None:
            for index, subindex, data in writes:
                slave.sdo_write(index, subindex, data)
            slave.dc_sync(True, self.cycle_ns)

        for slave in self.master.slaves:
            slave.setup_func = start_up
        self.master.config_map()
        state = self.master.state_check(pysoem.SAFEOP_STATE, 2_000_000)
        return {"count": count, "dc": clocks, "state": state, **self.states(None)}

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
            try:
                results.append(
                    self.sdo_read({"slave": slave, "index": index, "subindex": subindex})
                )
            except AssertionError as error:
                raise AssertionError(f"pysoem on 0x{index:04X}:{subindex:02X}") from error
        return {"results": results}

    def od(self, request) -> dict:
        """The object dictionary as pysoem reads it with SDO information."""
        slave = self.master.slaves[request["slave"] - 1]
        return {
            "objects": [
                {
                    "index": item.index,
                    "name": item.name.decode(),
                    "object_code": item.object_code,
                    "entries": [entry.name.decode() for entry in item.entries],
                }
                for item in slave.od
            ]
        }

    def sdo_write(self, request) -> dict:
        slave = self.master.slaves[request["slave"] - 1]
        try:
            slave.sdo_write(request["index"], request["subindex"], bytes.fromhex(request["data"]))
            return {"ok": True}
        except pysoem.SdoError as error:
            return {"abort": error.abort_code}

    def op(self, _request) -> dict:
        self.loop.start()
        return {"state": request_operational(self.loop), **self.states(None)}

    def states(self, _request) -> dict:
        self.master.read_state()
        return {
            "al": [s.state for s in self.master.slaves],
            "al_status_code": [s.al_status for s in self.master.slaves],
        }

    def set_outputs(self, request) -> dict:
        controlwords = request.get("controlwords") or [request["controlword"]] * 6
        with self.loop.lock:
            self.outputs = [
                (controlword, MODE_CST, torque)
                for controlword, torque in zip(controlwords, request["torques"], strict=True)
            ]
        return {"ok": True}

    def inputs(self, _request) -> dict:
        with self.loop.lock:
            values = [INPUTS.unpack(bytes(s.input)) for s in self.master.slaves]
        names = ("statusword", "mode_display", "position", "velocity", "torque", "error_code")
        reply = {name: [v[i] for v in values] for i, name in enumerate(names)}
        return reply | self.loop.figures() | {"dc_time_ns": self.master.dc_time}

    def pause(self, request) -> dict:
        self.loop.paused = True
        time.sleep(request["seconds"])
        self.loop.paused = False
        return {"ok": True}

    def close(self, _request) -> dict:
        self.loop.stop()
        self.master.state = pysoem.INIT_STATE
        self.master.write_state()
        self.master.close()
        return {"ok": True}


def main() -> int:
    master = Master(sys.argv[1], int(sys.argv[2]))
    handlers = {
        "init": master.init,
        "init_with_startup": master.init_with_startup,
        "sdo_read": master.sdo_read,
        "sdo_read_many": master.sdo_read_many,
        "sdo_write": master.sdo_write,
        "od": master.od,
        "op": master.op,
        "states": master.states,
        "outputs": master.set_outputs,
        "inputs": master.inputs,
        "pause": master.pause,
        "close": master.close,
    }
    for line in sys.stdin:
        request = json.loads(line)
        try:
            reply = handlers[request["op"]](request)
        except Exception as error:  # the test reads the reason
            where = traceback.extract_tb(error.__traceback__)[-1]
            reply = {"error": f"{type(error).__name__}: {error} ({where.name}:{where.lineno})"}
        print(json.dumps(reply), flush=True)
        if request["op"] == "close":
            break
    return 0


if __name__ == "__main__":
    sys.exit(main())
