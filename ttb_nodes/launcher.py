"""Start the node set of a scenario: all nodes in one process (default) or one process per node.

One process: the five nodes share one ``rclpy.experimental.EventsExecutor`` driven in slices of
``spin_until_future_complete`` (its ``spin()`` delivers nothing with these wheels). By default (``delivery =
"intra"``) they hand each other their messages on an intra-process bus (``ttb_nodes.intra``) and DDS carries a
message only to subscribers in other processes; ``delivery = "dds"`` sends everything through DDS. Per node: this process runs
the clock and starts vehicle, track_bridge, contact and logger as child processes (``python -m ttb_nodes.launcher --node NAME``)
in the same ROS domain. Either way every process gets localhost-only discovery and the run's own
ROS_DOMAIN_ID before rclpy.init(), and the resolved scenario is saved as ``scenario.yaml`` beside the bag.
"""
from __future__ import annotations

import argparse
import gc
import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

from .env import child_env, ensure_local_discovery, set_run_domain

ensure_local_discovery()

import rclpy  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.experimental import EventsExecutor  # noqa: E402
from rclpy.task import Future  # noqa: E402

from ttb_core.cosim.model import build_model  # noqa: E402
from ttb_core.scenario import Scenario, load_scenario  # noqa: E402

from .bag import BagExistsError, Rosbag2Writer  # noqa: E402
from .clock import ClockNode  # noqa: E402
from .intra import attach as attach_bus  # noqa: E402
from .logger import LoggerNode  # noqa: E402
from .rerun_view import RerunStream  # noqa: E402
from .subsystem_nodes import ContactNode, TrackBridgeNode, VehicleNode  # noqa: E402
from .topology import CLOCK, CONTACT, LOGGER, TRACK_BRIDGE, VEHICLE  # noqa: E402

BAGS_DIR = Path("bags")
SPIN_TIMEOUT_S = 0.05
DRAIN_BATCH = 2000          # intra-process deliveries between two looks at DDS and the nodes' polls (~80 steps)
DELIVERIES = ("intra", "dds")


class RunError(RuntimeError):
    """The run could not complete (a node was silent, a protocol error, a node raised)."""


@dataclass
class RunResult:
    out_dir: Path
    scenario: Scenario
    steps_done: int
    n_steps: int
    wall_s: float
    processes: str
    domain_id: int
    delivery: str = "dds"
    aborted: str | None = None
    rrd_path: Path | None = None
    children: dict[str, int] = field(default_factory=dict)
    node_busy_s: dict[str, dict[str, float]] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.aborted is None


def default_out_dir(scenario: Scenario) -> Path:
    return BAGS_DIR / f"{scenario.name}-{datetime.now().strftime('%Y%m%d-%H%M%S')}-{os.getpid()}"


def prepare_out_dir(scenario: Scenario, out: str | Path | None) -> Path:
    """Create the run directory; refuse an existing one (nothing already written is ever overwritten)."""
    d = Path(out) if out is not None else default_out_dir(scenario)
    if d.exists():
        raise BagExistsError(f"{d}: exists already; runs never overwrite an earlier bag (choose another --out)")
    d.mkdir(parents=True)
    scenario.save(d / "scenario.yaml")
    return d


def make_rerun(mode: str, target: str | None, out_dir: Path, name: str) -> RerunStream:
    if mode == "save" and target is None:
        target = str(out_dir / f"{name}.rrd")
    return RerunStream(mode, target, recording_name=name)


def build_node(role: str, model, dt_ns: int, out_dir: Path, rerun_mode: str, rerun_target, context, factories=None):
    """One node of the run around its subsystem of ``model``."""
    log = model.scenario.section("logging")
    if factories and role in factories:
        return factories[role](model, dt_ns, context)
    if role == VEHICLE:
        return VehicleNode(model.vehicle, dt_ns, context=context)
    if role == TRACK_BRIDGE:
        return TrackBridgeNode(model.track_bridge, dt_ns, context=context)
    if role == CONTACT:
        return ContactNode(model.contact, dt_ns, context=context)
    if role == LOGGER:
        bag = Rosbag2Writer(out_dir, LoggerNode.bag_topics(), compression=log["bag_compression"])
        rerun = make_rerun(rerun_mode, rerun_target, out_dir, model.scenario.name)
        return LoggerNode(dt_ns, bag, rerun, log["clock_every_steps"], log["rerun_every_steps"], context=context)
    if role == CLOCK:
        return ClockNode(dt_ns, model.n_steps, log["clock_every_steps"], log["deadline_s"], context=context)
    raise ValueError(f"unknown node {role!r} (expected one of {CLOCK}, {VEHICLE}, {TRACK_BRIDGE}, {CONTACT}, {LOGGER})")


