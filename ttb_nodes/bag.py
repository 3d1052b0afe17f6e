"""rosbag2 directories written with the ``mcap`` library: ``metadata.yaml`` + one ``.mcap``.

What rosbag2 (Jazzy, metadata version 9) and the ``rosbags`` reader need, and what this writes:
- MCAP header profile ``ros2``; per type a schema with encoding ``ros2msg`` holding the full .msg text with
  every dependency appended after a line of 80 '=' and ``MSG: pkg/Name``; channels with message encoding
  ``cdr``; chunks compressed with lz4 (default), zstd or not at all; ``log_time`` = ``publish_time`` = the
  message's sim-time stamp [ns].
- ``metadata.yaml`` with the counts per topic. The channel metadata ``offered_qos_profiles`` and the one in
  metadata.yaml are the same text: a mismatch makes ``rosbags`` return no messages, silently.
Messages are written as the raw CDR bytes received (no re-serialisation), by ``ttb_nodes.mcap_writer`` (a lean
writer of the same file structure the ``mcap`` library writes, about 5x faster per message; the library still
reads and validates the bags).
"""
from __future__ import annotations

import re
import sys
from pathlib import Path

import yaml

from .mcap_writer import McapWriter

PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32",
              "int64", "uint64", "string", "wstring"}
SEPARATOR = "=" * 80


# chunk compression: lz4 compresses our float-heavy CDR 1.5:1 at about a quarter of zstd's (level 3) cost per
# step, zstd 1.9:1 (measured on a paper-new bag: 29 against 112 us of compression per 0.1 ms step)
COMPRESSION = {"lz4": "lz4", "zstd": "zstd", "none": ""}       # bag_compression -> MCAP chunk compression


class BagExistsError(FileExistsError):
    """The output bag directory exists already: bags are never overwritten."""


def msg_file(pkg: str, name: str) -> Path:
    """The installed .msg file of pkg/Name (the ROS wheels and ttb_msgs install into sys.prefix/share)."""
    for prefix in dict.fromkeys([sys.prefix, *(str(Path(p).parents[2]) for p in sys.path if p.endswith("site-packages"))]):
        p = Path(prefix) / "share" / pkg / "msg" / f"{name}.msg"
        if p.is_file():
            return p
    raise FileNotFoundError(f"message definition {pkg}/msg/{name}.msg not found under {sys.prefix}/share")


def _field_types(text: str, pkg: str) -> list[tuple[str, str]]:
    """Non-primitive field types (pkg, Name) referenced by a .msg text (constants are always primitive)."""
    out = []
    for line in text.splitlines():
        tokens = line.split("#", 1)[0].split()
        if len(tokens) < 2:
            continue
        typ = re.sub(r"(\[.*?\])$", "", tokens[0])
        typ = re.sub(r"<=\d+$", "", typ)
        if typ in PRIMITIVES:
            continue
        out.append((typ.split("/")[0], typ.split("/")[-1]) if "/" in typ else (pkg, typ))
    return out


def ros2msg_definition(type_name: str) -> str:
    """Full ros2msg schema text of 'pkg/msg/Name': its .msg followed by every dependency (rosbag2 format)."""
    pkg, _, name = type_name.split("/")
    main = msg_file(pkg, name).read_text()
    parts, seen, todo = [main.rstrip("\n")], set(), _field_types(main, pkg)
    while todo:
        p, n = todo.pop(0)
        if (p, n) in seen:
            continue
        seen.add((p, n))
        text = msg_file(p, n).read_text()
        parts.append(f"{SEPARATOR}\nMSG: {p}/{n}\n{text.rstrip(chr(10))}")
        todo += _field_types(text, p)
    return "\n".join(parts) + "\n"


# rosbag2 v9 QoS description of our endpoints (reliable, volatile, keep_last 100, default liveliness).
_INF = {"sec": 9223372036, "nsec": 854775807}
QOS_PROFILES = [{"history": "keep_last", "depth": 100, "reliability": "reliable", "durability": "volatile",
                 "deadline": _INF, "lifespan": _INF, "liveliness": "automatic",
                 "liveliness_lease_duration": _INF, "avoid_ros_namespace_conventions": False}]


class _PlainDumper(yaml.SafeDumper):
    """No YAML anchors/aliases: metadata.yaml stays plain for every rosbag2 reader."""

    def ignore_aliases(self, data):
        return True


def _dump(data) -> str:
    return yaml.dump(data, Dumper=_PlainDumper, default_flow_style=False, sort_keys=False)


QOS_TEXT = _dump(QOS_PROFILES).strip()


