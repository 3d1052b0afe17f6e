"""The clock node: drives the acknowledged lock-step and enforces its deadline.

Ports: out /ttb/step (every step), /clock (rosgraph_msgs/Clock, every ``clock_every`` steps, for
use_sim_time nodes), /ttb/control (DONE or ABORT); in /ttb/ack, and the step field of the chain outputs
/ttb/wheelsets, /ttb/rails, /ttb/contact_forces (raw), to tell a silent node from those waiting on it.
Start-up: waits until every acknowledging node has sent its ready handshake (all its endpoints matched).
Per step k: publish Step k, then wait for Ack k from vehicle, track_bridge, contact and logger; only then
step k + 1. A node silent for longer than the deadline aborts the run: Control ABORT names it.
"""
from __future__ import annotations

import struct
import time
from functools import partial

from ttb_core.cosim.runner import T_ACK, T_CLOCK, T_CONTROL, T_STEP
from ttb_msgs.msg import Control

from . import cdr, convert
from .base import LockstepNode
from .topology import ACKING_NODES, CHAIN, CLOCK, READY_STEP

_STEP = struct.Struct("<Q")


class ClockNode(LockstepNode):
    role = CLOCK

    def __init__(self, dt_ns: int, n_steps: int, clock_every: int = 10, deadline_s: float = 10.0,
                 startup_timeout_s: float = 60.0, on_step=None, context=None):
        super().__init__(dt_ns, context=context)
        self.n_steps, self.clock_every, self.deadline_s = n_steps, clock_every, deadline_s
        self.startup_timeout_s = startup_timeout_s
        self.on_step = on_step                  # progress callback(step_done)
        self.step_pub = self.pub(T_STEP)
        self.clock_pub = self.pub(T_CLOCK)
        self.control_pub = self.pub(T_CONTROL)
        self.sub(T_ACK, self.on_ack, raw=True)
        self.chain_step = {topic: -1 for topic, _ in CHAIN}
        for topic, _ in CHAIN:
            self.sub(topic, partial(self.on_chain, topic), raw=True)
        self.ready: set[str] = set()
        self.acked: set[str] = set()
        self.step = 0
        self.t_created = time.monotonic()
        self.t_last = self.t_created
        self.t_start: float | None = None
        self.t_end: float | None = None
        self.abort_reason: str | None = None

    # lock-step -----------------------------------------------------------------------------------
    def _publish_step(self) -> None:
        self.t_last = time.monotonic()
        if self.step % self.clock_every == 0:
            self.clock_pub.publish(cdr.encode_clock(self.step * self.dt_ns))
        self.step_pub.publish(cdr.encode_step(self.step, self.dt_ns, self.dt))

    def on_ack(self, data: bytes) -> None:
        if self.finished is not None:
            return
        step, _, node = cdr.ack_fields(data)
        if step == READY_STEP:
            if not self.started:
                self.ready.add(node)
                if self.ready >= set(ACKING_NODES) and self.matched():
                    self.started = True
                    self.t_start = time.monotonic()
                    self._publish_step()
            return
        if step != self.step:
            self._abort(f"step {self.step}: acknowledgement from {node!r} for step {step} (stale or skipped)")
            return
        self.acked.add(node)
        if len(self.acked) == len(ACKING_NODES):
            self.acked.clear()
            self.step += 1
            if self.on_step is not None:
                self.on_step(self.step)
            if self.step == self.n_steps:
                self._finish(Control.DONE, "")
            else:
                self._publish_step()

    def on_chain(self, topic: str, data: bytes) -> None:
        self.chain_step[topic] = _STEP.unpack_from(data, 4)[0]

    def silent_node(self) -> str | None:
        """The producer of the first chain output missing for the current step (None: the chain is complete)."""
        for topic, producer in CHAIN:
            if self.chain_step[topic] != self.step:
                return producer
        return None

    def poll(self) -> None:
        """Deadline check, called by the spin loop."""
        if self.finished is not None:
            return
        now = time.monotonic()
        if not self.started:
            if now - self.t_created > self.startup_timeout_s:
                missing = sorted(set(ACKING_NODES) - self.ready)
                self._abort(f"start-up: no ready handshake within {self.startup_timeout_s:g} s from: "
                            f"{', '.join(missing) or '(endpoints not matched)'}")
        elif now - self.t_last > self.deadline_s:
            missing = sorted(set(ACKING_NODES) - self.acked)
            silent = self.silent_node()
            if silent is not None:
                topic = next(t for t, p in CHAIN if p == silent)
                waiting = [n for n in missing if n != silent]
                self._abort(f"step {self.step}: node '{silent}' is silent: no {topic} for step {self.step} within "
                            f"{self.deadline_s:g} s" + (f" (waiting on it: {', '.join(waiting)})" if waiting else ""))
            else:
                self._abort(f"step {self.step}: no acknowledgement within {self.deadline_s:g} s from: "
                            f"{', '.join(missing)}")

    def _abort(self, reason: str) -> None:
        self.abort_reason = reason
        self.get_logger().error(f"aborting the run: {reason}")
        self._finish(Control.ABORT, reason)

    def _finish(self, command: int, reason: str) -> None:
        self.t_end = time.monotonic()
        self.finished = Control(step=self.step, stamp=convert.stamp(self.step, self.dt_ns), command=command,
                                reason=reason)
        self.control_pub.publish(cdr.encode_control(self.step, self.dt_ns, command, reason))