def spin_until(executor, nodes, done, timeout_s: float | None = None, bus=None) -> None:
    """Spin in slices of SPIN_TIMEOUT_S until ``done()``, polling every node (handshakes, deadlines) between them.

    With an intra-process ``bus``, its queue is drained first, DRAIN_BATCH deliveries at a time, with the DDS
    executor spun without waiting and the nodes polled between batches; the executor waits in slices only while
    the queue is empty (start-up, a silent node).

    Each slice is one ``spin_until_future_complete`` on a future that never completes: the executor runs every
    callback of the slice in its own loop, without a return to Python per message. Against a ``spin_once``
    per message (and a poll of every node after each) this takes about 200 us per step of paper-new off the
    node set's middleware time. ``done()`` is checked between slices, so a run's end is seen within one slice
    (not part of its wall time, which the clock measures inside its callbacks).
    The hot loop allocates many small short-lived objects (messages, arrays) and makes no reference
    cycles, so the cyclic collector's young generation is collected 50x less often meanwhile (-10 % time).
    """
    t0 = time.monotonic()
    never = Future()
    thresholds = gc.get_threshold()
    gc.set_threshold(35_000, thresholds[1], thresholds[2])
    try:
        while not done():
            if bus is not None and bus.queue:
                bus.drain(DRAIN_BATCH)
                executor.spin_until_future_complete(never, timeout_sec=0.0)
            else:
                executor.spin_until_future_complete(never, timeout_sec=SPIN_TIMEOUT_S)
            for n in nodes:
                n.poll()
            if timeout_s is not None and time.monotonic() - t0 > timeout_s:
                return
    finally:
        gc.set_threshold(*thresholds)


class Progress:
    """A one-line progress bar: sim time, steps and real-time factor, at most ~4 updates a second."""

    def __init__(self, n_steps: int, dt: float, enabled: bool, stream=sys.stderr):
        self.n, self.dt, self.enabled, self.stream = n_steps, dt, enabled, stream
        self.t0: float | None = None          # set at the first completed step (after discovery/start-up)
        self.last = 0.0

    def __call__(self, step: int) -> None:
        now = time.monotonic()
        if self.t0 is None:
            self.t0, self.last = now, now
        if not self.enabled or (now - self.last < 0.25 and step < self.n):
            return
        self.last = now
        wall = max(now - self.t0, 1e-9)
        frac = step / self.n
        step_rate = (step - 1) / wall
        bar = "#" * int(30 * frac) + "." * (30 - int(30 * frac))
        self.stream.write(f"\r[{bar}] t = {step * self.dt:7.3f} / {self.n * self.dt:.3f} s  step {step}/{self.n}"
                          f"  {step_rate:7.0f} steps/s  real-time factor {step_rate * self.dt:6.3f}")
        if step >= self.n:
            self.stream.write("\n")
        self.stream.flush()


