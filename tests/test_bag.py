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
