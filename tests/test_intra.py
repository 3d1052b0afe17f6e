"""Intra-process delivery (ttb_nodes.intra): the bus on its own, and the one-process node set on the bus
against the same node set through DDS and the monolithic runner."""
import json
from collections import defaultdict

import pytest
from rclpy.serialization import deserialize_message, serialize_message

from conftest import entering_span_raw, quick_raw, scenario_from
from ttb_core.cosim.model import build_model
from ttb_core.cosim.runner import T_ACK, T_CONTROL, T_FORCES, run_monolithic
from ttb_msgs.msg import Control
from ttb_nodes.bag import mcap_file, read_recording
from ttb_nodes.intra import BusPublisher, IntraProcess
from ttb_nodes.launcher import run_node_set
from test_node_set import assert_recordings_equal


def raw_bag(bag) -> dict[str, list[bytes]]:
    """Every message of a bag as its CDR bytes, per topic, in file order."""
    from mcap.reader import make_reader
    out = defaultdict(list)
    with open(mcap_file(bag), "rb") as f:
        for _schema, channel, message in make_reader(f).iter_messages(log_time_order=False):
            out[channel.topic].append(bytes(message.data))
    return dict(out)


# the bus alone ------------------------------------------------------------------------------------------
def test_the_bus_delivers_first_in_first_out_with_what_each_subscription_expects():
    bus = IntraProcess()
    seen = []
    bus.add_subscription("/a", Control, lambda d: seen.append(("raw-a", d)), raw=True)
    bus.add_subscription("/a", Control, lambda m: seen.append(("obj-a", m)), raw=False)

    def relay(data):                         # a callback that publishes: its delivery queues behind the others
        seen.append(("raw-b", data))
        bus.publish("/a", Control(step=99, command=Control.DONE, reason="relayed"))

    bus.add_subscription("/b", Control, relay, raw=True)
    m1 = Control(step=1, command=Control.ABORT, reason="first")
    bus.publish("/b", serialize_message(m1))
    bus.publish("/a", m1)
    bus.publish("/nobody", m1)                # no subscriber on the bus: nothing queued
    assert len(bus.queue) == 3
    assert bus.drain(2) == 2 and len(bus.queue) == 3      # relay ran and queued two more
    assert bus.drain(100) == 3 and not bus.queue and bus.delivered == 5
    kinds = [k for k, _ in seen]
    assert kinds == ["raw-b", "raw-a", "obj-a", "raw-a", "obj-a"]
    assert seen[0][1] == serialize_message(m1) and seen[1][1] == serialize_message(m1)   # object -> CDR bytes
    assert seen[2][1] is m1                                                            # the object itself
    assert deserialize_message(seen[3][1], Control).reason == "relayed"
    assert isinstance(seen[4][1], Control) and seen[4][1].step == 99   # bytes -> object for a typed callback


class FakeDdsPublisher:
    def __init__(self, matched):
        self.matched, self.sent = matched, []

    def get_subscription_count(self):
        return self.matched

    def publish(self, msg):
        self.sent.append(msg)


@pytest.mark.parametrize("dds_subscribers", [0, 2])
def test_a_bus_publisher_hands_dds_only_what_has_subscribers_there(dds_subscribers):
    bus = IntraProcess()
    got = []
    bus.add_subscription("/t", Control, got.append, raw=True)
    dds = FakeDdsPublisher(dds_subscribers)
    p = BusPublisher(dds, "/t", bus)
    p.publish(b"\x00\x01\x00\x00abc")
    bus.drain(10)
    assert got == [b"\x00\x01\x00\x00abc"]
    assert dds.sent == ([b"\x00\x01\x00\x00abc"] if dds_subscribers else [])
    assert p.get_subscription_count() == 1 + dds_subscribers


# the node set on the bus and through DDS -----------------------------------------------------------------
@pytest.fixture(scope="module")
def both_deliveries(tmp_path_factory):
    sc = scenario_from(entering_span_raw(0.03))
    d = tmp_path_factory.mktemp("deliveries")
    runs = {k: run_node_set(sc, out=d / k, rerun="none", domain_id=40 + i, delivery=k)
            for i, k in enumerate(("intra", "dds"))}
    return sc, runs


def test_intra_and_dds_runs_equal_the_monolithic_run_and_record_the_same_bytes(both_deliveries):
    sc, runs = both_deliveries
    mono = run_monolithic(build_model(sc))
    for k, r in runs.items():
        assert r.ok and r.steps_done == 300 and r.delivery == k
        assert json.loads((r.out_dir / "run.json").read_text())["delivery"] == k
        assert_recordings_equal(read_recording(r.out_dir), mono)
    a, b = raw_bag(runs["intra"].out_dir), raw_bag(runs["dds"].out_dir)
    assert sorted(a) == sorted(b)
    for topic in a:
        if topic == T_ACK:       # the acks of one step may be recorded in another order: same set per step
            assert sorted(a[topic]) == sorted(b[topic])
        else:
            assert a[topic] == b[topic], topic
    assert len(a[T_ACK]) == 4 * 300 and a[T_CONTROL] == b[T_CONTROL]


def test_a_dds_subscriber_outside_the_bus_receives_every_message_the_bag_holds(tmp_path, domain_id):
    """A node that is not on the bus (as one in another process) gets the forces through DDS, byte for byte."""
    from rclpy.node import Node

    from ttb_nodes.base import QOS
    from ttb_msgs.msg import ContactForces

    raw = quick_raw()
    raw["duration_s"] = 0.01
    sc = scenario_from(raw)
    got = []

    def observer(ctx):
        node = Node("forces_observer", context=ctx)
        node.create_subscription(ContactForces, T_FORCES, got.append, QOS, raw=True)
        return node

    r = run_node_set(sc, out=tmp_path / "observed", rerun="none", domain_id=domain_id, observers=[observer])
    assert r.ok and r.delivery == "intra" and r.steps_done == 100
    assert got == raw_bag(r.out_dir)[T_FORCES]


def test_delivery_is_checked():
    sc = scenario_from(quick_raw())
    with pytest.raises(ValueError, match="delivery = 'shm': expected 'intra' or 'dds'"):
        run_node_set(sc, out="/nonexistent/never", delivery="shm")
    with pytest.raises(ValueError, match="delivery = 'intra' needs processes = 'one'"):
        run_node_set(sc, out="/nonexistent/never", processes="per-node", delivery="intra")
