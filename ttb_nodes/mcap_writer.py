"""A lean MCAP writer for the logger's hot path: chunked, indexed, with a summary (MCAP spec, mcap.dev/spec).

Why not ``mcap.writer.Writer``: it builds a record object per message and packs it field by field, about
7 us per message, 14 messages a step of paper-new, about 5 % of the node set's time (measured with a
sampling profiler). Here a message is one ``struct.pack`` of its record header appended to the chunk
buffer with its bytes, and one (log_time, offset) pair appended to its channel's index: about 1.5 us.
Everything else follows the spec and what the ``mcap`` library writes, which still reads, validates and
indexes these files in the tests (tests/test_bag.py, rosbags, ``rerun mcap check``):

- data section: magic, Header (profile, library), then the Schema and Channel records (before any chunk, so
  a streaming reader knows them first), then per chunk a Chunk record (message start/end time,
  uncompressed size and CRC-32, compression ``lz4`` (frame format), ``zstd`` or ``""``, the records)
  followed by one Message Index record per channel in it (offsets into the uncompressed records);
  Data End with data_section_crc 0 (not computed, as the library);
- summary section: the Schema and Channel records again, Statistics, one Chunk Index per chunk (with the
  file offsets of its message indexes), then the Summary Offset records of each group;
- Footer (summary start, summary offset start, CRC-32 of the summary section through the footer's
  offsets), magic.
Message ``sequence`` is 0, as the library writes by default. Attachments and metadata records are not used.
"""
from __future__ import annotations

import struct
import zlib
from array import array

MAGIC = b"\x89MCAP0\r\n"
OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06
OP_MESSAGE_INDEX, OP_CHUNK_INDEX, OP_STATISTICS, OP_SUMMARY_OFFSET, OP_DATA_END = 0x07, 0x08, 0x0B, 0x0E, 0x0F

_REC = struct.Struct("<BQ")                      # opcode, content length
_MSG = struct.Struct("<BQHIQQ")                  # Message record header: opcode, length, channel, sequence, times
_MSG_FIXED = 2 + 4 + 8 + 8
_U16, _U32, _U64 = struct.Struct("<H"), struct.Struct("<I"), struct.Struct("<Q")


def _string(s: str) -> bytes:
    b = s.encode()
    return _U32.pack(len(b)) + b


def _record(op: int, content: bytes) -> bytes:
    return _REC.pack(op, len(content)) + content


def _compressor(compression: str):
    if compression == "lz4":
        import lz4.frame
        return lz4.frame.compress
    if compression == "zstd":
        import zstandard
        return zstandard.ZstdCompressor().compress
    if compression == "":
        return None
    raise ValueError(f"MCAP chunk compression {compression!r}: expected 'lz4', 'zstd' or ''")