def run_node_set(scenario: Scenario, out=None, processes: str = "one", rerun: str = "save",
                 rerun_target: str | None = None, duration_s: float | None = None, domain_id: int | None = None,
                 progress: bool = False, factories=None, on_step=None, observers=(),
                 delivery: str | None = None) -> RunResult:
    """Run the scenario through the ROS 2 node set and record it; returns a RunResult (check ``.ok``).

    ``delivery``: "intra" (the default of the one-process layout: same-process messages on the intra-process
    bus, DDS for subscribers in other processes) or "dds" (every message through DDS; the only choice per node).

    ``factories``: {role: f(model, dt_ns, context) -> node} replaces a node (tests, fault injection);
    ``on_step(k, result)`` is called as each step completes; ``observers``: callables f(context) -> Node
    of extra nodes (e.g. a use_sim_time monitor) spun in the launcher's executor alongside the run.
    """
    if processes not in ("one", "per-node"):
        raise ValueError(f"processes = {processes!r}: expected 'one' or 'per-node'")
    if delivery is None:
        delivery = "intra" if processes == "one" else "dds"
    if delivery not in DELIVERIES:
        raise ValueError(f"delivery = {delivery!r}: expected 'intra' or 'dds'")
    if delivery == "intra" and processes != "one":
        raise ValueError("delivery = 'intra' needs processes = 'one' (the nodes of other processes are reached "
                         "through DDS)")
    if rerun not in ("none", "save", "spawn", "connect"):
        raise ValueError(f"rerun = {rerun!r}: expected one of none, save, spawn, connect")
    if rerun == "connect" and not rerun_target:
        raise ValueError("rerun = 'connect' needs a URL (e.g. rerun+http://127.0.0.1:9876/proxy)")
    model = build_model(scenario, duration_s)       # validates everything before anything is written
    out_dir = prepare_out_dir(scenario, out)
    domain = set_run_domain(domain_id)
    dt_ns = scenario.dt_ns
    bar = Progress(model.n_steps, model.dt, progress)

    def step_cb(k):
        bar(k)
        if on_step is not None:
            on_step(k, result)

    result = RunResult(out_dir, scenario, 0, model.n_steps, 0.0, processes, domain, delivery)
    ctx = Context()
    rclpy.init(context=ctx)
    bus = attach_bus(ctx) if delivery == "intra" else None
    executor = EventsExecutor(context=ctx)
    nodes, procs, extra = [], {}, []
    try:
        roles = (CLOCK, VEHICLE, TRACK_BRIDGE, CONTACT, LOGGER) if processes == "one" else (CLOCK,)
        for role in roles:
            nodes.append(build_node(role, model, dt_ns, out_dir, rerun, rerun_target, ctx, factories))
        clock = nodes[0]
        clock.on_step = step_cb
        if processes == "per-node":
            procs = _start_children(out_dir, domain, duration_s, rerun, rerun_target, model.n_steps)
            result.children = {k: p.pid for k, p in procs.items()}
        extra = [make(ctx) for make in observers]
        for n in nodes + extra:
            executor.add_node(n)
        try:
            spin_until(executor, nodes, lambda: clock.finished is not None or _child_failed(procs), bus=bus)
        except BaseException as e:                     # a node raised: abort cleanly, then report it
            clock._abort(f"{type(e).__name__} in a node callback: {e}")
            spin_until(executor, nodes, lambda: False, timeout_s=0.5, bus=bus)
            result.steps_done, result.aborted = clock.step, clock.abort_reason
            result.wall_s = time.monotonic() - (clock.t_start or clock.t_created)
            raise RunError(f"run aborted at step {clock.step}: {type(e).__name__}: {e}") from e
        if clock.finished is None:                     # a child died before the deadline noticed it
            dead = ", ".join(f"{k} (exit code {p.returncode})" for k, p in procs.items() if p.poll() is not None)
            clock._abort(f"step {clock.step}: node process ended unexpectedly: {dead}")
        # let the logger receive Control and close the bag
        logger = next((n for n in nodes if isinstance(n, LoggerNode)), None)
        if logger is not None:
            spin_until(executor, nodes, lambda: logger.bag.closed, timeout_s=5.0, bus=bus)
        result.steps_done = clock.step
        result.aborted = clock.abort_reason
        result.wall_s = (clock.t_end or time.monotonic()) - (clock.t_start or clock.t_created)
    finally:
        for n in nodes:
            if isinstance(n, LoggerNode):
                n.close()
        _stop_children(procs)
        executor.shutdown()
        for n in nodes + extra:
            n.destroy_node()
        rclpy.shutdown(context=ctx)
        _finish_result(result, nodes, procs, model.dt)       # also when the run aborted with an exception
    return result


def _finish_result(result: RunResult, nodes, procs, dt: float) -> None:
    """The .rrd path, each node's callback time (children write theirs at exit) and run.json."""
    out_dir = result.out_dir
    rrd = out_dir / f"{result.scenario.name}.rrd"
    result.rrd_path = rrd if rrd.exists() else None
    busy = {n.role: dict(n.busy_s) for n in nodes if getattr(n, "role", "") in BUSY_ROLES}
    for role in procs:
        f = out_dir / f"timing-{role}.json"
        if f.is_file():
            busy[role] = json.loads(f.read_text())
    result.node_busy_s = busy
    write_run_json(result, dt)


