"""``ttb bench lockstep``: steps/s of the node set against a bare rclpy baseline measured in the same run.

Baseline ("bare"): the same five nodes, topics, message types and sizes, QoS, executor and lock-step
schedule, in plain rclpy (typed messages and subscriptions), every callback only forwarding a pre-built
message (no conversion, no physics, no bag). The node set publishes CDR bytes encoded from numpy and reads
raw subscriptions (``ttb_nodes.cdr``), which is cheaper per delivery than typed rclpy messages, and adds the
physics, the conversions and the bag on top.
Also printed: the node set with one process per node, and the monolithic runner (no ROS at all).
"""
from __future__ import annotations

import shutil
import tempfile
import time
from functools import partial
from pathlib import Path

from .env import ensure_local_discovery, set_run_domain

ensure_local_discovery()

import rclpy  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.experimental import EventsExecutor  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402

from ttb_core.cosim.model import build_model  # noqa: E402
from ttb_core.cosim.runner import (T_ACK, T_CLOCK, T_CONTROL, T_EVENTS, T_FORCES, T_PATCHES, T_RAILS, T_STEP, T_TRACK_MONITOR,  # noqa: E402
                                   T_VEHICLE_MONITOR, T_WHEELSETS, MonolithicRunner)
from ttb_core.scenario import load_scenario  # noqa: E402

from . import convert  # noqa: E402
from .base import LockstepNode  # noqa: E402
from .launcher import run_node_set, spin_until  # noqa: E402
from .logger import cdr_ack  # noqa: E402
from .topology import ACKING_NODES, CHAIN, CLOCK, CONTACT, LOGGER, READY_STEP, TRACK_BRIDGE, VEHICLE, subscribed_by  # noqa: E402


class _Bare(LockstepNode):
    """A node of the bare baseline: forwards pre-built messages along the lock-step schedule."""

    def __init__(self, role, msgs, n_steps, dt_ns, context):
        self.role = role
        super().__init__(dt_ns, context=context)
        self.msgs, self.n_steps, self.k = msgs, n_steps, 0
        self._typed_ack = convert.ttb.Ack(node=role)
        self.out = {t: self.pub(t) for t in {VEHICLE: (T_WHEELSETS, T_VEHICLE_MONITOR), TRACK_BRIDGE: (T_RAILS, T_TRACK_MONITOR),
                                             CONTACT: (T_PATCHES, T_FORCES, T_EVENTS), CLOCK: (T_STEP, T_CLOCK, T_CONTROL),
                                             LOGGER: ()}[role]}
        if role == LOGGER:
            for t in subscribed_by(LOGGER):
                self.sub(t, partial(self.on_log, t), raw=True)
            self.count = 0
        elif role == CLOCK:
            self.sub(T_ACK, self.on_ack)
            for t, _ in CHAIN:
                self.sub(t, lambda data: None, raw=True)
            self.ready, self.acks, self.done = set(), 0, False
        else:
            for t in {VEHICLE: (T_STEP, T_FORCES), TRACK_BRIDGE: (T_WHEELSETS, T_FORCES),
                      CONTACT: (T_WHEELSETS, T_RAILS)}[role]:
                self.sub(t, partial(self.on_msg, t))
            self.got = 0

    def send_ack(self, step, events=0):
        """Plain rclpy: a typed Ack message (the node set publishes pre-encoded bytes instead)."""
        self._typed_ack.step, self._typed_ack.events = step, events
        self._typed_ack.stamp = convert.stamp(step, self.dt_ns)
        self.ack_pub.publish(self._typed_ack)

    def _send(self, topic):
        m = self.msgs[topic]
        m.step = self.k
        self.out[topic].publish(m)

    def on_msg(self, topic, msg):
        self.started = True
        if self.role == VEHICLE and topic == T_STEP:
            self._send(T_WHEELSETS)
        elif self.role == TRACK_BRIDGE and topic == T_WHEELSETS:
            self._send(T_RAILS)
        elif self.role == CONTACT:
            self.got += 1
            if self.got == 2:
                self.got = 0
                self._send(T_PATCHES)
                self._send(T_FORCES)
                self.send_ack(self.k)
                self.k += 1
        else:   # forces at vehicle / track_bridge
            self._send(T_VEHICLE_MONITOR if self.role == VEHICLE else T_TRACK_MONITOR)
            self.send_ack(self.k)
            self.k += 1

    def on_log(self, topic, data):
        if topic == T_ACK and (convert_ready(data) or cdr_ack(data)[1] == LOGGER):
            return
        self.started = True
        self.count += 1
        expected = 10 + (1 if self.k % 10 == 0 else 0)    # 7 data + 3 peer acks (+ /clock) per step
        if self.count == expected:
            self.count = 0
            self.send_ack(self.k)
            self.k += 1

    def on_ack(self, msg):
        if msg.step == READY_STEP:
            self.ready.add(msg.node)
            if not self.started and self.ready >= set(ACKING_NODES) and self.matched():
                self.started, self.t0 = True, time.perf_counter()
                self._tick()
            return
        if msg.node == LOGGER or msg.node in ACKING_NODES:
            self.acks += 1
            if self.acks == len(ACKING_NODES):
                self.acks = 0
                self.k += 1
                if self.k == self.n_steps:
                    self.done, self.t1 = True, time.perf_counter()
                else:
                    self._tick()

    def _tick(self):
        if self.k % 10 == 0:
            self.out[T_CLOCK].publish(Clock(clock=convert.stamp(self.k, self.dt_ns)))
        self._send(T_STEP)


