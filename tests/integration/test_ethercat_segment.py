"""A real, third-party EtherCAT master (SOEM, through pysoem) drives the emulated drives.

``hil up --ethercat`` runs the plant and the segment on one end of a veth pair; the
master runs in a network namespace on the other end, as a user's would behind a cable.
Everything it learns comes over the wire: the slaves it finds, their PDOs, SDO values and
abort codes, the states, the motion, the watchdog and an injected fault.
"""

from __future__ import annotations

import json
import math
import struct
import subprocess
import sys
import time
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pytest

from contract.arm import JOINTS
from contract.keys import Keys
from contract.rig_layout import RigLayout
from contract.session import SessionConfig, open_session
from contract.wire import PlantState
from drive_emulator.ethercat.esi import esi_text
from drive_emulator.ethercat.frame import Command, build_frame
from hil.veth import VethCable, unavailable_reason
from tests.integration.conftest import RigRun, assert_nothing_left

pytestmark = pytest.mark.integration

CYCLE_MS = 2.0
"""The tests' bus cycle: the plant keeps pace at 2 ms on a loaded two-core machine."""
ROOT = Path(__file__).resolve().parents[2]
OPERATION_ENABLED = 0x0027
FAULT = 0x0008
STATE_MASK = 0x006F


def _skip_reason() -> str | None:
    reason = unavailable_reason()
    if reason:
        return reason
    try:
        import pysoem  # noqa: F401
    except ImportError:
        return "needs pysoem (pip install pysoem)"
    return None


class SoemMaster:
    """tests/integration/soem_master.py in the namespace, one JSON line per request."""

    def __init__(self, cable: VethCable) -> None:
        self.process = subprocess.Popen(
            [
                *cable.launch(),
                sys.executable,
                "-m",
                "tests.integration.soem_master",
                cable.master_end,
                str(round(CYCLE_MS * 1e6)),
            ],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            cwd=ROOT,
        )

    def ask(self, op: str, **request) -> dict:
        assert self.process.stdin and self.process.stdout
        self.process.stdin.write(json.dumps({"op": op, **request}) + "\n")
        self.process.stdin.flush()
        line = self.process.stdout.readline()
        assert line, f"the SOEM master died on {op}"
        reply = json.loads(line)
        assert "error" not in reply, reply["error"]
        return reply

    def close(self) -> None:
        if self.process.poll() is None:
            try:
                self.ask("close")
                self.process.wait(timeout=10)
            except (AssertionError, OSError, subprocess.TimeoutExpired):
                self.process.kill()
                self.process.wait()


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    """The cable and ``hil up --ethercat`` on its segment end, for every test here."""
    reason = _skip_reason()
    if reason:
        pytest.skip(reason)
    cable = VethCable()
    rig = RigRun(tmp_path_factory.mktemp("ethercat"))
    try:
        cable.create()
        rig.start(
            "up", "--ethercat", cable.segment_end, "--cycle-ms", str(CYCLE_MS), "--no-dashboard"
        )
        rig.wait_for(
            lambda: len(rig.status().get("processes", [])) == 7, 60, "the plant and six slaves"
        )
        yield cable, rig
    finally:
        rig.cleanup()
        cable.remove()
    assert_nothing_left(rig)


def _inject(rig: RigRun, *words: str) -> dict:
    command = [sys.executable, "-m", "hil.cli", "inject", "--prefix", rig.prefix]
    command += ["--base-port", str(rig.base_port), "--timeout", "5", *words]
    completed = subprocess.run(command, capture_output=True, text=True, timeout=60)
    assert completed.returncode == 0, completed.stderr
    return json.loads(completed.stdout)


def _plant(rig: RigRun) -> dict:
    return rig.status()["plant"]


def _plant_after(rig: RigRun, cycle: int, timeout_s: float = 60.0) -> dict:
    """The plant's status once it has integrated up to ``cycle``."""
    return rig.wait_for(
        lambda: (status := _plant(rig)) and status["cycle"] >= cycle and status,
        timeout_s,
        f"the plant at cycle {cycle}",
    )


def _wait_inputs(master: SoemMaster, predicate, what: str, timeout_s: float = 10.0) -> dict:
    deadline = time.monotonic() + timeout_s
    inputs = master.ask("inputs")
    while not predicate(inputs):
        assert time.monotonic() < deadline, f"timed out waiting for {what}: {inputs}"
        time.sleep(0.05)
        inputs = master.ask("inputs")
    return inputs


