"""A minimal SOEM master for the emulated EtherCAT drives (``hil up --ethercat IFACE``).

Run it as root on the other end of the interface (the port wired to the emulator's
interface, or the peer of its veth), with pysoem installed::

    python examples/pysoem_master.py eth1 --cycle-ms 2 --seconds 5

It does what a user's application does with six CiA 402 drives in cyclic synchronous
torque mode: finds and configures the slaves, reads each drive's torque and encoder
scaling over SDO, synchronises them on SYNC0 (distributed clocks), brings them to OP,
enables them through the CiA 402 state machine, then holds every joint where it is with
a PD on the encoders while joint 1 swings by ±0.2 rad. It prints one JSON line: what it
found and how well joint 1 followed.
"""

from __future__ import annotations

import argparse
import json
import math
import struct
import time

import pysoem

OUTPUTS = struct.Struct("<Hbh")  # controlword, modes of operation, target torque [‰]
INPUTS = struct.Struct("<HbiihH")  # statusword, mode display, position, velocity, torque, error
CYCLIC_SYNCHRONOUS_TORQUE = 10


def controlword_for(statusword: int) -> int:
    """The CiA 402 command that moves a drive one step towards Operation enabled."""
    if statusword & 0x0008:  # Fault
        return 0x0080  # Fault reset
    state = statusword & 0x006F
    if state in (0x0040, 0x0060):  # Switch on disabled
        return 0x0006  # Shutdown
    if state == 0x0021:  # Ready to switch on
        return 0x0007  # Switch on
    return 0x000F  # Switched on / Operation enabled: enable operation


def read_scaling(slave) -> tuple[float, float]:
    """(counts per joint radian, N·m per per mille of rated torque) from the drive's SDOs."""
    increments = struct.unpack("<I", slave.sdo_read(0x608F, 1))[0]
    motor_revolutions = struct.unpack("<I", slave.sdo_read(0x6091, 1))[0]
    shaft_revolutions = struct.unpack("<I", slave.sdo_read(0x6091, 2))[0]
    motor_rated_mnm = struct.unpack("<I", slave.sdo_read(0x6076, 0))[0]
    gear = motor_revolutions / shaft_revolutions
    return increments * gear / (2 * math.pi), motor_rated_mnm * gear / 1e6


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("interface", help="the Ethernet interface of the master's port")
    parser.add_argument("--cycle-ms", type=float, default=1.0, help="bus and SYNC0 cycle [ms]")
    parser.add_argument("--seconds", type=float, default=5.0, help="how long joint 1 swings [s]")
    args = parser.parse_args()
    cycle_ns = round(args.cycle_ms * 1e6)

    master = pysoem.Master()
    master.open(args.interface)
    master.always_release_gil = True
    try:
        count = master.config_init()
        if count == 0:
            raise SystemExit(f"no slave on {args.interface}")
        scaling = [read_scaling(slave) for slave in master.slaves]
        master.config_map()
        master.config_dc()
        for slave in master.slaves:
            slave.dc_sync(True, cycle_ns)
        if master.state_check(pysoem.SAFEOP_STATE, 2_000_000) != pysoem.SAFEOP_STATE:
            raise SystemExit("the slaves did not reach SAFE-OP")
        summary = run(master, scaling, args.cycle_ms * 1e-3, args.seconds)
        summary |= {"slaves": count, "names": sorted({s.name for s in master.slaves})}
        print(json.dumps(summary), flush=True)
    finally:
        master.state = pysoem.INIT_STATE
        master.write_state()
        master.close()
    return 0


def run(master, scaling, cycle_s: float, seconds: float) -> dict:
    """Process data every cycle: OP, enable, hold and swing; returns the figures."""
    slaves = master.slaves
    expected, complete, exchanges = master.expected_wkc, 0, 0
    hold: list[float] | None = None
    errors: list[float] = []
    kp, kd = 6.0, 0.15  # per mille of rated torque per mrad and per rad/s
    start = time.perf_counter()
    deadline = start
    enabled_at = None
    requested_op = False
    while True:
        now = time.perf_counter() - start
        inputs = [INPUTS.unpack(bytes(s.input)) for s in slaves]
        positions = [v[2] / scaling[i][0] for i, v in enumerate(inputs)]
        velocities = [v[3] / scaling[i][0] for i, v in enumerate(inputs)]
        enabled = all(v[0] & 0x006F == 0x0027 for v in inputs)
        if enabled and enabled_at is None:
            enabled_at, hold = now, positions
        for i, slave in enumerate(slaves):
            torque = 0
            if enabled_at is not None:
                target = hold[i] + (
                    0.2 * math.sin(2 * math.pi * 0.5 * (now - enabled_at)) if i == 0 else 0.0
                )
                torque = kp * 1000 * (target - positions[i]) - kd * 1000 * velocities[i]
                torque = max(-1000, min(1000, round(torque)))
                if i == 0:
                    errors.append(target - positions[i])
            slave.output = OUTPUTS.pack(
                controlword_for(inputs[i][0]), CYCLIC_SYNCHRONOUS_TORQUE, torque
            )
        master.send_processdata()
        exchanges += 1
        complete += master.receive_processdata(2000) == expected
        if not requested_op and exchanges > 10:
            master.state = pysoem.OP_STATE
            master.write_state()
            requested_op = True
        if enabled_at is not None and now - enabled_at > seconds:
            break
        if enabled_at is None and now > 10.0:
            raise SystemExit(
                f"the drives did not enable: statuswords {[hex(v[0]) for v in inputs]}"
            )
        deadline += cycle_s
        delay = deadline - time.perf_counter()
        if delay > 0:
            time.sleep(delay)
        else:
            deadline = time.perf_counter()
    errors = errors[len(errors) // 5 :]  # after the first swing's transient
    return {
        "enabled": True,
        "exchanges": exchanges,
        "complete_share": complete / exchanges,
        "joint1_rms_error_mrad": 1000 * math.sqrt(sum(e * e for e in errors) / len(errors)),
        "joint1_swing_rad": 0.2,
    }


if __name__ == "__main__":
    raise SystemExit(main())
