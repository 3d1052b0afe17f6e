"""What every lock-step node shares: QoS, endpoints from the topology, the ready handshake, run control."""
from __future__ import annotations

import time

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ttb_core.cosim.runner import T_ACK, T_CONTROL
from ttb_msgs.msg import Control

from . import cdr
from .intra import BusPublisher, bus_of
from .topology import ACKING_NODES, READY_STEP, TOPICS

# Reliable, volatile; the lock-step keeps at most one message per topic in flight, depth is a margin.
QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=100,
                 durability=DurabilityPolicy.VOLATILE)
READY_PERIOD_S = 0.05


class LockstepNode(Node):
    """A node of the run. Subclasses create their endpoints with :meth:`pub` / :meth:`sub`."""

    role: str = ""

    def __init__(self, dt_ns: int, node_name: str | None = None, context=None):
        super().__init__(node_name or self.role, context=context)
        self.bus = bus_of(context)           # same-process delivery (ttb_nodes.intra), None: DDS only
        self.dt_ns = dt_ns
        self.dt = dt_ns / 1e9                # the same float as Scenario.dt
        self._pubs: dict[str, object] = {}
        self._subs: dict[str, object] = {}
        self.started = False                 # set by the first lock-step message
        self.finished: Control | None = None
        self.error: BaseException | None = None
        self._last_ready = 0.0
        # wall time spent in this node's callbacks: "physics" in the ttb_core subsystem calls, "io" in message
        # decoding / encoding / publishing / bag writing (the rest of a run's wall time is the middleware)
        self.busy_s = {"physics": 0.0, "io": 0.0}
        if self.role in ACKING_NODES:
            self.ack_pub = self.pub(T_ACK)
            self._ack = cdr.AckEncoder(self.role)
        if self.role != "logger":                # the logger records /ttb/control raw and closes itself
            self.sub(T_CONTROL, self._on_control)

    # endpoints -------------------------------------------------------------------------------------
    def pub(self, topic: str):
        p = self.create_publisher(TOPICS[topic][0], topic, QOS)
        if self.bus is not None:
            self.bus.add_publisher(topic)
            p = BusPublisher(p, topic, self.bus)
        self._pubs[topic] = p
        return p

    def sub(self, topic: str, callback, raw: bool = False):
        """Subscribe through DDS, or on the bus only when this node has one (no DDS reader then)."""
        if self.bus is not None:
            self.bus.add_subscription(topic, TOPICS[topic][0], callback, raw)
            self._subs[topic] = None
            return None
        s = self.create_subscription(TOPICS[topic][0], topic, callback, QOS, raw=raw)
        self._subs[topic] = s
        return s

    def matched(self) -> bool:
        """Every publisher sees all its subscribers and every subscription all its publishers."""
        for topic, p in self._pubs.items():
            if p.get_subscription_count() < len(TOPICS[topic][2]):
                return False
        for topic, s in self._subs.items():
            n = self.bus.publisher_count(topic) if s is None else s.get_publisher_count()
            if n < len(TOPICS[topic][1]):
                return False
        return True

    # handshake and control -------------------------------------------------------------------------
    def poll(self) -> None:
        """Called by the spin loop: repeat the ready handshake until the run starts."""
        if self.started or self.role not in ACKING_NODES:
            return
        now = time.monotonic()
        if now - self._last_ready >= READY_PERIOD_S and self.matched():
            self._last_ready = now
            self.ack_pub.publish(self._ack.encode(READY_STEP, self.dt_ns))

    def send_ack(self, step: int, events: int = 0) -> bytes:
        """Publish this node's acknowledgement of ``step``; returns its serialised bytes."""
        data = self._ack.encode(step, self.dt_ns, events)
        self.ack_pub.publish(data)
        return data

    def _time(self, t0: float, t1: float, t2: float) -> None:
        """Book a callback: t0..t1 and t2..now message work, t1..t2 the subsystem's physics."""
        t3 = time.perf_counter()
        self.busy_s["physics"] += t2 - t1
        self.busy_s["io"] += (t1 - t0) + (t3 - t2)

    def _on_control(self, msg: Control) -> None:
        self.finished = msg