def _enable(master: SoemMaster) -> dict:
    """The CiA 402 sequence to Operation enabled on every drive; the inputs then."""
    for controlword in (0x0006, 0x0007, 0x000F):
        master.ask("outputs", controlword=controlword, torques=[0] * 6)
        time.sleep(0.1)
    return _wait_inputs(
        master,
        lambda i: all(s & STATE_MASK == OPERATION_ENABLED for s in i["statusword"]),
        "Operation enabled",
    )


def _esi_device() -> ElementTree.Element:
    return ElementTree.fromstring(esi_text(CYCLE_MS * 1e-3)).find("Descriptions/Devices/Device")


def _esi_hex(text: str) -> int:
    return int(text.removeprefix("#x"), 16)


def test_a_soem_master_configures_enables_moves_and_loses_the_drives(bench):
    cable, rig = bench
    master = SoemMaster(cable)
    try:
        found = master.ask("init")
        device = _esi_device()
        kind = device.find("Type")
        # config_init: six slaves, named and identified as the ESI file says.
        assert found["count"] == 6
        assert {s["name"] for s in found["slaves"]} == {device.findtext("Name")}
        assert {s["product"] for s in found["slaves"]} == {_esi_hex(kind.get("ProductCode"))}
        assert {s["revision"] for s in found["slaves"]} == {_esi_hex(kind.get("RevisionNo"))}
        vendor = ElementTree.fromstring(esi_text()).findtext("Vendor/Id")
        assert {s["vendor"] for s in found["slaves"]} == {_esi_hex(vendor)}
        # config_map: the CST PDOs, 5 bytes out and 15 in per drive; config_dc: clocks.
        assert found["sizes"] == [[5, 15]] * 6
        assert found["iomap"] == 6 * 20
        assert found["expected_wkc"] == 18
        assert found["dc"] is True
        assert found["state"] == 4  # SAFE-OP

        # SDOs: the object dictionary's values and CiA 301's abort codes.
        name = master.ask("sdo_read", slave=1, index=0x1008, subindex=0)
        assert bytes.fromhex(name["data"]).decode() == device.findtext("Name")
        serial = master.ask("sdo_read", slave=4, index=0x1018, subindex=4)
        assert struct.unpack("<I", bytes.fromhex(serial["data"]))[0] == 4
        aborts = {
            "no object": (master.ask("sdo_read", slave=2, index=0x2100, subindex=0), 0x06020000),
            "no subindex": (master.ask("sdo_read", slave=2, index=0x1018, subindex=9), 0x06090011),
            "read only": (
                master.ask("sdo_write", slave=2, index=0x6041, subindex=0, data="0000"),
                0x06010002,
            ),
            "too high": (
                master.ask("sdo_write", slave=2, index=0x6072, subindex=0, data="ffff"),
                0x06090031,
            ),
        }
        for what, (reply, code) in aborts.items():
            assert reply.get("abort") == code, (what, reply)
        assert master.ask("sdo_write", slave=2, index=0x6072, subindex=0, data="e803") == {
            "ok": True
        }
        assert master.ask("sdo_read", slave=2, index=0x6072, subindex=0)["data"] == "e803"

        # SAFE-OP -> OP with the process data running.
        operational = master.ask("op")
        assert operational["state"] == 8
        assert operational["al"] == [8] * 6

        # The CiA 402 sequence enables the six drives in CST.
        enabled = _enable(master)
        assert enabled["mode_display"] == [10] * 6
        assert enabled["dc_time_ns"] > 0

        # Torque on joint 1 moves the arm: the plant's truth shows it.
        # The plant may lag the wall clock (and the segment's commands) on a busy machine:
        # push until the encoder shows 3°, brake until joint 1 turns back, then let go.
        start = _plant(rig)
        counts = JOINTS[0].counts_per_rad
        master.ask("outputs", controlword=0x000F, torques=[150, 0, 0, 0, 0, 0])
        _wait_inputs(
            master,
            lambda i: i["position"][0] - enabled["position"][0] > math.radians(3) * counts,
            "joint 1 pushed",
            timeout_s=60,
        )
        master.ask("outputs", controlword=0x000F, torques=[-150, 0, 0, 0, 0, 0])
        _wait_inputs(master, lambda i: i["velocity"][0] <= 0, "joint 1 braked", timeout_s=60)
        master.ask("outputs", controlword=0x000F, torques=[0] * 6)
        moved = _plant(rig)["positions_rad"][0] - start["positions_rad"][0]
        assert moved > math.radians(2), f"joint 1 moved {math.degrees(moved):.2f} deg"
        inputs = master.ask("inputs")
        assert inputs["position"][0] != enabled["position"][0]

        # A fault injected on drive 3 shows in its statusword and 0x603F; fault reset clears it.
        assert _inject(rig, "slave", "3", "drive_fault", "error_code=0x5441")["ok"] is True
        faulted = _wait_inputs(master, lambda i: i["statusword"][2] & FAULT, "drive 3's fault")
        assert faulted["error_code"][2] == 0x5441
        assert all(
            s & STATE_MASK == OPERATION_ENABLED
            for i, s in enumerate(faulted["statusword"])
            if i != 2
        )
        assert master.ask("sdo_read", slave=3, index=0x603F, subindex=0)["data"] == "4154"
        controlwords = [0x000F, 0x000F, 0x0080, 0x000F, 0x000F, 0x000F]
        master.ask("outputs", controlwords=controlwords, torques=[0] * 6)
        _wait_inputs(master, lambda i: not i["statusword"][2] & FAULT, "drive 3's fault reset")
        for controlword in (0x0006, 0x0007, 0x000F):
            master.ask("outputs", controlword=controlword, torques=[0] * 6)
            time.sleep(0.1)
        recovered = _wait_inputs(
            master,
            lambda i: i["statusword"][2] & STATE_MASK == OPERATION_ENABLED,
            "drive 3 enabled again",
        )
        assert recovered["error_code"][2] == 0

        # Frames lost on the wire at drive 4 (60 ms of them, within the 100 ms watchdog):
        # they never come back, the master sees it.
        missed_before = master.ask("sdo_read", slave=4, index=0x1C32, subindex=0x0B)["data"]
        short_before = recovered["exchanges"] - recovered["complete"]
        _inject(rig, "slave", "4", "frame_loss", "burst_cycles=30")
        _plant_after(rig, _plant(rig)["cycle"] + 60)
        after_loss = master.ask("inputs")
        # Each lost frame costs the master its 2 ms receive timeout, so it sends about one
        # frame in two cycles during the burst: some 15 of the 30 cycles' frames are lost.
        assert after_loss["exchanges"] - after_loss["complete"] - short_before >= 5
        missed_after = master.ask("sdo_read", slave=4, index=0x1C32, subindex=0x0B)["data"]
        assert int.from_bytes(bytes.fromhex(missed_after), "little") > int.from_bytes(
            bytes.fromhex(missed_before), "little"
        )

        # The master stops its frames: the SM watchdog takes the drives out of OP, brakes on.
        master.ask("pause", seconds=0.5)
        lost = master.ask("states")
        assert lost["al"] == [0x14] * 6  # SAFE-OP with the error flag
        assert lost["al_status_code"] == [0x001B] * 6
        stopped = _wait_inputs(
            master, lambda i: all(s & FAULT for s in i["statusword"]), "the drives' faults"
        )
        assert stopped["error_code"] == [0x8130] * 6
        # 0.3 s of the arm's time after the faults: the brakes hold it.
        held = _plant_after(rig, _plant(rig)["cycle"] + round(0.3 / (CYCLE_MS * 1e-3)))
        assert max(abs(v) for v in held["velocities_rad_s"]) < 1e-3, held["velocities_rad_s"]
    finally:
        master.close()


