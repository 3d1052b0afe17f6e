"""The ROS 2 node set, spun in-process by pytest: bit-identity with the monolithic runner, the bag, faults."""
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import entering_span_raw, quick_raw, scenario_from
from ttb_core.cosim.model import build_model
from ttb_core.cosim.runner import (DATA_TOPICS, T_ACK, T_CLOCK, T_CONTROL, T_EVENTS, T_STEP, T_WHEELSETS,
                                   run_monolithic)
from ttb_nodes.bag import read_recording
from ttb_nodes.launcher import RunError, run_node_set
from ttb_nodes.subsystem_nodes import ContactNode

PER_STEP = (T_STEP, *DATA_TOPICS)


def assert_recordings_equal(a, b):
    """Every recorded array of every topic identical: same dtype, same bits."""
    aa, bb = a.arrays(), b.arrays()
    assert sorted(aa) == sorted(bb)
    for topic in bb:
        assert sorted(aa[topic]) == sorted(bb[topic]), topic
        for k in bb[topic]:
            x, y = aa[topic][k], bb[topic][k]
            assert x.dtype == y.dtype and x.shape == y.shape, (topic, k)
            assert np.array_equal(x.view(np.uint8), y.view(np.uint8)), (topic, k)
    assert [vars(e) for e in a.events] == [vars(e) for e in b.events]


@pytest.fixture(scope="module")
def one_process_run(tmp_path_factory):
    """One node-set run of the short scenario, shared by the bag tests."""
    sc = scenario_from(entering_span_raw())
    out = tmp_path_factory.mktemp("runs") / "one"
    r = run_node_set(sc, out=out, processes="one", rerun="save", domain_id=31)
    return sc, r


def test_one_process_node_set_equals_the_monolithic_run_bit_for_bit(one_process_run):
    sc, r = one_process_run
    assert r.ok and r.steps_done == r.n_steps == 600
    mono = run_monolithic(build_model(sc))
    assert_recordings_equal(read_recording(r.out_dir), mono)
    # the run is not trivial: the wheel loads vary as the car enters the span over the irregularity
    fz = mono.arrays()["/ttb/contact_forces"]["fz"]
    assert fz.max() - fz.min() > 1e3


def test_bag_reads_back_with_rosbags_dir_and_bare_mcap(one_process_run):
    from rosbags.highlevel import AnyReader

    sc, r = one_process_run
    n = r.n_steps
    mono = run_monolithic(build_model(sc)).arrays()
    mcap = next(r.out_dir.glob("*.mcap"))
    for path in (r.out_dir, mcap):
        with AnyReader([path]) as reader:
            counts = {c.topic: 0 for c in reader.connections}
            steps = {t: [] for t in PER_STEP}
            fz, clock_ns, acks = [], [], {}
            for conn, t_ns, raw in reader.messages():
                counts[conn.topic] += 1
                if conn.topic in (T_CLOCK, T_CONTROL):
                    if conn.topic == T_CLOCK:
                        msg = reader.deserialize(raw, conn.msgtype)
                        clock_ns.append(msg.clock.sec * 10**9 + msg.clock.nanosec)
                    continue
                msg = reader.deserialize(raw, conn.msgtype)
                assert t_ns == msg.stamp.sec * 10**9 + msg.stamp.nanosec == msg.step * sc.dt_ns
                if conn.topic in steps:
                    steps[conn.topic].append(msg.step)
                if conn.topic == "/ttb/contact_forces":
                    fz.append(msg.fz)
                if conn.topic == T_ACK:
                    acks.setdefault(msg.node, []).append(msg.step)
        for topic in PER_STEP:
            assert counts[topic] == n, topic
            assert steps[topic] == list(range(n)), topic          # contiguous, in order
        assert counts[T_ACK] == 4 * n
        assert sorted(acks) == ["contact", "logger", "track_bridge", "vehicle"]
        assert all(v == list(range(n)) for v in acks.values())
        assert counts[T_CLOCK] == n // 10 and clock_ns == [k * sc.dt_ns for k in range(0, n, 10)]
        assert counts[T_CONTROL] == 1 and counts[T_EVENTS] == 0
        np.testing.assert_array_equal(np.concatenate(fz), mono["/ttb/contact_forces"]["fz"])


