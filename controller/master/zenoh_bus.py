"""The master's bus over zenoh: output frames out, input frames in, mailbox queries."""

from __future__ import annotations

import json
import threading
import time

import zenoh

from contract.errors import BringUpError, RigTimeoutError, WireError
from contract.fault_request import FaultRequest, Target, target_key
from contract.inbox import Inbox
from contract.json_request import json_request
from contract.keys import Keys, trailing_number, trailing_run
from contract.process import DropCounter, PeerWatch
from contract.wire import (
    InputBatch,
    InputFrame,
    MailboxRequest,
    MailboxResponse,
    MessageType,
    OutputFrame,
)
from controller.master.bus import ReplyStatistics
from controller.master.recent_values import RecentValues

RETRANSMIT_AFTER_S = 0.25
"""Lockstep: resend a frame whose replies have not all come after this long. Replies
are cached by the drives, so a resent frame is answered identically."""

STALL_TIMEOUT_S = 10.0
"""Lockstep: give up when live slaves have not answered for this long."""


class ZenohBus:
    """A :class:`~controller.master.bus.Bus` over a zenoh session.

    The slaves' replies (one :class:`~contract.wire.InputFrame` per slave, or one
    :class:`~contract.wire.InputBatch` per drive host) come into one
    :class:`~contract.inbox.Inbox` that the master's loop reads itself: in realtime it
    takes what has come at the start of each cycle, never waiting; in lockstep it waits
    until every live slave has answered.
    """

    telemetry_wanted = True
    """The dashboard, the recorder and ``hil status`` read it."""

    def __init__(self, session: zenoh.Session, keys: Keys, slave_count: int) -> None:
        self.session = session
        self.keys = keys
        self.slave_count = slave_count
        self.dropped = DropCounter("master")
        self._replies_taken = 0
        self._late_replies = 0
        self._delay_cycles = RecentValues()
        self._inputs: dict[int, dict[int, InputFrame]] = {}
        self._awaited = 0
        self._lock = threading.Lock()
        self._last_frame: bytes | None = None
        self._frame_publisher = session.declare_publisher(keys.output_frame, express=True)
        self._telemetry_publisher = session.declare_publisher(keys.telemetry, express=True)
        self._event_publisher = session.declare_publisher(keys.events)
        self._slave_telemetry_publisher = session.declare_publisher(
            keys.slave_telemetry, express=True
        )
        self._inbox = Inbox(session, keys.all_inputs, wake_key=keys.inputs_wake)
        self._expected = {keys.slave_alive(s) for s in range(1, slave_count + 1)}
        self._expected.add(keys.plant_alive)
        self._seen: set[str] = set()
        self._lost: list[str] = []
        self._watch = PeerWatch(session, keys.all_alive, self._on_peer)

    def wake(self) -> None:
        """End a lockstep wait for replies, so that the loop looks at its state again."""
        self._inbox.wake()

    # ------------------------------------------------------------- discovery

    def _on_peer(self, key: str, alive: bool) -> None:
        with self._lock:
            if alive:
                self._seen.add(key)
            elif key in self._expected and key in self._seen:
                self._lost.append(key)
        # A lockstep wait for a slave that just died must end now, not at its timeout.
        self._inbox.wake()

    def wait_for_peers(self, timeout_s: float, stop) -> set[str]:
        """Wait for every slave's and the plant's token; return those still missing."""
        return self._watch.wait_for(self._expected, timeout_s, stop)

    def lost_peers(self) -> list[str]:
        with self._lock:
            return list(self._lost)

    def _live_slaves(self) -> set[int]:
        alive = self._watch.alive()
        return {s for s in range(1, self.slave_count + 1) if self.keys.slave_alive(s) in alive}

    # ------------------------------------------------------------ cyclic data

    def _take(self, sample: zenoh.Sample) -> None:
        """File one reply (frame or batch) by its cycle, or count and drop it."""
        payload = sample.payload.to_bytes()
        # Byte 3 of the header names the message type (contract.wire).
        batched = len(payload) > 3 and payload[3] == MessageType.INPUT_BATCH
        what = "input batch" if batched else "input frame"
        try:
            frames = InputBatch.decode(payload).frames if batched else (InputFrame.decode(payload),)
            key = str(sample.key_expr)
            # The key is what the access control checked: a frame's slave, a batch's run.
            slaves = [inputs.slave for inputs in frames]
            if slaves != list(trailing_run(key) if batched else (trailing_number(key),)):
                raise WireError(f"{what} of slaves {slaves} on {key}")
            for inputs in frames:
                self._check_slave(inputs.slave)
        except (WireError, ValueError) as error:
            self.dropped.drop(what, error)
            return
        cycle = frames[0].cycle
        # Taken at the start of cycle awaited + 1 (realtime), or while waiting for it; a
        # batch's frames share one delay, so one value per message.
        self._delay_cycles.append(max(0, self._awaited + 1 - cycle))
        self._replies_taken += len(frames)
        if cycle < self._awaited:
            self._late_replies += len(frames)
            return
        slot = self._inputs.setdefault(cycle, {})
        for inputs in frames:
            held = slot.setdefault(inputs.slave, inputs)
            # A repeat is a drive answering a resent frame (the same bytes); another frame
            # for a slot already held can only be a fault or a forgery: the first stands.
            if held is not inputs and held != inputs:
                self.dropped.drop(
                    "second input frame",
                    f"slave {inputs.slave}, cycle {cycle}, on {sample.key_expr}: another "
                    "frame than the one taken (the first is kept)",
                )

    def reply_statistics(self) -> ReplyStatistics:
        return ReplyStatistics(
            self._replies_taken, self._late_replies, self._delay_cycles.values().copy()
        )

    def _check_slave(self, slave: int) -> None:
        if not 1 <= slave <= self.slave_count:
            raise WireError(f"slave must be 1..{self.slave_count}, got {slave}")

    def _take_arrived(self) -> None:
        while (sample := self._inbox.take()) is not None:
            self._take(sample)

    def send(self, frame: OutputFrame) -> None:
        payload = frame.encode()
        self._last_frame = payload
        self._frame_publisher.put(payload)

    def receive(self, cycle: int, deadline: float | None) -> dict[int, InputFrame]:
        self._awaited = cycle
        self._take_arrived()
        if deadline is None:
            self._wait_lockstep(cycle)
        for old in [c for c in self._inputs if c < cycle]:
            del self._inputs[old]
        replies = self._inputs.pop(cycle, {})
        self._awaited = cycle + 1
        return replies

    def _wait_lockstep(self, cycle: int) -> None:
        """Wait until every live slave answered ``cycle``."""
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
            sample = self._inbox.wait(RETRANSMIT_AFTER_S)
            if sample is not None:
                self._take(sample)
                self._take_arrived()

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

    def sync_plant(self, cycle: int, timeout_s: float, profile: str | None = None) -> None:
        request: dict = {"op": "sync", "cycle": cycle}
        if profile is not None:
            request["profile"] = profile
        replies = self.session.get(
            self.keys.plant_control, payload=json.dumps(request), timeout=timeout_s
        )
        for reply in replies:
            if reply.ok is None:
                continue
            answer = json.loads(reply.ok.payload.to_bytes())
            if answer.get("ok"):
                return
            raise BringUpError(f"the plant refused the start: {answer.get('error')}")
        raise RigTimeoutError(f"the plant did not confirm the start at cycle {cycle}")

    def close(self) -> None:
        self._watch.close()
        self._inbox.close()
        self._event_publisher.undeclare()