def test_every_object_of_the_esi_file_is_what_the_slaves_answer(bench):
    cable, _rig = bench
    master = SoemMaster(cable)
    try:
        master.ask("init")
        device = _esi_device()
        reads, expected = [], []
        for element in device.iterfind("Profile/Dictionary/Objects/Object"):
            index = _esi_hex(element.findtext("Index"))
            if element.findtext("Info/DefaultData") is not None:
                reads.append([1, index, 0])
                expected.append(element.findtext("Info/DefaultData"))
            for subindex, item in enumerate(element.iterfind("Info/SubItem")):
                data = item.findtext("Info/DefaultData")
                if data is not None:
                    number = _subindex_of(device, element, subindex)
                    reads.append([1, index, number])
                    expected.append(data)
        assert len(reads) > 20
        results = master.ask("sdo_read_many", reads=reads)["results"]
        answered = [r.get("data", f"abort {r.get('abort')}").upper() for r in results]
        assert answered == expected
        # SDO information: the objects pysoem lists are the ESI file's, with its names.
        listed = master.ask("od", slave=3)["objects"]
        declared = {
            _esi_hex(o.findtext("Index")): o.findtext("Name")
            for o in device.iterfind("Profile/Dictionary/Objects/Object")
        }
        assert [o["index"] for o in listed] == sorted(declared)
        for item in listed:
            assert item["name"] == declared[item["index"]].replace("·", " ")
            assert item["object_code"] == (9 if item["entries"] else 7)
        # The PDOs the ESI file declares are those the master mapped (0x1600, 0x1A00).
        for tag, index in (("RxPdo", 0x1600), ("TxPdo", 0x1A00)):
            entries = device.find(tag).findall("Entry")
            mapping = master.ask(
                "sdo_read_many", reads=[[2, index, n] for n in range(len(entries) + 1)]
            )["results"]
            assert int(mapping[0]["data"], 16) == len(entries)
            for entry, reply in zip(entries, mapping[1:], strict=True):
                value = struct.unpack("<I", bytes.fromhex(reply["data"]))[0]
                assert value >> 16 == _esi_hex(entry.findtext("Index"))
                assert value & 0xFF == int(entry.findtext("BitLen"))
    finally:
        master.close()