BUSY_ROLES = (VEHICLE, TRACK_BRIDGE, CONTACT, LOGGER)


def write_run_json(r: RunResult, dt: float) -> None:
    """run.json beside the bag: what ran, how far, how long, and each node's callback time (physics / io)."""
    doc = dict(scenario=r.scenario.name, scenario_file=str(r.scenario.source), steps_done=r.steps_done,
               n_steps=r.n_steps, dt_s=dt, sim_time_s=r.steps_done * dt, wall_s=r.wall_s, processes=r.processes,
               delivery=r.delivery, domain_id=r.domain_id, aborted=r.aborted, node_busy_s=r.node_busy_s,
               note="node_busy_s: wall time inside each node's callbacks, 'physics' in the ttb_core subsystem "
                    "calls, 'io' in message decoding/encoding/publishing and bag writing; the rest of wall_s is "
                    "the middleware, the executor and the clock node")
    (r.out_dir / "run.json").write_text(json.dumps(doc, indent=2))


# per-node processes ---------------------------------------------------------------------------------
def _start_children(out_dir: Path, domain: int, duration_s, rerun, rerun_target, n_steps) -> dict[str, subprocess.Popen]:
    procs = {}
    env = child_env(domain)
    for role in (VEHICLE, TRACK_BRIDGE, CONTACT, LOGGER):
        cmd = [sys.executable, "-m", "ttb_nodes.launcher", "--node", role, "--run-dir", str(out_dir),
               "--domain", str(domain), "--rerun", rerun]
        if duration_s is not None:
            cmd += ["--duration", repr(float(duration_s))]
        if rerun_target:
            cmd += ["--rerun-target", rerun_target]
        procs[role] = subprocess.Popen(cmd, env=env, stdin=subprocess.DEVNULL)
    return procs


def _child_failed(procs) -> bool:
    return any(p.poll() not in (None, 0) for p in procs.values())


def _stop_children(procs, timeout_s: float = 10.0) -> None:
    """Wait for our children to exit by themselves, then end the stragglers by their PID."""
    t0 = time.monotonic()
    for p in procs.values():
        try:
            p.wait(timeout=max(0.1, timeout_s - (time.monotonic() - t0)))
        except subprocess.TimeoutExpired:
            os.kill(p.pid, signal.SIGTERM)
            try:
                p.wait(timeout=3.0)
            except subprocess.TimeoutExpired:
                os.kill(p.pid, signal.SIGKILL)
                p.wait()


def node_main(argv=None) -> int:
    """Entry point of one node process of a per-node run (started by the launcher)."""
    ap = argparse.ArgumentParser(prog="python -m ttb_nodes.launcher")
    ap.add_argument("--node", required=True, choices=(VEHICLE, TRACK_BRIDGE, CONTACT, LOGGER))
    ap.add_argument("--run-dir", required=True, help="the run directory holding scenario.yaml")
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--duration", type=float, default=None)
    ap.add_argument("--rerun", default="none")
    ap.add_argument("--rerun-target", default=None)
    a = ap.parse_args(argv)
    set_run_domain(a.domain)
    run_dir = Path(a.run_dir)
    scenario = load_scenario(run_dir / "scenario.yaml")
    model = build_model(scenario, a.duration)
    ctx = Context()
    rclpy.init(context=ctx)
    executor = EventsExecutor(context=ctx)
    node = build_node(a.node, model, scenario.dt_ns, run_dir, a.rerun, a.rerun_target, ctx)
    executor.add_node(node)
    stop = {"now": False}
    signal.signal(signal.SIGTERM, lambda *_: stop.update(now=True))
    try:
        spin_until(executor, [node], lambda: node.finished is not None or stop["now"])
        if isinstance(node, LoggerNode):
            spin_until(executor, [node], lambda: node.bag.closed, timeout_s=2.0)
    finally:
        if isinstance(node, LoggerNode):
            node.close()
        (run_dir / f"timing-{a.node}.json").write_text(json.dumps(node.busy_s))
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
    return 0


if __name__ == "__main__":
    sys.exit(node_main())