class Rosbag2Writer:
    """Writes one rosbag2 directory. ``topics``: {topic: 'pkg/msg/Name'}. Refuses a directory holding a bag."""

    def __init__(self, directory: str | Path, topics: dict[str, str], chunk_size: int = 4 * 1024 * 1024,
                 compression: str = "lz4"):
        if compression not in COMPRESSION:
            raise ValueError(f"bag compression {compression!r}: expected one of {', '.join(COMPRESSION)}")
        self.dir = Path(directory)
        if (self.dir / "metadata.yaml").exists() or any(self.dir.glob("*.mcap")):
            raise BagExistsError(f"{self.dir}: holds a bag already; bags are never overwritten (choose another --out)")
        self.dir.mkdir(parents=True, exist_ok=True)
        self.mcap_path = self.dir / f"{self.dir.name}_0.mcap"
        self._file = open(self.mcap_path, "wb")
        self._w = McapWriter(self._file, chunk_size=chunk_size, compression=COMPRESSION[compression])
        self._w.start(profile="ros2", library="ttb")
        self.topics = dict(topics)
        self.counts = {t: 0 for t in topics}
        self._channel: dict[str, int] = {}
        schema_ids: dict[str, int] = {}
        for topic, typ in topics.items():
            if typ not in schema_ids:
                schema_ids[typ] = self._w.register_schema(typ, "ros2msg", ros2msg_definition(typ).encode())
            self._channel[topic] = self._w.register_channel(topic, "cdr", schema_ids[typ],
                                                            {"offered_qos_profiles": QOS_TEXT})
        self.t_min: int | None = None
        self.t_max = 0
        self.closed = False

    def write(self, topic: str, log_time_ns: int, data: bytes) -> None:
        self._w.add_message(self._channel[topic], log_time=log_time_ns, data=data, publish_time=log_time_ns)
        self.counts[topic] += 1
        if self.t_min is None:
            self.t_min = log_time_ns
        self.t_max = max(self.t_max, log_time_ns)

    def close(self) -> None:
        """Finish the MCAP (summary, index) and write metadata.yaml; idempotent."""
        if self.closed:
            return
        self.closed = True
        self._w.finish()
        self._file.close()
        start = self.t_min or 0
        info = {
            "version": 9,
            "storage_identifier": "mcap",
            "relative_file_paths": [self.mcap_path.name],
            "duration": {"nanoseconds": self.t_max - start},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": sum(self.counts.values()),
            "topics_with_message_count": [
                {"topic_metadata": {"name": t, "type": typ, "serialization_format": "cdr",
                                    "offered_qos_profiles": QOS_PROFILES, "type_description_hash": ""},
                 "message_count": self.counts[t]} for t, typ in self.topics.items()],
            "compression_format": "",
            "compression_mode": "",
            "files": [{"path": self.mcap_path.name, "starting_time": {"nanoseconds_since_epoch": start},
                       "duration": {"nanoseconds": self.t_max - start}, "message_count": sum(self.counts.values())}],
            "custom_data": None,
            "ros_distro": "jazzy",
        }
        (self.dir / "metadata.yaml").write_text(_dump({"rosbag2_bagfile_information": info}))


def mcap_file(bag: str | Path) -> Path:
    """The .mcap of a bag directory (or the file itself)."""
    p = Path(bag)
    if p.is_file():
        return p
    if not p.is_dir():
        raise FileNotFoundError(f"{p}: no such bag directory or .mcap file")
    files = sorted(p.glob("*.mcap"))
    if len(files) != 1:
        raise FileNotFoundError(f"{p}: expected exactly one .mcap file, found {len(files)}")
    return files[0]


def read_messages(bag: str | Path, topics=None):
    """Decoded messages of a bag as (topic, log_time_ns, message) with the schemas stored in it (no rclpy)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(mcap_file(bag), "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _schema, channel, message, decoded in reader.iter_decoded_messages(topics=topics, log_time_order=False):
            yield channel.topic, message.log_time, decoded


def read_recording(bag: str | Path, topics=None):
    """A bag's data messages as a ttb_core Recording (the same structure the monolithic runner records).

    ``topics``: decode only these data topics (e.g. ``[T_FORCES, T_TRACK_MONITOR]``; much faster on long runs);
    default: every data topic, the events and the monitors."""
    import numpy as np

    from ttb_core.cosim import interface as core
    from ttb_core.cosim.runner import (T_EVENTS, T_FORCES, T_PATCHES, T_RAILS, T_TRACK_MONITOR, T_VEHICLE_MONITOR,
                                       T_WHEELSETS, Recording)

    classes = {T_WHEELSETS: core.WheelsetStates, T_RAILS: core.RailStates, T_FORCES: core.ContactForces,
               T_PATCHES: core.ContactPatches}
    wanted = [*classes, T_VEHICLE_MONITOR, T_TRACK_MONITOR, T_EVENTS]
    if topics is not None:
        unknown = [t for t in topics if t not in wanted]
        if unknown:
            raise ValueError(f"read_recording: topics {unknown}: expected some of {', '.join(wanted)}")
        wanted = list(topics)
    dt_ns = None
    rec = Recording()
    for topic, _t, m in read_messages(bag, topics=[*wanted, "/ttb/step"]):
        if topic == "/ttb/step":
            dt_ns = dt_ns or int(round(m.dt_s * 1e9))
            continue
        t = m.step * (dt_ns / 1e9)
        if topic in classes:
            cls = classes[topic]
            rec(topic, cls(step=m.step, t=t, **{k: np.asarray(_seq(getattr(m, k)), dtype=d) for k, d in cls.ARRAYS.items()}))
        elif topic == T_EVENTS:
            rec(topic, core.Event(m.step, t, m.severity, m.source, m.code, m.index, m.text))
        else:
            rec(topic, core.Monitor(m.step, t, m.source, tuple(m.names), np.asarray(m.values, dtype=float)))
    return rec


def _seq(v):
    """uint8[] decodes as bytes, other arrays as lists."""
    return list(v) if isinstance(v, (bytes, bytearray)) else v