def _subindex_of(device, element, position: int) -> int:
    """The subindex of the ``position``-th SubItem of an object, from its record type."""
    record = element.findtext("Type")
    for data_type in device.iterfind("Profile/Dictionary/DataTypes/DataType"):
        if data_type.findtext("Name") == record:
            return int(data_type.findall("SubItem")[position].findtext("SubIdx"))
    raise AssertionError(f"no data type {record}")


def test_the_example_master_swings_joint_1(bench):
    cable, rig = bench
    example = subprocess.Popen(
        [
            *cable.launch(),
            sys.executable,
            str(ROOT / "examples" / "pysoem_master.py"),
            cable.master_end,
            "--cycle-ms",
            str(CYCLE_MS),
            "--seconds",
            "3",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    # The arm's true joint 1 while the example runs (its own error figure depends on how
    # busy the machine is; that joint 1 swings does not).
    joint_1: list[float] = []
    layout = RigLayout(base_port=rig.base_port, prefix=rig.prefix)
    session = open_session(SessionConfig(connect=tuple(layout.all_endpoints())))
    try:

        def on_state(sample) -> None:
            joint_1.append(PlantState.decode(sample.payload.to_bytes()).positions_rad[0])

        subscriber = session.declare_subscriber(Keys(rig.prefix).plant_state, on_state)
        stdout, stderr = example.communicate(timeout=90)
        subscriber.undeclare()
    finally:
        session.close()
    assert example.returncode == 0, stderr
    summary = json.loads(stdout.strip().splitlines()[-1])
    assert summary["slaves"] == 6 and summary["enabled"] is True
    assert summary["names"] == ["XB4 CST servo drive"]
    # ±0.2 rad asked: the truth's swing is at least half of it.
    assert max(joint_1) - min(joint_1) > 0.2, (min(joint_1), max(joint_1))


def test_malformed_frames_are_dropped_and_change_nothing(bench):
    cable, rig = bench
    mac = b"\x01\x01\x01\x01\x01\x01"
    al_status = build_frame([(Command.BRD, 0, 0, 0x0130, bytes(2))], mac)
    good = build_frame([(Command.BRD, 1, 0, 0x0000, bytes(2))], mac)
    header = b"\xff" * 6 + mac + b"\x88\xa4"
    malformed = [
        header + b"\x10",  # shorter than the EtherCAT header
        header + struct.pack("<H", 0x4000 | 12) + bytes(12),  # not a frame of datagrams
        header + struct.pack("<H", 0x1000 | 400) + bytes(12),  # longer than the frame
        good[:-4],  # the datagram runs past the end
        good[:14] + good[14:16] + bytes([0x21]) + good[17:],  # unknown command 33
        good[:22] + struct.pack("<H", 2 | 0x4000) + good[24:],  # circulating
    ]
    beyond = build_frame([(Command.APWR, 2, 0, 0x2FFE, bytes(10))], mac)
    replies = _send(
        cable,
        [al_status.hex(), *(f.hex() for f in malformed), beyond.hex(), good.hex(), al_status.hex()],
    )
    first_status, *dropped, beyond_reply, good_reply, last_status = replies
    assert dropped == [None] * len(malformed)
    # Past the register space: answered, no slave counts it.
    assert beyond_reply is not None and bytes.fromhex(beyond_reply)[-2:] == b"\0\0"
    # The segment still answers, and no slave's state moved.
    assert bytes.fromhex(good_reply)[-2:] == struct.pack("<H", 6)
    assert first_status is not None and last_status[:-4] == first_status[:-4]
    log = (rig.out / "logs" / "drive1.log").read_text()
    assert "segment: dropped 1 bad frame(s)" in log


def _send(cable: VethCable, frames: list[str]) -> list[str | None]:
    completed = subprocess.run(
        [*cable.launch(), sys.executable, "-m", "tests.integration.frame_sender", cable.master_end],
        input=json.dumps(frames),
        capture_output=True,
        text=True,
        timeout=60,
        cwd=ROOT,
    )
    assert completed.returncode == 0, completed.stderr
    return json.loads(completed.stdout)


START_UP_DC = [
    [0x6060, 0, "0a"],  # modes of operation: CST
    [0x6040, 0, "0000"],  # controlword: no command yet (read-write, CiA 402)
    [0x6071, 0, "0000"],  # target torque: none yet
    [0x1C32, 1, "0200"],  # outputs synchronous with DC SYNC0
    [0x1C33, 1, "0200"],  # inputs too
]


def test_a_start_up_sdo_list_configures_the_drives_for_op(bench):
    """Modes of operation and the synchronisation written by SDO in PRE-OP, as the
    start-up lists of IgH-based masters and TwinCAT's InitCmds do, then OP and torque."""
    cable, _rig = bench
    master = SoemMaster(cable)
    try:
        started = master.ask("init_with_startup", startup=START_UP_DC)
        assert started["state"] == 4, started  # SAFE-OP
        reads = [
            [slave, index, subindex] for slave in range(1, 7) for index, subindex, _ in START_UP_DC
        ]
        values = [r["data"] for r in master.ask("sdo_read_many", reads=reads)["results"]]
        assert values == [data for _ in range(6) for *_, data in START_UP_DC]
        assert master.ask("op")["al"] == [8] * 6
        enabled = _enable(master)
        assert enabled["mode_display"] == [10] * 6
        master.ask("outputs", controlword=0x000F, torques=[0, 0, 0, 0, 0, 40])
        pushed = _wait_inputs(master, lambda i: i["torque"][5] == 40, "joint 6's torque")
        assert pushed["torque"][:5] == [0] * 5
    finally:
        master.close()


def test_a_free_run_chosen_beside_an_active_sync0_is_refused_in_pre_op(bench):
    """The drive honours a written synchronisation: free run with SYNC0 activated is an
    invalid configuration (AL status code 0x0030), not a silent DC drive."""
    cable, _rig = bench
    master = SoemMaster(cable)
    try:
        started = master.ask("init_with_startup", startup=[[0x1C32, 1, "0000"]])
        assert started["state"] != 4
        assert started["al"] == [0x12] * 6  # PRE-OP with the error flag
        assert started["al_status_code"] == [0x0030] * 6
    finally:
        master.close()


def test_a_secure_segment_runs_with_its_own_identity(tmp_path):
    """``hil up --ethercat --tls``: the segment is ``segment``, speaks for the six drives
    and publishes their telemetry; a SOEM master on the wire takes them to OP."""
    reason = _skip_reason()
    if reason:
        pytest.skip(reason)
    from hil.certificates import make_certificates

    make_certificates(tmp_path / "tls")
    cable = VethCable()
    rig = RigRun(tmp_path / "rig")
    tls = ("--tls", str(tmp_path / "tls"))
    master = None
    try:
        cable.create()
        rig.start(
            *("up", "--ethercat", cable.segment_end, "--cycle-ms", str(CYCLE_MS)),
            *("--no-dashboard", *tls),
        )
        report = rig.wait_for(
            lambda: (r := rig.status(*tls)) and len(r.get("processes", [])) == 7 and r,
            60,
            "the plant and six slaves, over TLS",
        )
        assert len(report["slaves"]) == 6
        master = SoemMaster(cable)
        assert master.ask("init")["count"] == 6
        assert master.ask("op")["al"] == [8] * 6
        assert "did not match any configured ACL subject" not in rig.output()
    finally:
        if master is not None:
            master.close()
        rig.cleanup()
        cable.remove()
    assert_nothing_left(rig)
