"""Intra-process delivery: the nodes of one process hand each other their serialised messages directly.

The one-process layout runs all five nodes in one process. Through DDS every message of a step costs a
DataWriter write with a copy per same-process reader, a listener call, an executor event and a take: 24
deliveries a step, about 10-15 us each with these wheels (docs/benchmarks.md). Like rclcpp's intra-process communication
(``use_intra_process_comms``), the nodes of one rclpy ``Context`` can instead share an :class:`IntraProcess`
bus:

- a publication is queued for every same-process subscriber of its topic, in publication order, and handed
  to DDS only when DDS has matched subscribers (a node or tool in another process: ``ros2 topic echo``, a
  ``use_sim_time`` observer);
- a subscription of a node on the bus is registered on the bus only (no DDS reader), so nothing reaches
  it twice;
- the launcher's spin loop drains the queue first-in first-out, and spins the DDS executor between batches.

The messages are the same CDR bytes DDS would carry (the logger records them unchanged), every callback runs
with the same argument it would get from DDS (bytes for raw subscriptions, a message object otherwise), and
the order of the callbacks is the order of the publications that caused them. The physics does not depend on
the transport: each subsystem call waits for its inputs of the same step either way, so a run is bit-identical
to the monolithic runner and to a DDS run (tested).
"""
from __future__ import annotations

from collections import deque
from weakref import WeakKeyDictionary

from rclpy.serialization import deserialize_message, serialize_message

_BUSES: WeakKeyDictionary = WeakKeyDictionary()       # rclpy Context -> IntraProcess


class IntraProcess:
    """The topics of one process: subscribers per topic and the FIFO of pending deliveries."""

    def __init__(self):
        self.subscribers: dict[str, list[tuple[object, bool, type]]] = {}   # topic: [(callback, raw, type)]
        self.publishers: dict[str, int] = {}
        self.queue: deque = deque()
        self.delivered = 0

    # endpoints -------------------------------------------------------------------------------------
    def add_publisher(self, topic: str) -> None:
        self.publishers[topic] = self.publishers.get(topic, 0) + 1

    def add_subscription(self, topic: str, msg_type: type, callback, raw: bool) -> None:
        self.subscribers.setdefault(topic, []).append((callback, raw, msg_type))

    def subscription_count(self, topic: str) -> int:
        return len(self.subscribers.get(topic, ()))

    def publisher_count(self, topic: str) -> int:
        return self.publishers.get(topic, 0)

    # delivery ----------------------------------------------------------------------------------------
    def publish(self, topic: str, msg) -> None:
        """Queue ``msg`` (CDR bytes or a message object) for every subscriber of ``topic`` on this bus."""
        subs = self.subscribers.get(topic)
        if not subs:
            return
        data = obj = None
        if isinstance(msg, bytes):
            data = msg
        else:
            obj = msg
        q = self.queue
        for callback, raw, msg_type in subs:
            if raw:
                if data is None:
                    data = serialize_message(obj)
                q.append((callback, data))
            else:
                if obj is None:
                    obj = deserialize_message(data, msg_type)
                q.append((callback, obj))

    def drain(self, max_deliveries: int) -> int:
        """Run up to ``max_deliveries`` queued callbacks in order (each may queue more); returns how many ran."""
        q = self.queue
        n = 0
        while q and n < max_deliveries:
            callback, arg = q.popleft()
            callback(arg)
            n += 1
        self.delivered += n
        return n


def attach(context) -> IntraProcess:
    """Give ``context`` an intra-process bus (the nodes created in it afterwards use it); returns it."""
    bus = IntraProcess()
    _BUSES[context] = bus
    return bus


def bus_of(context) -> IntraProcess | None:
    """The bus of ``context`` (None: the nodes of this context talk through DDS only)."""
    return _BUSES.get(context) if context is not None else None


class BusPublisher:
    """An rclpy publisher whose publications also go to the same-process subscribers on a bus.

    DDS gets a publication only while it has matched subscribers (all of them are in other processes:
    the subscribers on the bus have no DDS reader)."""

    def __init__(self, publisher, topic: str, bus: IntraProcess):
        self.publisher, self.topic, self.bus = publisher, topic, bus

    def publish(self, msg) -> None:
        self.bus.publish(self.topic, msg)
        p = self.publisher
        if p.get_subscription_count():
            p.publish(msg)

    def get_subscription_count(self) -> int:
        """Matched subscribers: on the bus and through DDS."""
        return self.bus.subscription_count(self.topic) + self.publisher.get_subscription_count()

    def __getattr__(self, name):
        return getattr(self.publisher, name)