def test_rerun_mcap_check_finds_no_problem(one_process_run):
    _, r = one_process_run
    rerun = Path(sys.executable).with_name("rerun")
    out = subprocess.run([str(rerun), "mcap", "check", str(next(r.out_dir.glob("*.mcap")))],
                         capture_output=True, text=True, timeout=120)
    text = out.stdout + out.stderr
    assert out.returncode == 0 and "PROBLEM" not in text.upper(), text   # the tool exits 0 even on problems
    assert text.strip(), "rerun mcap check printed nothing"


def test_live_rerun_recording_holds_the_decimated_channels(one_process_run):
    from rerun.chunk import RrdReader

    sc, r = one_process_run
    assert r.rrd_path is not None and r.rrd_path.is_file()
    mono = run_monolithic(build_model(sc))
    expected = mono.channel("/ttb/track_bridge_monitor", "beam_mid_z_m")[::sc.section("logging")["rerun_every_steps"]]
    got = []
    for chunk in RrdReader(r.rrd_path).stream():
        rb = chunk.to_record_batch()
        if "track_bridge/beam_mid_z_m" in str(rb.schema.metadata) or "beam_mid_z_m" in str(rb.schema):
            for col in rb.column_names:
                if col.endswith("Scalars:scalars") or col.endswith(":scalars"):
                    got += [float(np.asarray(v).ravel()[0]) for v in rb.column(col).to_pylist() if v is not None]
    np.testing.assert_array_equal(np.array(got), expected)


class SilentContactNode(ContactNode):
    """A contact node that hangs after step 49: it stops answering (nothing published, no ack)."""

    def _try_solve(self):
        if self._wheelsets is not None and self._wheelsets.step >= 50:
            return
        super()._try_solve()


def test_a_hung_node_aborts_the_run_within_the_deadline_naming_it(tmp_path, domain_id):
    raw = quick_raw()
    raw["logging"]["deadline_s"] = 1.0
    raw["duration_s"] = 0.05
    sc = scenario_from(raw)
    factories = {"contact": lambda model, dt_ns, ctx: SilentContactNode(model.contact, dt_ns, context=ctx)}
    r = run_node_set(sc, out=tmp_path / "hung", rerun="none", domain_id=domain_id, factories=factories)
    assert not r.ok and r.steps_done == 50
    assert r.aborted.startswith("step 50: node 'contact' is silent: no /ttb/contact_forces for step 50 within 1 s")
    assert "waiting on it: logger, track_bridge, vehicle" in r.aborted
    doc = json.loads((r.out_dir / "run.json").read_text())
    assert doc["aborted"] == r.aborted and doc["steps_done"] == 50 and doc["n_steps"] == 500
    rec = read_recording(r.out_dir)                       # the bag written so far stays readable
    assert rec.arrays()[T_WHEELSETS]["step"].tolist() == list(range(51))
    assert rec.arrays()["/ttb/contact_forces"]["step"].tolist() == list(range(50))


def test_a_killed_node_process_aborts_the_run_naming_it(tmp_path, domain_id):
    raw = quick_raw()
    raw["logging"]["deadline_s"] = 2.0
    raw["duration_s"] = 0.5
    sc = scenario_from(raw)

    def kill_contact(step, run):
        if step == 100:
            os.kill(run.children["contact"], signal.SIGKILL)

    r = run_node_set(sc, out=tmp_path / "killed", processes="per-node", rerun="none", domain_id=domain_id,
                     on_step=kill_contact)
    assert not r.ok and 100 <= r.steps_done < r.n_steps
    assert "contact" in r.aborted
    rec = read_recording(r.out_dir)
    assert rec.arrays()[T_WHEELSETS]["step"].tolist() == list(range(r.steps_done + 1))[: len(rec.arrays()[T_WHEELSETS]["step"])]
    assert len(rec.arrays()[T_WHEELSETS]["step"]) >= 100


