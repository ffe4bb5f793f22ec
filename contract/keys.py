"""Key expressions of the rig, under one configurable prefix.

Two rigs on one network stay apart by using different prefixes. Slave and joint
numbers start at 1: slave j is the drive of joint j.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from contract.errors import ConfigError

_PREFIX = re.compile(r"^[A-Za-z0-9_\-]+(/[A-Za-z0-9_\-]+)*$")


@dataclass(frozen=True)
class Keys:
    """Every key expression of one rig."""

    prefix: str = "hil"
    """First chunks of every key, e.g. ``hil`` or ``lab/rig2``."""

    def __post_init__(self) -> None:
        if not _PREFIX.match(self.prefix):
            raise ConfigError(
                "key prefix must be chunks of letters, digits, '_' or '-' separated by '/', "
                f"got {self.prefix!r}"
            )

    @property
    def output_frame(self) -> str:
        """Master → slaves, :class:`~contract.wire.OutputFrame` each cycle."""
        return f"{self.prefix}/ecat/out"

    def input_frame(self, slave: int) -> str:
        """Slave → master, :class:`~contract.wire.InputFrame` each cycle."""
        return f"{self.prefix}/ecat/in/{slave}"

    @property
    def input_frames(self) -> str:
        """All slaves' input frames."""
        return f"{self.prefix}/ecat/in/*"

    @property
    def input_batches(self) -> str:
        """Drive hosts' batched input frames, keyed by their run of slaves."""
        return f"{self.prefix}/ecat/inputs/*"

    @property
    def all_inputs(self) -> str:
        """Both of the above: every slave's reply, framed or batched (``$*`` matches any
        end of a chunk, so ``in$*`` is ``in`` and ``inputs``)."""
        return f"{self.prefix}/ecat/in$*/*"

    @property
    def inputs_wake(self) -> str:
        """Where the master's own loop is woken (a key of :attr:`all_inputs` that no slave
        number makes; only the master's session sees it, :mod:`contract.inbox`)."""
        return f"{self.prefix}/ecat/in/wake"

    def input_batch(self, first_slave: int, last_slave: int) -> str:
        """A drive host's :class:`~contract.wire.InputBatch` each cycle, keyed by the run
        of slaves it serves (``first-last``: what the access control grants it)."""
        return f"{self.prefix}/ecat/inputs/{first_slave}-{last_slave}"

    @property
    def plant_command_batches(self) -> str:
        """Drive hosts' batched plant commands, keyed by their run of joints."""
        return f"{self.prefix}/plant/cmds/*"

    def plant_command_batch(self, first_joint: int, last_joint: int) -> str:
        """A drive host's :class:`~contract.wire.PlantCommandBatch` each cycle, keyed by
        its run of joints (``first-last``)."""
        return f"{self.prefix}/plant/cmds/{first_joint}-{last_joint}"

    def mailbox(self, slave: int) -> str:
        """Queryable of a slave: SDO and application-layer requests (the master's)."""
        return f"{self.prefix}/ecat/sdo/{slave}"

    def mailbox_read(self, slave: int) -> str:
        """Queryable of a slave for anyone who may read it: SDO uploads and the AL
        status only (:data:`~contract.wire.READ_SERVICES`)."""
        return f"{self.prefix}/ecat/sdo/{slave}/read"

    def slave_alive(self, slave: int) -> str:
        """Liveliness token of a slave."""
        return f"{self.prefix}/ecat/alive/{slave}"

    @property
    def slaves_alive(self) -> str:
        """All slaves' liveliness tokens."""
        return f"{self.prefix}/ecat/alive/*"

    @property
    def plant_alive(self) -> str:
        """Liveliness token of the plant."""
        return f"{self.prefix}/plant/alive"

    @property
    def master_alive(self) -> str:
        """Liveliness token of the master."""
        return f"{self.prefix}/master/alive"

    @property
    def recorder_alive(self) -> str:
        """Liveliness token of a recorder, declared once it is subscribed to every key (a
        launcher waits for it before starting the master; the rig's processes ignore it)."""
        return f"{self.prefix}/recorder/alive"

    @property
    def all_alive(self) -> str:
        """Every liveliness token of the rig."""
        return f"{self.prefix}/**/alive/**"

    def plant_command(self, joint: int) -> str:
        """Drive → plant, :class:`~contract.wire.PlantCommand` each cycle."""
        return f"{self.prefix}/plant/cmd/{joint}"

    @property
    def plant_commands(self) -> str:
        """All joints' plant commands."""
        return f"{self.prefix}/plant/cmd/*"

    @property
    def all_plant_commands(self) -> str:
        """Every drive's plant commands, single or batched (``cmd`` and ``cmds``)."""
        return f"{self.prefix}/plant/cmd$*/*"

    @property
    def plant_commands_wake(self) -> str:
        """Where the plant's own loop is woken (only its session sees it)."""
        return f"{self.prefix}/plant/cmd/wake"

    @property
    def plant_state(self) -> str:
        """Plant → drives, :class:`~contract.wire.PlantState` each cycle."""
        return f"{self.prefix}/plant/state"

    @property
    def plant_control(self) -> str:
        """Queryable of the plant: start-of-run synchronisation, status, history (JSON);
        the master's (see :mod:`contract.access_control`)."""
        return f"{self.prefix}/plant/control"

    @property
    def plant_status(self) -> str:
        """Queryable of the plant for anyone who may read it: its status and history."""
        return f"{self.prefix}/plant/status"

    @property
    def telemetry(self) -> str:
        """Master → display and recorder, :class:`~contract.wire.Telemetry`."""
        return f"{self.prefix}/telemetry/master"

    @property
    def slave_telemetry(self) -> str:
        """Master → display, :class:`~contract.wire.SlaveTelemetry` beside each Telemetry."""
        return f"{self.prefix}/telemetry/slaves"

    @property
    def all_telemetry(self) -> str:
        """Everything the master publishes for displays and the recorder."""
        return f"{self.prefix}/telemetry/**"

    @property
    def master_command(self) -> str:
        """Queryable of the master: status and run control (JSON), the operator's."""
        return f"{self.prefix}/master/cmd"

    @property
    def master_status(self) -> str:
        """Master → displays: its status (JSON, as ``{"op": "status"}`` answers), once a
        second."""
        return f"{self.prefix}/master/status"

    @property
    def inject(self) -> str:
        """Fault-injection queryables, one per process that applies them."""
        return f"{self.prefix}/inject/**"

    def inject_slave(self, slave: int) -> str:
        """Queryable of a slave's drive: fault injection (JSON, :mod:`contract.fault_request`)."""
        return f"{self.prefix}/inject/slave/{slave}"

    @property
    def inject_plant(self) -> str:
        """Queryable of the plant: fault injection (JSON, :mod:`contract.fault_request`)."""
        return f"{self.prefix}/inject/plant"

    def active_faults_slave(self, slave: int) -> str:
        """A drive's active injected faults, announced when they change (JSON)."""
        return f"{self.prefix}/faults/slave/{slave}"

    @property
    def active_faults_plant(self) -> str:
        """The plant's active injected faults, announced when they change (JSON)."""
        return f"{self.prefix}/faults/plant"

    @property
    def events(self) -> str:
        """Master → recorder and displays: what happened at which cycle (JSON, one per event)."""
        return f"{self.prefix}/events"

    @property
    def active_faults(self) -> str:
        """Every target's announcements of its active faults."""
        return f"{self.prefix}/faults/**"


def trailing_number(key: str) -> int:
    """The number in a key's last chunk (a slave or joint), or raise ValueError."""
    return int(key.rsplit("/", 1)[1])


def trailing_run(key: str) -> range:
    """The run ``first-last`` in a key's last chunk (a batch's slaves or joints), or raise
    ValueError."""
    first, dash, last = key.rsplit("/", 1)[1].partition("-")
    run = range(int(first), int(last) + 1) if dash else range(0)
    if not run:
        raise ValueError(f"expected a run first-last at the end of {key!r}")
    return run
