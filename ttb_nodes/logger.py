"""The logger node: records every message of every topic into a rosbag2/MCAP bag and feeds the Rerun view.

Ports: in every topic of the run (raw CDR subscriptions, written as received); out /ttb/ack.
Step bookkeeping without deserialising: every ttb message starts with ``uint64 step`` and
``builtin_interfaces/Time stamp``, so after the 4-byte CDR encapsulation header (little endian, 0x0001)
bytes 4..12 hold the step and 12..20 the stamp (sec, nanosec). The logger acknowledges step k only when it
has written every message of step k: one per data topic, the acknowledgements of vehicle, track_bridge and
contact, as many events as they announced, and /clock on its decimated steps. Its own acknowledgement is
serialised and written into the bag by itself, so the bag holds the complete protocol in order.
The ready handshakes (step 2^64 - 1) are start-up chatter and are not recorded.
"""
from __future__ import annotations

import struct
from functools import partial
from time import perf_counter

import numpy as np
from rclpy.serialization import deserialize_message

from ttb_core.cosim.runner import (T_ACK, T_CLOCK, T_CONTROL, T_EVENTS, T_FORCES, T_PATCHES, T_RAILS, T_STEP,
                                   T_TRACK_MONITOR, T_VEHICLE_MONITOR, T_WHEELSETS)
from ttb_core.cosim.interface import ContactForces as CoreForces
from ttb_msgs.msg import Control, Monitor

from . import cdr
from .base import LockstepNode
from .topology import LOGGER, READY_STEP, TOPICS, subscribed_by, type_name

_CDR_LE = b"\x00\x01"
_CLOCK = struct.Struct("<iI")            # rosgraph_msgs/Clock: clock.sec, clock.nanosec at offset 4
ONCE_PER_STEP = (T_STEP, T_WHEELSETS, T_RAILS, T_FORCES, T_PATCHES, T_VEHICLE_MONITOR, T_TRACK_MONITOR)
PEERS = ("vehicle", "track_bridge", "contact")
_STREAMED = (T_FORCES, T_VEHICLE_MONITOR, T_TRACK_MONITOR)


class ProtocolError(RuntimeError):
    """A message that breaks the lock-step protocol (wrong step, unknown encoding)."""


def cdr_head(data: bytes) -> tuple[int, int]:
    """(step, stamp in ns) of a serialised ttb message."""
    if data[:2] != _CDR_LE:
        raise ProtocolError(f"unexpected CDR encapsulation {data[:2]!r} (expected little endian 0x0001)")
    return cdr.head(data)


def cdr_ack(data: bytes) -> tuple[int, str]:
    """(events, node) of a serialised ttb_msgs/Ack."""
    return cdr.ack_fields(data)[1:]


class LoggerNode(LockstepNode):
    role = LOGGER

    def __init__(self, dt_ns: int, bag, rerun=None, clock_every: int = 10, rerun_every: int = 10, context=None):
        super().__init__(dt_ns, context=context)
        self.bag = bag
        self._rerun_stream = rerun
        self.rerun = rerun if rerun is not None and rerun.enabled else None   # no decoding when there is no view
        self.clock_every, self.rerun_every = clock_every, rerun_every
        for topic in subscribed_by(LOGGER):
            self.sub(topic, partial(self.on_raw, topic), raw=True)
        self.step = 0
        self._reset()

    @staticmethod
    def bag_topics() -> dict[str, str]:
        """Every topic of the run with its type name (the logger records them all)."""
        return {t: type_name(typ) for t, (typ, _, _) in TOPICS.items()}

    def _reset(self) -> None:
        """Start step self.step: expect one message per data topic, three peer acks and /clock if due;
        each peer ack raises the expectation by the events it announces."""
        self.acks: set[str] = set()
        self.expected = len(ONCE_PER_STEP) + len(PEERS) + (1 if self.step % self.clock_every == 0 else 0)
        self.received = 0

    def on_raw(self, topic: str, data: bytes) -> None:
        t0 = perf_counter()
        try:
            self._on_raw(topic, data)
        finally:
            self.busy_s["io"] += perf_counter() - t0

    def _on_raw(self, topic: str, data: bytes) -> None:
        if self.bag.closed:
            return
        if topic == T_CLOCK:
            sec, nsec = _CLOCK.unpack_from(data, 4)
            t_ns = sec * 1_000_000_000 + nsec
            self.bag.write(topic, t_ns, data)
        else:
            step, t_ns = cdr_head(data)
            if topic == T_ACK:
                events, node = cdr_ack(data)
                if step == READY_STEP or node == LOGGER:
                    return
                self._check(topic, step)
                if node in self.acks:
                    raise ProtocolError(f"logger: second acknowledgement of step {step} from {node!r}")
                self.acks.add(node)
                self.expected += events
            elif topic == T_CONTROL:
                self.bag.write(topic, t_ns, data)
                self._on_control(deserialize_message(data, Control))
                return
            else:
                self._check(topic, step)
            self.started = True
            self.bag.write(topic, t_ns, data)
            if self.rerun is not None and step % self.rerun_every == 0 and topic in _STREAMED:
                self._stream(topic, step, data)
        self.received += 1
        # complete when every peer ack is in (they announce the events) and the count matches: events may
        # arrive before the contact's ack, so the count alone can match too early
        if self.received == self.expected and len(self.acks) == len(PEERS):
            self._ack_step()

    def _check(self, topic: str, step: int) -> None:
        if step != self.step:
            raise ProtocolError(f"logger: {topic} for step {step} while recording step {self.step}")

    def _ack_step(self) -> None:
        """Everything of this step is in the bag: record our own acknowledgement, publish it, next step."""
        self.bag.write(T_ACK, self.step * self.dt_ns, self.send_ack(self.step))
        self.step += 1
        self._reset()

    def _stream(self, topic: str, step: int, data: bytes) -> None:
        """Decimated live view: wheel forces and the two monitors."""
        t = step * self.dt
        if topic == T_FORCES:
            fz = cdr.decode(CoreForces, data, self.dt).fz
            self.rerun.add("contact", t, [f"w{i}_fz_n" for i in range(fz.size)], fz)
        elif topic in (T_VEHICLE_MONITOR, T_TRACK_MONITOR):
            m = deserialize_message(data, Monitor)
            self.rerun.add(m.source, t, m.names, np.frombuffer(m.values))

    def _on_control(self, msg: Control) -> None:
        super()._on_control(msg)
        self.close()

    def close(self) -> None:
        """Close the bag and the Rerun stream (idempotent); the bag is readable after this."""
        self.bag.close()
        if self._rerun_stream is not None:
            self._rerun_stream.close()
