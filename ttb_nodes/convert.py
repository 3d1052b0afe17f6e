"""Generic conversion between ttb_core interface containers and ttb_msgs messages (field for field).

Arrays go through ``array.array`` and the buffer protocol: assigning a numpy array to a ``float64[]`` field
directly costs ~0.5 ms for 10,000 values, through ``array.array`` ~6 us (measured; see docs/architecture.md).
"""
from __future__ import annotations

import array

import numpy as np
from builtin_interfaces.msg import Time

from ttb_core.cosim import interface as core
from ttb_msgs import msg as ttb

_TYPECODE = {np.dtype(np.float64): "d", np.dtype(np.uint8): "B", np.dtype(np.uint16): "H", np.dtype(np.int32): "i"}

ROS_TYPE = {core.WheelsetStates: ttb.WheelsetStates, core.RailStates: ttb.RailStates,
            core.ContactForces: ttb.ContactForces, core.ContactPatches: ttb.ContactPatches}
CORE_TYPE = {v: k for k, v in ROS_TYPE.items()}


def stamp(step: int, dt_ns: int) -> Time:
    """Sim time of step k as builtin_interfaces/Time (exact integer nanoseconds k * dt_ns)."""
    ns = step * dt_ns
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def _arr(values: np.ndarray, dtype) -> array.array:
    a = np.ascontiguousarray(values, dtype=dtype)
    return array.array(_TYPECODE[np.dtype(dtype)], a.tobytes())


def to_msg(obj: core.Interface, dt_ns: int, out=None):
    """Interface container -> ROS message of the same name (filled into ``out`` when given, to reuse it)."""
    m = ROS_TYPE[type(obj)]() if out is None else out
    m.step = obj.step
    m.stamp = stamp(obj.step, dt_ns)
    for name, dtype in obj.ARRAYS.items():
        setattr(m, name, _arr(getattr(obj, name), dtype))
    return m


def from_msg(m, dt: float):
    """ROS message -> interface container (t = step * dt, as the subsystems compute it).

    The arrays are read-only zero-copy views of the message's buffers (subsystems never write their inputs).
    """
    cls = CORE_TYPE[type(m)]
    kw = {name: np.frombuffer(getattr(m, name), dtype=dtype) for name, dtype in cls.ARRAYS.items()}
    return cls(step=m.step, t=m.step * dt, **kw)


def monitor_to_msg(mon: core.Monitor, dt_ns: int, out: ttb.Monitor | None = None) -> ttb.Monitor:
    """Monitor -> ttb_msgs/Monitor (``out`` reused when given: names are set once, they are fixed for a run)."""
    if out is None or len(out.names) != len(mon.names):
        out = ttb.Monitor(source=mon.source, names=list(mon.names))
    out.step = mon.step
    out.stamp = stamp(mon.step, dt_ns)
    out.values = _arr(mon.values, np.float64)
    return out


def event_to_msg(e: core.Event, dt_ns: int) -> ttb.Event:
    return ttb.Event(step=e.step, stamp=stamp(e.step, dt_ns), severity=e.severity, source=e.source,
                     code=e.code, index=e.index, text=e.text)
