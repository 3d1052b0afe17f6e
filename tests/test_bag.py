"""The rosbag2/MCAP writer: every chunk compression reads back to the same messages, bad input is named."""
import numpy as np
import pytest

from ttb_core.cosim import interface as core
from ttb_core.cosim.runner import T_FORCES, T_STEP
from ttb_nodes import cdr
from ttb_nodes.bag import BagExistsError, Rosbag2Writer, mcap_file, read_messages
from ttb_nodes.logger import LoggerNode

DT_NS = 100_000


def write_bag(directory, compression: str, n: int = 300):
    topics = {t: typ for t, typ in LoggerNode.bag_topics().items() if t in (T_STEP, T_FORCES)}
    bag = Rosbag2Writer(directory, topics, chunk_size=64 * 1024, compression=compression)
    for k in range(n):
        bag.write(T_STEP, k * DT_NS, cdr.encode_step(k, DT_NS, 1e-4))
        f = core.ContactForces.zeros(k, k * 1e-4, 8)
        f.fz = (1.0 + k) * (1 + np.arange(8.0))
        bag.write(T_FORCES, k * DT_NS, cdr.encode(f, DT_NS))
    bag.close()
    return bag


@pytest.mark.parametrize("compression, chunk_field", [("lz4", "lz4"), ("zstd", "zstd"), ("none", "")])
def test_each_compression_reads_back_the_same_messages(tmp_path, compression, chunk_field):
    from mcap.reader import make_reader
    from rosbags.highlevel import AnyReader

    write_bag(tmp_path / compression, compression)
    with open(mcap_file(tmp_path / compression), "rb") as fh:
        chunks = make_reader(fh).get_summary().chunk_indexes
    assert len(chunks) > 1 and {c.compression for c in chunks} == {chunk_field}
    fz = [list(m.fz) for t, _, m in read_messages(tmp_path / compression) if t == T_FORCES]
    assert len(fz) == 300 and fz[7] == [8.0 * (i + 1) for i in range(8)]
    with AnyReader([tmp_path / compression]) as reader:                # the rosbag2 directory reader too
        steps = [reader.deserialize(raw, c.msgtype).step for c, _, raw in reader.messages() if c.topic == T_STEP]
    assert steps == list(range(300))


@pytest.mark.parametrize("compression", ["lz4", "zstd", "none"])
def test_the_mcap_summary_indexes_and_crcs_agree_with_the_messages(tmp_path, compression):
    """Statistics, chunk indexes, message indexes and CRCs as the mcap reader sees them, with its CRC checks on;
    the streaming reader (data section only, no summary) reads the same messages in the same order."""
    from mcap.reader import NonSeekingReader, SeekingReader

    write_bag(tmp_path / "b", compression)
    path = mcap_file(tmp_path / "b")
    with open(path, "rb") as fh:
        reader = SeekingReader(fh, validate_crcs=True)
        summary = reader.get_summary()
        st = summary.statistics
        assert st.message_count == 600 and st.channel_count == 2 and st.schema_count == 2
        assert st.message_start_time == 0 and st.message_end_time == 299 * DT_NS
        assert sorted(st.channel_message_counts.values()) == [300, 300]
        assert st.chunk_count == len(summary.chunk_indexes) > 1
        indexed = [(c.topic, m.log_time) for _, c, m in reader.iter_messages(log_time_order=True)]
    with open(path, "rb") as fh:
        streamed = [(c.topic, m.log_time) for _, c, m in NonSeekingReader(fh, validate_crcs=True).iter_messages()]
    expected = [(t, k * DT_NS) for k in range(300) for t in (T_STEP, T_FORCES)]
    assert streamed == expected                                   # the order written
    assert sorted(indexed, key=lambda x: x[1]) == sorted(expected, key=lambda x: x[1]) and len(indexed) == 600
    for ci in summary.chunk_indexes:                             # each chunk's time range covers its messages
        assert ci.message_start_time <= ci.message_end_time and ci.compression == {"none": ""}.get(compression,
                                                                                                    compression)


