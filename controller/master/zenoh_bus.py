"""The master's bus over zenoh: output frames out, input frames in, mailbox queries."""

from __future__ import annotations

import json
import threading
import time

import zenoh

from contract.errors import RigTimeoutError, WireError
from contract.fault_request import FaultRequest, Target, target_key
from contract.json_request import json_request
from contract.keys import Keys, trailing_number
from contract.process import DropCounter, PeerWatch
from contract.wire import InputBatch, InputFrame, MailboxRequest, MailboxResponse, OutputFrame

RETRANSMIT_AFTER_S = 0.25
"""Lockstep: resend a frame whose replies have not all come after this long. Replies
are cached by the drives, so a resent frame is answered identically."""

STALL_TIMEOUT_S = 10.0
"""Lockstep: give up when live slaves have not answered for this long."""


class ZenohBus:
    """A :class:`~controller.master.bus.Bus` over a zenoh session."""

    def __init__(self, session: zenoh.Session, keys: Keys, slave_count: int) -> None:
        self.session = session
        self.keys = keys
        self.slave_count = slave_count
        self.dropped = DropCounter("master")
        self.late_replies = 0
        self._inputs: dict[int, dict[int, InputFrame]] = {}
        self._awaited = 0
        self._condition = threading.Condition()
        self._last_frame: bytes | None = None
        self._frame_publisher = session.declare_publisher(keys.output_frame, express=True)
        self._telemetry_publisher = session.declare_publisher(keys.telemetry, express=True)
        self._event_publisher = session.declare_publisher(keys.events)
        self._slave_telemetry_publisher = session.declare_publisher(
            keys.slave_telemetry, express=True
        )
        self._subscribers = [
            session.declare_subscriber(keys.input_frames, self._on_input),
            session.declare_subscriber(keys.input_batches, self._on_input_batch),
        ]
        self._expected = {keys.slave_alive(s) for s in range(1, slave_count + 1)}
        self._expected.add(keys.plant_alive)
        self._seen: set[str] = set()
        self._lost: list[str] = []
        self._watch = PeerWatch(session, keys.all_alive, self._on_peer)

    # ------------------------------------------------------------- discovery

    def _on_peer(self, key: str, alive: bool) -> None:
        with self._condition:
            if alive:
                self._seen.add(key)
            elif key in self._expected and key in self._seen:
                self._lost.append(key)
            self._condition.notify_all()

    def wait_for_peers(self, timeout_s: float, stop) -> set[str]:
        """Wait for every slave's and the plant's token; return those still missing."""
        return self._watch.wait_for(self._expected, timeout_s, stop)

    def lost_peers(self) -> list[str]:
        with self._condition:
            return list(self._lost)

    def _live_slaves(self) -> set[int]:
        alive = self._watch.alive()
        return {s for s in range(1, self.slave_count + 1) if self.keys.slave_alive(s) in alive}

    # ------------------------------------------------------------ cyclic data

    def _on_input(self, sample: zenoh.Sample) -> None:
        try:
            inputs = InputFrame.decode(sample.payload.to_bytes())
            if trailing_number(str(sample.key_expr)) != inputs.slave:
                raise WireError(f"input of slave {inputs.slave} on {sample.key_expr}")
            self._check_slave(inputs.slave)
        except (WireError, ValueError) as error:
            self.dropped.drop("input frame", error)
            return
        self._store((inputs,))

    def _on_input_batch(self, sample: zenoh.Sample) -> None:
        try:
            batch = InputBatch.decode(sample.payload.to_bytes())
            if trailing_number(str(sample.key_expr)) != batch.frames[0].slave:
                raise WireError(f"batch from slave {batch.frames[0].slave} on {sample.key_expr}")
            for inputs in batch.frames:
                self._check_slave(inputs.slave)
        except (WireError, ValueError) as error:
            self.dropped.drop("input batch", error)
            return
        self._store(batch.frames)

    def _check_slave(self, slave: int) -> None:
        if not 1 <= slave <= self.slave_count:
            raise WireError(f"slave must be 1..{self.slave_count}, got {slave}")

    def _store(self, frames) -> None:
        with self._condition:
            cycle = frames[0].cycle
            if cycle < self._awaited:
                self.late_replies += 1
                return
            slot = self._inputs.setdefault(cycle, {})
            for inputs in frames:
                slot.setdefault(inputs.slave, inputs)
            if cycle == self._awaited and len(slot) >= self.slave_count:
                self._condition.notify_all()

    def send(self, frame: OutputFrame) -> None:
        payload = frame.encode()
        self._last_frame = payload
        self._frame_publisher.put(payload)

    def receive(self, cycle: int, deadline: float | None) -> dict[int, InputFrame]:
        with self._condition:
            self._awaited = cycle
            if deadline is None:
                self._wait_lockstep(cycle)
            for old in [c for c in self._inputs if c < cycle]:
                del self._inputs[old]
            replies = self._inputs.pop(cycle, {})
            self._awaited = cycle + 1
            return replies

    def _wait_lockstep(self, cycle: int) -> None:
        """Wait (condition held) until every live slave answered ``cycle``."""
        started = time.monotonic()
        last_send = started
        while True:
            slot = self._inputs.get(cycle, {})
            if len(slot) >= self.slave_count:
                return
            missing = self._live_slaves() - slot.keys()
            if not missing:
                return
            now = time.monotonic()
            if now - started > STALL_TIMEOUT_S:
                raise RigTimeoutError(
                    f"lockstep cycle {cycle}: slaves {sorted(missing)} have not answered "
                    f"for {STALL_TIMEOUT_S:.0f} s"
                )
            if now - last_send > RETRANSMIT_AFTER_S and self._last_frame is not None:
                self._frame_publisher.put(self._last_frame)
                last_send = now
            self._condition.wait(0.05)

    def publish_telemetry(self, payload: bytes) -> None:
        self._telemetry_publisher.put(payload)

    def publish_slave_telemetry(self, payload: bytes) -> None:
        self._slave_telemetry_publisher.put(payload)

    def publish_event(self, payload: bytes) -> None:
        self._event_publisher.put(payload)

    def inject(self, target: Target, request: FaultRequest, timeout_s: float) -> dict:
        return json_request(
            self.session, target_key(self.keys, target), request.to_json(), timeout_s
        )

    # ---------------------------------------------------------------- acyclic

    def mailbox(self, slave: int, request: MailboxRequest, timeout_s: float) -> MailboxResponse:
        replies = self.session.get(
            self.keys.mailbox(slave), payload=request.encode(), timeout=timeout_s
        )
        for reply in replies:
            if reply.ok is None:
                raise WireError(
                    f"slave {slave} refused the mailbox request: {reply.err.payload.to_string()}"
                )
            return MailboxResponse.decode(reply.ok.payload.to_bytes())
        raise RigTimeoutError(
            f"slave {slave} did not answer a {request.service.name} request within {timeout_s} s"
        )

    def sync_plant(self, cycle: int, timeout_s: float) -> None:
        replies = self.session.get(
            self.keys.plant_control,
            payload=json.dumps({"op": "sync", "cycle": cycle}),
            timeout=timeout_s,
        )
        for reply in replies:
            if reply.ok is not None and json.loads(reply.ok.payload.to_bytes()).get("ok"):
                return
        raise RigTimeoutError(f"the plant did not confirm the start at cycle {cycle}")

    def close(self) -> None:
        self._watch.close()
        for subscriber in self._subscribers:
            subscriber.undeclare()
        self._event_publisher.undeclare()