def test_per_node_processes_equal_the_monolithic_run(tmp_path, domain_id, short_scenario):
    r = run_node_set(short_scenario, out=tmp_path / "per-node", processes="per-node", rerun="none",
                     domain_id=domain_id, duration_s=0.03)
    assert r.ok and r.steps_done == 300 and len(r.children) == 4
    assert_recordings_equal(read_recording(r.out_dir), run_monolithic(build_model(short_scenario, 0.03)))
    # each child process books its callback time; the launcher collects it into run.json
    busy = json.loads((r.out_dir / "run.json").read_text())["node_busy_s"]
    assert all(busy[n]["physics"] > 0 for n in ("vehicle", "track_bridge", "contact")) and busy["logger"]["io"] > 0


def test_replay_converts_the_bag_at_full_rate(one_process_run, tmp_path):
    from ttb_nodes.replay import replay

    _, r = one_process_run
    n = replay(r.out_dir, save=tmp_path / "replay.rrd")
    assert n == 3 * r.n_steps and (tmp_path / "replay.rrd").stat().st_size > 0
    with pytest.raises(FileExistsError):
        replay(r.out_dir, save=tmp_path / "replay.rrd")


def test_use_sim_time_nodes_follow_the_clock(tmp_path, domain_id, short_scenario):
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    seen = []

    def observer(ctx):
        node = Node("sim_time_observer", context=ctx,
                    parameter_overrides=[Parameter("use_sim_time", Parameter.Type.BOOL, True)])
        node.create_subscription(__import__("rosgraph_msgs.msg", fromlist=["Clock"]).Clock, "/clock",
                                 lambda m: seen.append((m.clock.sec * 10**9 + m.clock.nanosec,
                                                        node.get_clock().now().nanoseconds)), 10)
        return node

    r = run_node_set(short_scenario, out=tmp_path / "simtime", rerun="none", domain_id=domain_id,
                     duration_s=0.01, observers=[observer])
    assert r.ok and r.steps_done == 100
    # /clock carried the sim time every 10 steps, and the observer's ROS clock followed it: every value it
    # showed is one of those sim times (the order of its two /clock callbacks is not defined: now() may lag
    # one publication), none is wall-clock time, and it never went backwards
    published = [k * short_scenario.dt_ns for k in range(0, 100, 10)]
    assert [m for m, _ in seen] == published
    shown = [now for _, now in seen]
    assert set(shown[1:]) <= set(published) and shown[-1] >= published[-2]
    assert all(b >= a for a, b in zip(shown, shown[1:]))


class FailingContactNode(ContactNode):
    """A contact node whose solver raises at step 20 (a physics failure inside a callback)."""

    def _try_solve(self) -> None:
        if self._wheelsets is not None and self._rails is not None and self._wheelsets.step == 20:
            raise FloatingPointError("contact step 20: injected failure")
        super()._try_solve()


def test_a_node_that_raises_ends_the_run_with_the_error_and_run_json_records_it(tmp_path, domain_id):
    raw = quick_raw()
    raw["duration_s"] = 0.01
    sc = scenario_from(raw)
    factories = {"contact": lambda model, dt_ns, ctx: FailingContactNode(model.contact, dt_ns, context=ctx)}
    with pytest.raises(RunError, match="run aborted at step 20: FloatingPointError: contact step 20: injected"):
        run_node_set(sc, out=tmp_path / "raised", rerun="none", domain_id=domain_id, factories=factories)
    doc = json.loads((tmp_path / "raised" / "run.json").read_text())
    assert doc["steps_done"] == 20 and "FloatingPointError" in doc["aborted"]
    assert read_recording(tmp_path / "raised").arrays()["/ttb/contact_forces"]["step"].tolist() == list(range(20))


def test_the_run_summary_reads_only_the_topics_its_peaks_come_from(one_process_run):
    """`ttb run` prints peaks read from forces, monitors and events only: the same table as from the whole bag."""
    from ttb_core.analysis.summary import peak_table
    from ttb_core.cosim.runner import T_FORCES, T_TRACK_MONITOR, T_VEHICLE_MONITOR

    _, r = one_process_run
    full = peak_table(read_recording(r.out_dir))
    part = peak_table(read_recording(r.out_dir, topics=[T_FORCES, T_TRACK_MONITOR, T_VEHICLE_MONITOR, T_EVENTS]))
    assert part == full and full["wheel_load_max_n"] > 0
