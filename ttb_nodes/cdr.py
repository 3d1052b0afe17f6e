"""Direct CDR encoding/decoding of the flat ttb interface messages, straight from/to numpy.

The data messages (WheelsetStates, RailStates, ContactForces, ContactPatches) are `uint64 step`,
`builtin_interfaces/Time stamp`, then sequences of primitives. Publishing CDR bytes built from the numpy
arrays, and reading received bytes with ``np.frombuffer`` at computed offsets, avoids building rclpy
message objects with one ``array.array`` per field, on both sides of every delivery.

Encoding: OMG CDR (XCDR1) little endian, encapsulation header 00 01 00 00; every primitive aligned to its
size relative to the first byte after the header; a sequence is a uint32 length (aligned 4) then its
elements (aligned to the element size). Padding bytes are written as zeros (Fast DDS leaves junk there:
compare decoded values, never raw payloads, across encoders). Verified against
``rclpy.serialization`` in both directions (tests/test_cdr.py).
"""
from __future__ import annotations

import struct

import numpy as np

from ttb_core.cosim import interface as core

HEADER = b"\x00\x01\x00\x00"
_PREFIX = struct.Struct("<QiI")         # step, stamp.sec, stamp.nanosec at offset 0 (after the header)
_U32 = struct.Struct("<I")
_ZEROS = bytes(8)


class CdrError(ValueError):
    """A payload that is not a ttb message of the expected type."""


def encode(obj: core.Interface, dt_ns: int) -> bytes:
    """Serialised ttb_msgs message of ``obj`` (same fields, same order), ready for ``publisher.publish``."""
    ns = obj.step * dt_ns
    parts = [HEADER, _PREFIX.pack(obj.step, ns // 1_000_000_000, ns % 1_000_000_000)]
    off = 16
    for name, dtype in obj.ARRAYS.items():
        a = np.ascontiguousarray(getattr(obj, name), dtype=dtype)
        pad = -off % 4
        parts += [_ZEROS[:pad], _U32.pack(a.size)]
        off += pad + 4
        size = a.itemsize
        pad = -off % size if a.size else 0
        if pad:
            parts.append(_ZEROS[:pad])
        parts.append(a.tobytes())
        off += pad + a.nbytes
    return b"".join(parts)


def decode(cls: type[core.Interface], data: bytes, dt: float) -> core.Interface:
    """The interface container of a serialised message (arrays are read-only views of ``data``)."""
    if data[:2] != HEADER[:2]:
        raise CdrError(f"{cls.__name__}: CDR encapsulation {data[:2]!r}, expected little endian 00 01")
    step = _PREFIX.unpack_from(data, 4)[0]
    off, n_bytes = 16, len(data) - 4
    kw = {}
    for name, dtype in cls.ARRAYS.items():
        off += -off % 4
        if off + 4 > n_bytes:
            raise CdrError(f"{cls.__name__}: payload ends before field '{name}'")
        n = _U32.unpack_from(data, 4 + off)[0]
        off += 4
        size = np.dtype(dtype).itemsize
        if n:
            off += -off % size
        if off + n * size > n_bytes:
            raise CdrError(f"{cls.__name__}: field '{name}' of {n} elements runs past the payload")
        kw[name] = np.frombuffer(data, dtype=dtype, count=n, offset=4 + off)
        off += n * size
    return cls(step=step, t=step * dt, **kw)


def head(data: bytes) -> tuple[int, int]:
    """(step, stamp in ns) of any serialised ttb message."""
    step, sec, nsec = _PREFIX.unpack_from(data, 4)
    return step, sec * 1_000_000_000 + nsec


def _string(s: str, off: int) -> tuple[bytes, int]:
    """A CDR string at offset ``off``: padding to 4, uint32 length incl. the terminating NUL, chars, NUL."""
    b = s.encode()
    pad = -off % 4
    out = _ZEROS[:pad] + _U32.pack(len(b) + 1) + b + b"\x00"
    return out, off + len(out)


class MonitorEncoder:
    """ttb_msgs/Monitor for a fixed source and channel names: only step, stamp and values change per step."""

    def __init__(self, source: str, names) -> None:
        off, parts = 16, []
        b, off = _string(source, off)
        parts.append(b)
        pad = -off % 4
        parts.append(_ZEROS[:pad] + _U32.pack(len(names)))
        off += pad + 4
        for name in names:
            b, off = _string(name, off)
            parts.append(b)
        pad = -off % 4
        off += pad + 4                                     # the values' length field
        self._pad_len = _ZEROS[:pad]
        self._pad_data = _ZEROS[:-off % 8]
        self._middle = b"".join(parts)
        self.names = tuple(names)

    def encode(self, mon: core.Monitor, dt_ns: int) -> bytes:
        ns = mon.step * dt_ns
        v = np.ascontiguousarray(mon.values, dtype=np.float64)
        return b"".join((HEADER, _PREFIX.pack(mon.step, ns // 1_000_000_000, ns % 1_000_000_000), self._middle,
                         self._pad_len, _U32.pack(v.size), self._pad_data if v.size else b"", v.tobytes()))


class AckEncoder:
    """ttb_msgs/Ack of one node: step, stamp, events, node name."""

    def __init__(self, node: str) -> None:
        self._node, _ = _string(node, 20)

    def encode(self, step: int, dt_ns: int, events: int = 0) -> bytes:
        ns = step * dt_ns if step < 2**63 else 0          # the ready handshake carries stamp 0
        return HEADER + _PREFIX.pack(step, ns // 1_000_000_000, ns % 1_000_000_000) + _U32.pack(events) + self._node


def ack_fields(data: bytes) -> tuple[int, int, str]:
    """(step, events, node) of a serialised ttb_msgs/Ack."""
    step = _PREFIX.unpack_from(data, 4)[0]
    events, n = struct.unpack_from("<II", data, 20)
    return step, events, data[28:28 + n - 1].decode()


_STEP_MSG = struct.Struct("<QiId")                       # step, stamp, dt_s (already aligned to 8)


def encode_step(step: int, dt_ns: int, dt_s: float) -> bytes:
    """ttb_msgs/Step."""
    ns = step * dt_ns
    return HEADER + _STEP_MSG.pack(step, ns // 1_000_000_000, ns % 1_000_000_000, dt_s)


_CLOCK_MSG = struct.Struct("<iI")


def encode_clock(ns: int) -> bytes:
    """rosgraph_msgs/Clock of a sim time in ns."""
    return HEADER + _CLOCK_MSG.pack(ns // 1_000_000_000, ns % 1_000_000_000)


def encode_control(step: int, dt_ns: int, command: int, reason: str) -> bytes:
    """ttb_msgs/Control: step, stamp, command (uint8), reason (zero padding, unlike rclpy's serialiser)."""
    ns = step * dt_ns
    text, _ = _string(reason, 17)
    return HEADER + _PREFIX.pack(step, ns // 1_000_000_000, ns % 1_000_000_000) + bytes((command,)) + text


_I32 = struct.Struct("<i")


def encode_event(e: core.Event, dt_ns: int) -> bytes:
    """ttb_msgs/Event: step, stamp, severity (uint8), source, code, index (int32), text."""
    ns = e.step * dt_ns
    parts = [HEADER, _PREFIX.pack(e.step, ns // 1_000_000_000, ns % 1_000_000_000), bytes((e.severity,))]
    off = 17
    for s in (e.source, e.code):
        b, off = _string(s, off)
        parts.append(b)
    pad = -off % 4
    parts += [_ZEROS[:pad], _I32.pack(e.index)]
    b, _ = _string(e.text, off + pad + 4)
    parts.append(b)
    return b"".join(parts)