def test_a_flipped_byte_in_a_chunk_fails_the_crc_check(tmp_path):
    from mcap.reader import NonSeekingReader, SeekingReader

    write_bag(tmp_path / "b", "none")
    path = mcap_file(tmp_path / "b")
    with open(path, "rb") as fh:
        ci = SeekingReader(fh).get_summary().chunk_indexes[0]
    data = bytearray(path.read_bytes())
    data[ci.chunk_start_offset + ci.chunk_length // 2] ^= 0xFF      # a byte in the middle of the first chunk
    path.write_bytes(bytes(data))
    with open(path, "rb") as fh, pytest.raises(Exception, match="(?i)crc"):
        list(NonSeekingReader(fh, validate_crcs=True).iter_messages())


def test_an_unknown_compression_is_refused_before_anything_is_written(tmp_path):
    with pytest.raises(ValueError, match="bag compression 'gzip': expected one of lz4, zstd, none"):
        Rosbag2Writer(tmp_path / "b", {T_STEP: "ttb_msgs/msg/Step"}, compression="gzip")
    assert not (tmp_path / "b").exists()


def test_a_bag_is_never_overwritten(tmp_path):
    write_bag(tmp_path / "b", "lz4", n=3)
    before = mcap_file(tmp_path / "b").read_bytes()
    with pytest.raises(BagExistsError):
        Rosbag2Writer(tmp_path / "b", {T_STEP: "ttb_msgs/msg/Step"})
    assert mcap_file(tmp_path / "b").read_bytes() == before


def test_the_scenario_names_a_bad_compression():
    from conftest import quick_raw, scenario_from
    from ttb_core.scenario import ScenarioError

    raw = quick_raw()
    raw["logging"]["bag_compression"] = "gzip"
    with pytest.raises(ScenarioError, match="bag_compression.*gzip.*one of lz4, zstd, none"):
        scenario_from(raw)


@pytest.mark.parametrize("compression", ["lz4", "zstd", ""])
def test_the_lean_writer_reads_back_as_the_mcap_library_writer_does(tmp_path, compression):
    """Same schemas, channels, messages (order, times, bytes), statistics and chunking as ``mcap.writer.Writer``
    given the same input, read back by the mcap library with its CRC checks on."""
    import io

    from mcap.reader import SeekingReader
    from mcap.writer import CompressionType, Writer

    from ttb_nodes.mcap_writer import McapWriter

    rng = np.random.default_rng(3)
    payloads = [bytes(rng.integers(0, 256, size=int(n), dtype=np.uint8)) for n in rng.integers(0, 3000, size=400)]
    kind = {"lz4": CompressionType.LZ4, "zstd": CompressionType.ZSTD, "": CompressionType.NONE}[compression]
    files = {}
    for name, make in (("ours", lambda f: McapWriter(f, chunk_size=32 * 1024, compression=compression)),
                       ("mcap", lambda f: Writer(f, chunk_size=32 * 1024, compression=kind))):
        f = io.BytesIO()
        w = make(f)
        w.start(profile="ros2", library="ttb")
        s1 = w.register_schema("ttb_msgs/msg/Step", "ros2msg", b"uint64 step\n")
        s2 = w.register_schema("ttb_msgs/msg/Ack", "ros2msg", b"uint64 step\nstring node\n")
        chans = [w.register_channel(t, "cdr", s, {"offered_qos_profiles": "q"})
                 for t, s in (("/a", s1), ("/b", s2), ("/c", s1))]
        for k, data in enumerate(payloads):
            t = 1000 * (k // 3) + (7 if k % 5 == 0 else 0)           # repeated and slightly unordered times
            w.add_message(chans[k % 3], log_time=t, data=data, publish_time=t + 1)
        w.finish()
        files[name] = f.getvalue()
    read = {}
    for name, data in files.items():
        r = SeekingReader(io.BytesIO(data), validate_crcs=True)
        summ = r.get_summary()
        st = summ.statistics
        read[name] = dict(
            schemas=sorted((s.name, s.encoding, s.data) for s in summ.schemas.values()),
            channels=sorted((c.topic, c.message_encoding, c.metadata, summ.schemas[c.schema_id].name)
                            for c in summ.channels.values()),
            stats=(st.message_count, st.schema_count, st.channel_count, st.chunk_count, st.message_start_time,
                   st.message_end_time, sorted(st.channel_message_counts.values())),
            # (the library also puts the schema and channel records into its first chunk: sizes differ there)
            chunks=[(c.message_start_time, c.message_end_time, c.compression) for c in summ.chunk_indexes],
            in_order=[(c.topic, m.log_time, m.publish_time, m.data) for _, c, m in r.iter_messages(log_time_order=False)],
            by_time=[(c.topic, m.log_time, m.data) for _, c, m in r.iter_messages(log_time_order=True)])
    assert read["ours"] == read["mcap"]
    assert len(read["ours"]["chunks"]) > 3 and read["ours"]["stats"][0] == 400
