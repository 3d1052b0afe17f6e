"""The direct CDR codec against rclpy's own serialisation, in both directions."""
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from conftest import quick_raw, scenario_from
from ttb_core.cosim import interface as core
from ttb_core.cosim.model import build_model
from ttb_nodes import cdr, convert


def sample_messages():
    m = build_model(scenario_from(quick_raw()), 0.01)
    rng = np.random.default_rng(7)
    ws = m.vehicle.wheelsets()
    ws = core.WheelsetStates(step=12345, t=1.2345, **{k: rng.normal(size=4) for k in ws.ARRAYS})
    rs = m.track_bridge.rails(m.vehicle.wheelsets())
    f, p, _ = m.contact.solve(m.vehicle.wheelsets(), rs)
    patches = core.ContactPatches(step=3, t=3e-4, **{k: (np.arange(3, dtype=d) if d != np.float64 else rng.normal(size=3))
                                                     for k, d in core.ContactPatches.ARRAYS.items()})
    empty = core.ContactPatches.zeros(7, 7e-4, 0)
    flags = core.ContactForces.zeros(9, 9e-4, 8, fz=rng.normal(size=8), n_patches=np.arange(8, dtype=np.uint8),
                                     flags=np.array([0, 1, 2, 3, 0, 1, 0, 255], np.uint8))
    return [ws, rs, f, p, patches, empty, flags]


@pytest.mark.parametrize("obj", sample_messages(), ids=lambda o: f"{type(o).__name__}-{o.step}")
def test_our_bytes_decode_with_rclpy_and_rclpy_bytes_decode_with_ours(obj):
    dt_ns = 100_000
    ros_type = convert.ROS_TYPE[type(obj)]
    # ours -> rclpy
    msg = deserialize_message(cdr.encode(obj, dt_ns), ros_type)
    assert msg.step == obj.step and msg.stamp.sec * 10**9 + msg.stamp.nanosec == obj.step * dt_ns
    for name, dtype in obj.ARRAYS.items():
        np.testing.assert_array_equal(np.frombuffer(getattr(msg, name), dtype=dtype), getattr(obj, name))
    # rclpy -> ours
    back = cdr.decode(type(obj), serialize_message(convert.to_msg(obj, dt_ns)), dt_ns / 1e9)
    assert back.step == obj.step
    for name, dtype in obj.ARRAYS.items():
        got = getattr(back, name)
        assert got.dtype == np.dtype(dtype)
        assert np.array_equal(got.view(np.uint8), np.ascontiguousarray(getattr(obj, name), dtype).view(np.uint8))
    assert cdr.head(cdr.encode(obj, dt_ns)) == (obj.step, obj.step * dt_ns)


def test_truncated_or_foreign_payloads_are_refused():
    obj = sample_messages()[0]
    data = cdr.encode(obj, 100_000)
    with pytest.raises(cdr.CdrError, match="runs past the payload|ends before field"):
        cdr.decode(core.WheelsetStates, data[:-9], 1e-4)
    with pytest.raises(cdr.CdrError, match="encapsulation"):
        cdr.decode(core.WheelsetStates, b"\x01\x00" + data[2:], 1e-4)


def test_monitor_ack_and_step_encoders_match_rclpy():
    from ttb_msgs.msg import Ack, Monitor, Step

    for source, names in (("vehicle", ("car0_body_z_m", "a", "bc")), ("track_bridge", ("beam_mid_z_m",)), ("x", ())):
        mon = core.Monitor(41, 41e-4, source, names, np.arange(len(names), dtype=float) * 0.5 + 1e-3)
        m = deserialize_message(cdr.MonitorEncoder(source, names).encode(mon, 100_000), Monitor)
        assert (m.step, m.source, tuple(m.names)) == (41, source, names)
        assert m.stamp.sec * 10**9 + m.stamp.nanosec == 41 * 100_000
        np.testing.assert_array_equal(np.frombuffer(m.values), mon.values)
        rcl = serialize_message(convert.monitor_to_msg(mon, 100_000))
        assert deserialize_message(rcl, Monitor).values.tolist() == m.values.tolist()
    for node in ("vehicle", "track_bridge", "c", "logger"):
        for step, events in ((0, 0), (123456, 3), (2**64 - 1, 0)):
            data = cdr.AckEncoder(node).encode(step, 100_000, events)
            a = deserialize_message(data, Ack)
            assert (a.step, a.events, a.node) == (step, events, node)
            assert cdr.ack_fields(data) == (step, events, node)
            assert cdr.ack_fields(serialize_message(a)) == (step, events, node)
    s = deserialize_message(cdr.encode_step(77, 100_000, 1e-4), Step)
    assert (s.step, s.stamp.sec * 10**9 + s.stamp.nanosec, s.dt_s) == (77, 7_700_000, 1e-4)


def test_clock_control_and_event_encoders_match_rclpy_with_zero_padding():
    from rosgraph_msgs.msg import Clock
    from ttb_msgs.msg import Control, Event

    for ns in (0, 999_999_999, 7_626_300_000):
        c = deserialize_message(cdr.encode_clock(ns), Clock)
        assert c.clock.sec * 10**9 + c.clock.nanosec == ns
        assert len(cdr.encode_clock(ns)) == len(serialize_message(c))
    for step, command, reason in ((600, Control.DONE, ""), (50, Control.ABORT, "step 50: node 'contact' is silent"),
                                  (3, Control.ABORT, "é ünïcode")):
        data = cdr.encode_control(step, 100_000, command, reason)
        m = deserialize_message(data, Control)
        assert (m.step, m.stamp.sec * 10**9 + m.stamp.nanosec, m.command, m.reason) == \
            (step, step * 100_000, command, reason)
        assert len(data) == len(serialize_message(m))
        assert data[21:24] == b"\x00\x00\x00"                   # the padding after `command` is zeros
    for src, code, index, text in (("contact", "loss_of_contact", 5, "wheel 5 lost contact"), ("c", "", -1, ""),
                                   ("contact", "flange_climb", 63, "Y/Q = 0.912 > Nadal limit 0.801")):
        e = core.Event(17, 17e-4, core.Event.WARNING, src, code, index, text)
        data = cdr.encode_event(e, 100_000)
        m = deserialize_message(data, Event)
        assert (m.step, m.severity, m.source, m.code, m.index, m.text) == (17, e.severity, src, code, index, text)
        assert m.stamp.sec * 10**9 + m.stamp.nanosec == 17 * 100_000
        assert len(data) == len(serialize_message(convert.event_to_msg(e, 100_000)))