class McapWriter:
    """Append-only MCAP file on a binary stream: ``start``, ``register_schema`` / ``register_channel``,
    ``add_message`` (hot), ``finish``. Chunks are closed once their records exceed ``chunk_size`` bytes."""

    def __init__(self, stream, chunk_size: int = 4 * 1024 * 1024, compression: str = "lz4"):
        self._f = stream
        self._chunk_size = int(chunk_size)
        self._compression = compression
        self._compress = _compressor(compression)
        self._pos = 0                                  # bytes written so far (the file offset)
        self._schemas: list[bytes] = []                # record bytes, for the summary
        self._channels: list[bytes] = []
        self._chunk_indexes: list[bytes] = []
        self._counts: dict[int, int] = {}
        self._buf = bytearray()
        self._index: dict[int, array] = {}             # channel: flat (log_time, offset) pairs of the open chunk
        self._t0 = self._t1 = None                     # open chunk's message time range
        self._n_messages = 0
        self._t_min = self._t_max = None
        self._started = self._finished = False

    def _write(self, data) -> None:
        self._f.write(data)
        self._pos += len(data)

    # set-up -------------------------------------------------------------------------------------------
    def start(self, profile: str, library: str) -> None:
        self._write(MAGIC + _record(OP_HEADER, _string(profile) + _string(library)))
        self._started = True

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        sid = len(self._schemas) + 1                   # 0 is reserved ("no schema")
        rec = _record(OP_SCHEMA, _U16.pack(sid) + _string(name) + _string(encoding) + _U32.pack(len(data)) + data)
        self._schemas.append(rec)
        self._write(rec)
        return sid

    def register_channel(self, topic: str, message_encoding: str, schema_id: int, metadata=None) -> int:
        if self._n_messages:
            raise RuntimeError("McapWriter: register every channel before the first message")
        cid = len(self._channels)
        meta = b"".join(_string(k) + _string(v) for k, v in (metadata or {}).items())
        rec = _record(OP_CHANNEL, _U16.pack(cid) + _U16.pack(schema_id) + _string(topic) + _string(message_encoding)
                      + _U32.pack(len(meta)) + meta)
        self._channels.append(rec)
        self._counts[cid] = 0
        self._index[cid] = array("Q")
        self._write(rec)
        return cid

    # hot path ---------------------------------------------------------------------------------------
    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int) -> None:
        """One Message record into the open chunk (MCAP spec: Message, op 0x05)."""
        buf = self._buf
        idx = self._index[channel_id]
        idx.append(log_time)
        idx.append(len(buf))
        buf += _MSG.pack(OP_MESSAGE, _MSG_FIXED + len(data), channel_id, 0, log_time, publish_time)
        buf += data
        self._counts[channel_id] += 1
        self._n_messages += 1
        if self._t0 is None:
            self._t0 = self._t1 = log_time
        elif log_time < self._t0:
            self._t0 = log_time
        elif log_time > self._t1:
            self._t1 = log_time
        if len(buf) >= self._chunk_size:
            self._close_chunk()

    # chunks -----------------------------------------------------------------------------------------
    def _close_chunk(self) -> None:
        """Chunk record, its message indexes, and its Chunk Index for the summary."""
        if self._t0 is None:
            return
        raw = bytes(self._buf)
        packed = self._compress(raw) if self._compress is not None else raw
        t0, t1 = self._t0, self._t1
        content = (_U64.pack(t0) + _U64.pack(t1) + _U64.pack(len(raw)) + _U32.pack(zlib.crc32(raw))
                   + _string(self._compression) + _U64.pack(len(packed)))
        chunk_start = self._pos
        self._write(_REC.pack(OP_CHUNK, len(content) + len(packed)) + content)
        self._write(packed)
        chunk_length = self._pos - chunk_start
        offsets = []
        index_start = self._pos
        for cid, idx in self._index.items():
            if not idx:
                continue
            pairs = idx.tobytes()
            offsets.append(_U16.pack(cid) + _U64.pack(self._pos))
            self._write(_record(OP_MESSAGE_INDEX, _U16.pack(cid) + _U32.pack(len(pairs)) + pairs))
            self._index[cid] = array("Q")
        offs = b"".join(offsets)
        self._chunk_indexes.append(_record(OP_CHUNK_INDEX, _U64.pack(t0) + _U64.pack(t1) + _U64.pack(chunk_start)
                                           + _U64.pack(chunk_length) + _U32.pack(len(offs)) + offs
                                           + _U64.pack(self._pos - index_start) + _string(self._compression)
                                           + _U64.pack(len(packed)) + _U64.pack(len(raw))))
        self._t_min = t0 if self._t_min is None else min(self._t_min, t0)
        self._t_max = t1 if self._t_max is None else max(self._t_max, t1)
        self._buf = bytearray()
        self._t0 = self._t1 = None

    # end --------------------------------------------------------------------------------------------
    def finish(self) -> None:
        """Last chunk, Data End, summary, summary offsets, Footer, magic (idempotent; the stream stays open)."""
        if self._finished:
            return
        self._finished = True
        self._close_chunk()
        self._write(_record(OP_DATA_END, _U32.pack(0)))
        summary_start = self._pos
        parts, groups = [], []
        pos = summary_start

        def group(op: int, records) -> None:
            nonlocal pos
            data = b"".join(records)
            if data:
                groups.append(_record(OP_SUMMARY_OFFSET, bytes((op,)) + _U64.pack(pos) + _U64.pack(len(data))))
                parts.append(data)
                pos += len(data)

        counts = b"".join(_U16.pack(c) + _U64.pack(n) for c, n in self._counts.items())
        stats = (_U64.pack(self._n_messages) + _U16.pack(len(self._schemas)) + _U32.pack(len(self._channels))
                 + _U32.pack(0) + _U32.pack(0) + _U32.pack(len(self._chunk_indexes))
                 + _U64.pack(self._t_min or 0) + _U64.pack(self._t_max or 0) + _U32.pack(len(counts)) + counts)
        group(OP_SCHEMA, self._schemas)
        group(OP_CHANNEL, self._channels)
        group(OP_STATISTICS, [_record(OP_STATISTICS, stats)])
        group(OP_CHUNK_INDEX, self._chunk_indexes)
        offset_start = pos
        summary = b"".join(parts) + b"".join(groups)
        footer_head = _REC.pack(OP_FOOTER, 20) + _U64.pack(summary_start) + _U64.pack(offset_start)
        crc = zlib.crc32(footer_head, zlib.crc32(summary))
        self._write(summary)
        self._write(footer_head + _U32.pack(crc) + MAGIC)