def convert_ready(data: bytes) -> bool:
    """Is this serialised Ack a ready handshake? (step field == 2^64 - 1)"""
    return data[4:12] == b"\xff" * 8


def bare_lockstep(model, n_steps: int) -> float:
    """Steps/s of the bare baseline with the message sizes of ``model``'s first step."""
    wheelsets = model.vehicle.wheelsets()
    rails = model.track_bridge.rails(wheelsets)
    forces, patches, _ = model.contact.solve(wheelsets, rails)
    dt_ns = model.scenario.dt_ns
    msgs = {T_WHEELSETS: convert.to_msg(wheelsets, dt_ns), T_RAILS: convert.to_msg(rails, dt_ns),
            T_FORCES: convert.to_msg(forces, dt_ns), T_PATCHES: convert.to_msg(patches, dt_ns),
            T_VEHICLE_MONITOR: convert.monitor_to_msg(model.vehicle.monitor(forces), dt_ns),
            T_TRACK_MONITOR: convert.monitor_to_msg(model.track_bridge.monitor(forces), dt_ns),
            T_STEP: convert.ttb.Step(step=0, dt_s=model.dt)}
    ctx = Context()
    rclpy.init(context=ctx)
    ex = EventsExecutor(context=ctx)
    nodes = [_Bare(r, msgs, n_steps, dt_ns, ctx) for r in (CLOCK, VEHICLE, TRACK_BRIDGE, CONTACT, LOGGER)]
    for n in nodes:
        ex.add_node(n)
    try:
        spin_until(ex, nodes, lambda: nodes[0].done, timeout_s=300)
        return n_steps / (nodes[0].t1 - nodes[0].t0)
    finally:
        ex.shutdown()
        for n in nodes:
            n.destroy_node()
        rclpy.shutdown(context=ctx)


def node_set_rate(scenario, processes: str, duration_s: float, delivery: str | None = None) -> tuple[float, int]:
    tmp = Path(tempfile.mkdtemp(prefix="ttb-bench-"))
    try:
        r = run_node_set(scenario, out=tmp / "run", processes=processes, rerun="none", duration_s=duration_s,
                         delivery=delivery)
        if not r.ok:
            raise RuntimeError(f"bench run aborted: {r.aborted}")
        return r.steps_done / r.wall_s, r.steps_done
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def monolithic_rate(scenario, duration_s: float) -> float:
    model = build_model(scenario, duration_s)
    wall = MonolithicRunner(model).run()
    return model.n_steps / wall


def bench_lockstep(scenario_ref: str | None = None, duration_s: float = 0.5, repeats: int = 3, out=print) -> dict:
    """Print and return the lock-step table (medians of ``repeats`` alternated runs)."""
    set_run_domain()
    sc = load_scenario(scenario_ref)
    n = int(round(duration_s / sc.dt))
    rows = {"bare rclpy lock-step (same topology, messages, executor)": [],
            "node set, one process (intra-process bus)": [], "node set, one process (DDS)": [],
            "node set, one process per node": [], "monolithic runner (no ROS)": []}
    for _ in range(repeats):
        rows["bare rclpy lock-step (same topology, messages, executor)"].append(bare_lockstep(build_model(sc, duration_s), n))
        rows["node set, one process (intra-process bus)"].append(node_set_rate(sc, "one", duration_s, "intra")[0])
        rows["node set, one process (DDS)"].append(node_set_rate(sc, "one", duration_s, "dds")[0])
        rows["node set, one process per node"].append(node_set_rate(sc, "per-node", duration_s)[0])
        rows["monolithic runner (no ROS)"].append(monolithic_rate(sc, duration_s))
    med = {k: sorted(v)[len(v) // 2] for k, v in rows.items()}
    base = med["bare rclpy lock-step (same topology, messages, executor)"]
    out(f"ttb bench lockstep: scenario {sc.name}, {n} steps of {sc.dt:g} s per run, median of {repeats} alternated runs")
    out(f"{'setup':58s} {'steps/s':>10s} {'vs bare':>8s}")
    for k, v in med.items():
        out(f"{k:58s} {v:10.0f} {v / base:8.2f}")
    return med
