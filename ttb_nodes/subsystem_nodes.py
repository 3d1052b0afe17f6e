"""The vehicle, track_bridge and contact nodes: message <-> array conversion around a ttb_core subsystem.

Each callback does exactly what the monolithic runner does at that point of the schedule
(``ttb_core.cosim.runner``), on the same subsystem object, so the node set reproduces it bit for bit.
The data messages travel as CDR bytes encoded from / decoded to numpy directly (``ttb_nodes.cdr``).
"""
from __future__ import annotations

from time import perf_counter

from ttb_core.cosim.interface import ContactForces as CoreForces
from ttb_core.cosim.interface import RailStates as CoreRails
from ttb_core.cosim.interface import StepError
from ttb_core.cosim.interface import WheelsetStates as CoreWheelsets
from ttb_core.cosim.runner import (T_EVENTS, T_FORCES, T_PATCHES, T_RAILS, T_STEP, T_TRACK_MONITOR,
                                   T_VEHICLE_MONITOR, T_WHEELSETS)
from . import cdr
from .base import LockstepNode
from .topology import CONTACT, TRACK_BRIDGE, VEHICLE


class VehicleNode(LockstepNode):
    """Ports: in /ttb/step, /ttb/contact_forces; out /ttb/wheelsets, /ttb/vehicle_monitor, /ttb/ack."""

    role = VEHICLE

    def __init__(self, vehicle, dt_ns: int, context=None):
        super().__init__(dt_ns, context=context)
        self.vehicle = vehicle
        self.wheelsets_pub = self.pub(T_WHEELSETS)
        self.monitor_pub = self.pub(T_VEHICLE_MONITOR)
        self._mon = cdr.MonitorEncoder(self.vehicle.name, self.vehicle.monitor_names)
        self.sub(T_STEP, self.on_step, raw=True)
        self.sub(T_FORCES, self.on_forces, raw=True)

    def on_step(self, data: bytes) -> None:
        t0 = perf_counter()
        self.started = True
        step = cdr.head(data)[0]
        if step != self.vehicle.step:
            raise StepError(f"vehicle: step message {step} but the vehicle is at step {self.vehicle.step}")
        t1 = perf_counter()
        ws = self.vehicle.wheelsets()
        t2 = perf_counter()
        self.wheelsets_pub.publish(cdr.encode(ws, self.dt_ns))
        self._time(t0, t1, t2)

    def on_forces(self, data: bytes) -> None:
        t0 = perf_counter()
        forces = cdr.decode(CoreForces, data, self.dt)
        t1 = perf_counter()
        mon = self.vehicle.monitor(forces)
        self.vehicle.advance(forces)
        t2 = perf_counter()
        self.monitor_pub.publish(self._mon.encode(mon, self.dt_ns))
        self.send_ack(forces.step)
        self._time(t0, t1, t2)


class TrackBridgeNode(LockstepNode):
    """Ports: in /ttb/wheelsets, /ttb/contact_forces; out /ttb/rails, /ttb/track_bridge_monitor, /ttb/ack."""

    role = TRACK_BRIDGE

    def __init__(self, track_bridge, dt_ns: int, context=None):
        super().__init__(dt_ns, context=context)
        self.track_bridge = track_bridge
        self.rails_pub = self.pub(T_RAILS)
        self.monitor_pub = self.pub(T_TRACK_MONITOR)
        self._mon = cdr.MonitorEncoder(self.track_bridge.name, self.track_bridge.monitor_names)
        self.sub(T_WHEELSETS, self.on_wheelsets, raw=True)
        self.sub(T_FORCES, self.on_forces, raw=True)

    def on_wheelsets(self, data: bytes) -> None:
        t0 = perf_counter()
        self.started = True
        ws = cdr.decode(CoreWheelsets, data, self.dt)
        t1 = perf_counter()
        rails = self.track_bridge.rails(ws)
        t2 = perf_counter()
        self.rails_pub.publish(cdr.encode(rails, self.dt_ns))
        self._time(t0, t1, t2)

    def on_forces(self, data: bytes) -> None:
        t0 = perf_counter()
        forces = cdr.decode(CoreForces, data, self.dt)
        t1 = perf_counter()
        mon = self.track_bridge.monitor(forces)
        self.track_bridge.advance(forces)
        t2 = perf_counter()
        self.monitor_pub.publish(self._mon.encode(mon, self.dt_ns))
        self.send_ack(forces.step)
        self._time(t0, t1, t2)


class ContactNode(LockstepNode):
    """Ports: in /ttb/wheelsets, /ttb/rails (same step); out /ttb/events, /ttb/contact_patches,
    /ttb/contact_forces, /ttb/ack (with the number of events)."""

    role = CONTACT

    def __init__(self, contact, dt_ns: int, context=None):
        super().__init__(dt_ns, context=context)
        self.contact = contact
        self.events_pub = self.pub(T_EVENTS)
        self.patches_pub = self.pub(T_PATCHES)
        self.forces_pub = self.pub(T_FORCES)
        self._wheelsets: CoreWheelsets | None = None
        self._rails: CoreRails | None = None
        self.sub(T_WHEELSETS, self.on_wheelsets, raw=True)
        self.sub(T_RAILS, self.on_rails, raw=True)

    def on_wheelsets(self, data: bytes) -> None:
        t0 = perf_counter()
        self.started = True
        self._wheelsets = cdr.decode(CoreWheelsets, data, self.dt)
        self.busy_s["io"] += perf_counter() - t0
        self._try_solve()

    def on_rails(self, data: bytes) -> None:
        t0 = perf_counter()
        self._rails = cdr.decode(CoreRails, data, self.dt)
        self.busy_s["io"] += perf_counter() - t0
        self._try_solve()

    def _try_solve(self) -> None:
        w, r = self._wheelsets, self._rails
        if w is None or r is None:
            return
        if w.step != r.step:
            raise StepError(f"contact: wheelsets for step {w.step} but rails for step {r.step}")
        self._wheelsets = self._rails = None
        t1 = perf_counter()
        forces, patches, events = self.contact.solve(w, r)
        t2 = perf_counter()
        for e in events:
            self.events_pub.publish(cdr.encode_event(e, self.dt_ns))
        self.patches_pub.publish(cdr.encode(patches, self.dt_ns))
        self.forces_pub.publish(cdr.encode(forces, self.dt_ns))
        self.send_ack(w.step, events=len(events))
        self._time(t1, t1, t2)
