"""What the dashboard relies on from the master: beside every telemetry message, the
slaves' states from their latest replies, as the drives reported them."""

from __future__ import annotations

from contract.cia402 import PowerState, power_state_from_statusword
from contract.ethercat import AlState
from contract.wire import MasterPhase, SlaveTelemetry, Telemetry
from controller.master.bus_cycle import MasterConfig
from hil.local_rig import local_master


def test_slave_telemetry_comes_with_each_telemetry_message() -> None:
    master, bus = local_master(MasterConfig(duration_s=0.3, seed=1))
    published: list[Telemetry | SlaveTelemetry] = []
    bus.telemetry_wanted = True  # a reader, as the dashboard and the recorder are
    bus.publish_telemetry = lambda payload: published.append(Telemetry.decode(payload))
    bus.publish_slave_telemetry = lambda payload: published.append(SlaveTelemetry.decode(payload))
    result = master.run()
    assert result["error"] is None
    telemetry = [m for m in published if isinstance(m, Telemetry)]
    slaves = [m for m in published if isinstance(m, SlaveTelemetry)]
    # Every 10th cycle; from the first reply on, both messages in the same cycle.
    assert all(m.cycle % master.config.telemetry_every == 0 for m in published)
    assert [m.cycle for m in slaves] == [m.cycle for m in telemetry if m.cycle > 0]
    running = [
        s
        for s, t in zip(slaves, (m for m in telemetry if m.cycle > 0), strict=True)
        if t.phase is MasterPhase.RUNNING
    ]
    assert running
    for message in running:
        assert [s.slave for s in message.slaves] == [1, 2, 3, 4, 5, 6]
        for status in message.slaves:
            assert status.al_state == AlState.OP
            assert power_state_from_statusword(status.statusword) is PowerState.OPERATION_ENABLED
    # The torque actual values follow the commands: not all zero while running.
    assert any(status.torque_per_mille != 0 for status in running[-1].slaves)
