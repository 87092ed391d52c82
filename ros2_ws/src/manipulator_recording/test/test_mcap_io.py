"""cooa_tuner.mcap_io: files that mcap + mcap-ros2-support AND the independent rosbags reader open with the
same messages; rosbag2 schema text, QoS and metadata conventions; the CDR encoder against rclpy;
throughput; truncated / garbage / missing files; SIGINT, SIGTERM and SIGKILL of a recording process."""
import os
import signal
import subprocess
import sys
import textwrap
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml

from cooa_tuner import mcap_io
from cooa_tuner.mcap_io import McapIOError, McapRecorder, TruncatedRecordingWarning, read_messages

SEP = "=" * 80
NAMES = ("joint1", "joint2", "joint3")


# --------------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------------
def _episode(n=300, seed=0, h=1e-3):
    rng = np.random.default_rng(seed)
    d = {k: rng.standard_normal((n, 3)) for k in ("q", "qd", "tau", "tau_cmd", "q_ref", "qd_ref", "qdd_ref", "v")}
    d["t"] = np.arange(n) * h
    return d


def _write_episode(rec, ep, prefix="", **kw):
    return mcap_io.write_episode(rec, prefix, t=ep["t"], q=ep["q"], qd=ep["qd"], tau=ep["tau"],
                                 tau_cmd=ep["tau_cmd"], q_ref=ep["q_ref"], qd_ref=ep["qd_ref"],
                                 qdd_ref=ep["qdd_ref"], v=ep["v"], **kw)


def _share_file(pkg, name, ext=".msg"):
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) + [sys.prefix]:
        f = Path(prefix, "share", pkg, "msg", name + ext)
        if f.is_file():
            return f
    raise FileNotFoundError(f"{pkg}/msg/{name}{ext}")


def _mcap_summary(path):
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        return make_reader(f).get_summary()


def _padding_mask(layout):
    mask = np.ones(layout.size, dtype=bool)
    for off, n in layout.padding:
        mask[off:off + n] = False
    return mask


def _same_but_padding(ours: bytes, theirs: bytes, mask):
    """Equal byte for byte except alignment padding (Fast-CDR leaves it uninitialised; rclpy's buffer may
    also carry a few uninitialised bytes past the end)."""
    assert len(theirs) >= len(ours)
    a = np.frombuffer(ours, np.uint8)
    b = np.frombuffer(theirs[:len(ours)], np.uint8)
    bad = np.nonzero((a != b) & mask)[0]
    assert bad.size == 0, f"bytes differ at {bad.tolist()}"


# --------------------------------------------------------------------------------------------------
# schema text, type hashes, QoS
# --------------------------------------------------------------------------------------------------
def test_definition_text_is_rosbag2s():
    text = mcap_io.message_definition("sensor_msgs/msg/JointState")
    expected = (_share_file("sensor_msgs", "JointState").read_text()
                + "\n" + SEP + "\nMSG: std_msgs/Header\n" + _share_file("std_msgs", "Header").read_text()
                + "\n" + SEP + "\nMSG: builtin_interfaces/Time\n"
                + _share_file("builtin_interfaces", "Time").read_text())
    assert text == expected
    assert mcap_io.message_definition("sensor_msgs/JointState") == text   # pkg/Type accepted
    # dependencies sorted, each once, depth first (MarkerArray -> Marker -> ...)
    ma = mcap_io.message_definition("visualization_msgs/msg/MarkerArray")
    heads = [line for line in ma.splitlines() if line.startswith("MSG: ")]
    assert len(heads) == len(set(heads)) and heads[0] == "MSG: visualization_msgs/Marker"
    assert all(ma.split("\n" + SEP + "\n")[i + 1].startswith(h + "\n") for i, h in enumerate(heads))


TYPES = ["sensor_msgs/msg/JointState", "std_msgs/msg/Float64MultiArray", "rosgraph_msgs/msg/Clock",
         "trajectory_msgs/msg/JointTrajectoryPoint", "visualization_msgs/msg/MarkerArray",
         "manipulator_interfaces/msg/EpisodeMetrics", "manipulator_interfaces/msg/TuningProgress",
         "manipulator_interfaces/msg/PlantTiming"]


@pytest.mark.parametrize("tname", TYPES)
def test_definition_parses_in_rosbags_and_hashes_like_rosidl(tname):
    """The independent rosbags msg parser accepts the text, and the RIHS01 hash it computes from it
    equals the one rosidl generated (the .json next to the .msg): the text is complete and exact."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    text = mcap_io.message_definition(tname)
    types = get_types_from_msg(text, tname)
    assert tname in types
    store = get_typestore(Stores.EMPTY)
    store.register(types)
    assert mcap_io.type_hash(tname).startswith("RIHS01_")
    assert store.hash_rihs01(tname) == mcap_io.type_hash(tname)
    # and mcap_ros2 builds a decoder from it
    from mcap_ros2._dynamic import generate_dynamic

    assert tname in generate_dynamic(tname, text)


def test_unknown_type_definition():
    with pytest.raises(McapIOError, match="no .msg definition"):
        mcap_io.message_definition("nonexistent_pkg/msg/Foo")
    with pytest.raises(McapIOError):
        mcap_io.normalize_type_name("not a type")


def test_qos_yaml():
    from rosbags.rosbag2.metadata import parse_qos
    from rosbags.interfaces import QosDurability, QosHistory, QosReliability

    text = mcap_io.qos_profiles_yaml()
    (p,) = yaml.safe_load(text)
    assert p["reliability"] == "reliable" and p["durability"] == "volatile" and p["depth"] == 10
    assert p["deadline"] == {"sec": 9223372036, "nsec": 854775807}
    (q,) = parse_qos(text)
    assert (q.history, q.reliability, q.durability) == (QosHistory.KEEP_LAST, QosReliability.RELIABLE,
                                                         QosDurability.VOLATILE)
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    (r,) = yaml.safe_load(mcap_io.qos_profiles_yaml([QoSProfile(depth=5,
                                                                reliability=ReliabilityPolicy.BEST_EFFORT)]))
    assert r["reliability"] == "best_effort" and r["depth"] == 5


# --------------------------------------------------------------------------------------------------
# CDR encoder vs rclpy.serialization
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("frame_id", ["", "w", "world", "base_link_x"])
@pytest.mark.parametrize("sizes", [(3, 3, 3), (3, 0, 3), (3, 3, 0), (0, 0, 0), (1, 2, 3)])
def test_joint_state_encoder_matches_rclpy(frame_id, sizes):
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import JointState

    rng = np.random.default_rng(sum(sizes) + len(frame_id))
    names = NAMES[:max(sizes)] if max(sizes) else ()
    pos, vel, eff = (rng.standard_normal(n) for n in sizes)
    stamp = 1_234_567_891_011
    ours = mcap_io.encode_joint_state(stamp, names, pos, vel, eff, frame_id=frame_id)
    msg = JointState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 10**9)
    msg.header.frame_id = frame_id
    msg.name, msg.position, msg.velocity, msg.effort = list(names), pos.tolist(), vel.tolist(), eff.tolist()
    lay = mcap_io._joint_state_layout(tuple(names), frame_id, *sizes)
    _same_but_padding(ours, serialize_message(msg), _padding_mask(lay))
    assert all(ours[o:o + n] == bytes(n) for o, n in lay.padding)   # ours: zeroed padding
    back = deserialize_message(ours, JointState)
    assert back == msg


@pytest.mark.parametrize("n", [0, 1, 3, 7])
def test_float64_array_encoder_matches_rclpy(n):
    from rclpy.serialization import deserialize_message, serialize_message
    from std_msgs.msg import Float64MultiArray

    data = np.linspace(-1, 2, n)
    ours = mcap_io.encode_float64_array(data)
    msg = Float64MultiArray(data=data.tolist())
    _same_but_padding(ours, serialize_message(msg), _padding_mask(mcap_io._float64_array_layout(n)))
    assert deserialize_message(ours, Float64MultiArray) == msg


def test_bulk_episode_bytes_equal_rclpy_messages(tmp_path):
    """The bulk (numpy) rows of write_episode decode with rclpy to exactly the messages the live nodes build."""
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    ep = _episode(50)
    path = tmp_path / "e.mcap"
    with McapRecorder(path) as rec:
        _write_episode(rec, ep)
    reader = mcap_io.RecordingReader(path)
    by_topic = {}
    for m in reader.iter_raw():
        by_topic.setdefault(m.topic, []).append(m)
    for i in (0, 17, 49):
        js = deserialize_message(by_topic["/joint_states"][i].data, JointState)
        assert list(js.name) == list(NAMES) and js.header.frame_id == ""
        assert js.header.stamp.sec * 10**9 + js.header.stamp.nanosec == round(ep["t"][i] * 1e9)
        assert np.array_equal(js.position, ep["q"][i]) and np.array_equal(js.effort, ep["tau"][i])
        cmd = deserialize_message(by_topic["/joint_torques"][i].data, Float64MultiArray)
        assert np.array_equal(cmd.data, ep["tau_cmd"][i]) and len(cmd.layout.dim) == 0
        err = deserialize_message(by_topic["/tracking_error"][i].data, JointState)
        assert np.array_equal(err.position, ep["q_ref"][i] - ep["q"][i])
        assert np.array_equal(err.velocity, ep["v"][i]) and np.array_equal(err.effort, ep["tau_cmd"][i])
        ref = deserialize_message(by_topic["/reference"][i].data, JointState)
        assert np.array_equal(ref.effort, ep["qdd_ref"][i])


# --------------------------------------------------------------------------------------------------
# round trips: mcap + mcap_ros2, rosbags
# --------------------------------------------------------------------------------------------------
def _check_episode_decoded(decoded_by_topic, ep, prefix, n, offset_ns=0):
    js = decoded_by_topic[prefix + "/joint_states"]
    assert len(js) == n
    for i in (0, n // 2, n - 1):
        lt, m = js[i]
        assert lt == round(ep["t"][i] * 1e9) + offset_ns
        assert m.header.stamp.sec * 10**9 + m.header.stamp.nanosec == lt
        assert list(m.name) == list(NAMES)
        np.testing.assert_array_equal(np.asarray(m.position), ep["q"][i])
        np.testing.assert_array_equal(np.asarray(m.velocity), ep["qd"][i])
        np.testing.assert_array_equal(np.asarray(m.effort), ep["tau"][i])
        np.testing.assert_array_equal(np.asarray(decoded_by_topic[prefix + "/joint_torques"][i][1].data),
                                      ep["tau_cmd"][i])
        ref = decoded_by_topic[prefix + "/reference"][i][1]
        np.testing.assert_array_equal(np.asarray(ref.position), ep["q_ref"][i])
        np.testing.assert_array_equal(np.asarray(ref.velocity), ep["qd_ref"][i])
        err = decoded_by_topic[prefix + "/tracking_error"][i][1]
        np.testing.assert_array_equal(np.asarray(err.position), ep["q_ref"][i] - ep["q"][i])


def test_single_file_roundtrip_mcap_and_rosbags(tmp_path):
    from builtin_interfaces.msg import Time
    from rosgraph_msgs.msg import Clock

    ep = _episode(300)
    path = tmp_path / "one.mcap"
    with McapRecorder(path, chunk_size=16 * 1024) as rec:
        assert _write_episode(rec, ep, "/pid/step") == 4 * 300
        rec.write("/clock", Clock(clock=Time(sec=3, nanosec=5)), 3_000_000_005)   # rclpy object
        rec.add_metadata("run", {"controller": "pid"})
    # --- mcap + mcap_ros2
    got = {}
    for topic, tname, lt, msg in read_messages(path):
        got.setdefault(topic, []).append((lt, msg))
        assert tname == mcap_io.EPISODE_TOPICS.get(topic[len("/pid/step"):], "rosgraph_msgs/msg/Clock")
    _check_episode_decoded(got, ep, "/pid/step", 300)
    assert got["/clock"][0][1].clock.sec == 3 and got["/clock"][0][1].clock.nanosec == 5
    # --- file structure: ros2 profile, schemas, channels, summary
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        r = make_reader(f)
        header = r.get_header()
        summ = r.get_summary()
        metas = {m.name: m.metadata for m in r.iter_metadata()}
    assert header.profile == "ros2" and header.library.startswith("cooa_tuner.mcap_io/")
    assert summ.statistics.message_count == 1201 and summ.statistics.chunk_count > 1
    for sch in summ.schemas.values():
        assert sch.encoding == "ros2msg" and sch.data.decode() == mcap_io.message_definition(sch.name)
        assert sch.name.count("/") == 2
    for ch in summ.channels.values():
        assert ch.message_encoding == "cdr"
        assert yaml.safe_load(ch.metadata["offered_qos_profiles"])[0]["reliability"] == "reliable"
        assert ch.metadata["topic_type_hash"] == mcap_io.type_hash(summ.schemas[ch.schema_id].name)
    assert all(ci.compression == "zstd" for ci in summ.chunk_indexes)
    assert metas["run"] == {"controller": "pid"}
    bag = yaml.safe_load(metas["rosbag2"]["serialized_metadata"])
    assert bag["version"] == 9 and bag["message_count"] == 1201 and bag["storage_identifier"] == "mcap"
    # --- the independent rosbags reader (its own MCAP parser, its own CDR decoder)
    from rosbags.highlevel import AnyReader

    with AnyReader([path]) as reader:
        rb = {}
        for conn, ts, raw in reader.messages():
            rb.setdefault(conn.topic, []).append((ts, reader.deserialize(raw, conn.msgtype)))
        qos = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
    _check_episode_decoded(rb, ep, "/pid/step", 300)
    assert rb["/clock"][0][1].clock.sec == 3
    assert all(len(q) == 1 and q[0].depth == 10 for q in qos.values())


def test_directory_form_metadata_yaml(tmp_path):
    ep1, ep2 = _episode(200, 1), _episode(120, 2)
    out = tmp_path / "bag"
    with McapRecorder(out) as rec:
        _write_episode(rec, ep1, mcap_io.episode_prefix("pid", "train-ic1"))
        _write_episode(rec, ep2, mcap_io.episode_prefix("nn pid", "2nd"), time_offset_ns=5 * 10**9,
                       metrics={"candidate": 0, "scenario": "2nd", "cost": 1.5, "itse_per_joint": [1.0, 2.0, 3.0]})
    assert sorted(p.name for p in out.iterdir()) == ["bag_0.mcap", "metadata.yaml"]
    info = yaml.safe_load((out / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap" and info["ros_distro"]
    assert info["relative_file_paths"] == ["bag_0.mcap"]
    stats = _mcap_summary(out / "bag_0.mcap").statistics
    n = 4 * 200 + 4 * 120 + 1
    assert info["message_count"] == stats.message_count == n
    assert info["starting_time"]["nanoseconds_since_epoch"] == stats.message_start_time == 0
    assert info["duration"]["nanoseconds"] == stats.message_end_time - stats.message_start_time
    assert info["duration"]["nanoseconds"] == 5 * 10**9 + round(ep2["t"][-1] * 1e9)
    assert info["files"][0]["message_count"] == n
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]}
    assert counts["/pid/train_ic1/joint_states"] == 200 and counts["/nn_pid/n2nd/tracking_error"] == 120
    assert counts["/nn_pid/n2nd/episode_metrics"] == 1 and sum(counts.values()) == n
    for t in info["topics_with_message_count"]:
        md = t["topic_metadata"]
        assert md["serialization_format"] == "cdr" and md["type_description_hash"].startswith("RIHS01_")
        assert md["offered_qos_profiles"][0]["reliability"] == "reliable"
    # rosbags reads the directory through metadata.yaml and checks every type hash against the schema text
    from rosbags.highlevel import AnyReader

    with AnyReader([out]) as reader:
        assert reader.message_count == n
        rb = {}
        for conn, ts, raw in reader.messages():
            rb.setdefault(conn.topic, []).append((ts, reader.deserialize(raw, conn.msgtype)))
    _check_episode_decoded(rb, ep1, "/pid/train_ic1", 200)
    assert rb["/nn_pid/n2nd/joint_states"][0][0] == 5 * 10**9
    metrics = rb["/nn_pid/n2nd/episode_metrics"][0][1]
    assert metrics.scenario == "2nd" and metrics.cost == 1.5 and list(metrics.itse_per_joint) == [1, 2, 3]
    # our reader on the directory
    got = {}
    for topic, _, lt, msg in read_messages(out):
        got.setdefault(topic, []).append((lt, msg))
    _check_episode_decoded(got, ep2, "/nn_pid/n2nd", 120, offset_ns=5 * 10**9)
    assert mcap_io.recording_info(out)["message_count"] == n


def test_existing_output_and_closed_recorder(tmp_path):
    p = tmp_path / "x.mcap"
    rec = McapRecorder(p)
    rec.close()
    rec.close()                                   # twice is fine
    with pytest.raises(McapIOError):
        rec.write("/a", b"\x00\x01\x00\x00", 0)
    with pytest.raises(McapIOError, match="exists"):
        McapRecorder(p)
    McapRecorder(p, overwrite=True).close()
    with McapRecorder(tmp_path / "d") as r:
        r.add_topic("/a", "std_msgs/msg/Float64MultiArray")
    with pytest.raises(McapIOError, match="exists"):
        McapRecorder(tmp_path / "d")
    with pytest.raises(McapIOError):              # raw bytes on a topic never added
        with McapRecorder(tmp_path / "y.mcap") as r:
            r.write("/b", b"\x00\x01\x00\x00", 0)
    with pytest.raises(ValueError):
        with McapRecorder(tmp_path / "z.mcap") as r:
            mcap_io.write_episode(r, t=np.arange(5), q=np.zeros((4, 3)), qd=np.zeros((5, 3)), tau=np.zeros((5, 3)))


def test_throughput_10s_episode(tmp_path):
    """10 s at 1 kHz x 4 topics (40k messages) in at most a few seconds."""
    ep = _episode(10_000)
    path = tmp_path / "bench.mcap"
    t0 = time.perf_counter()
    with McapRecorder(path) as rec:
        n = _write_episode(rec, ep)
    dt = time.perf_counter() - t0
    print(f"\nwrite_episode: {n} messages in {dt:.3f} s = {n / dt:.0f} messages/s, "
          f"{path.stat().st_size / 1e6:.2f} MB")
    assert n == 40_000 and dt < 3.0
    t0 = time.perf_counter()
    count = sum(1 for _ in mcap_io.RecordingReader(path).iter_raw())
    print(f"raw read: {count} messages in {time.perf_counter() - t0:.3f} s")
    assert count == 40_000


# --------------------------------------------------------------------------------------------------
# bad files
# --------------------------------------------------------------------------------------------------
def test_missing_garbage_empty_files(tmp_path):
    with pytest.raises(McapIOError, match="no such file"):
        read_messages(tmp_path / "nope.mcap")
    (tmp_path / "garbage.mcap").write_bytes(os.urandom(5000))
    with pytest.raises(McapIOError, match="not an MCAP"):
        read_messages(tmp_path / "garbage.mcap")
    (tmp_path / "empty.mcap").write_bytes(b"")
    with pytest.raises(McapIOError, match="empty"):
        read_messages(tmp_path / "empty.mcap")
    (tmp_path / "text.mcap").write_text("hello, not a recording\n")
    with pytest.raises(ValueError):               # McapIOError is a ValueError too
        read_messages(tmp_path / "text.mcap")
    (tmp_path / "emptydir").mkdir()
    with pytest.raises(McapIOError, match="no .mcap"):
        read_messages(tmp_path / "emptydir")


def _foreign_file(path, schema_name, encoding, data):
    from mcap.writer import Writer

    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile="ros2", library="test")
        sid = w.register_schema(schema_name, encoding, data)
        cid = w.register_channel("/foreign", "cdr", sid)
        w.add_message(cid, 1, b"\x00\x01\x00\x00\x05\x00\x00\x00", 1)
        w.finish()


def test_unknown_schema(tmp_path):
    _foreign_file(tmp_path / "pb.mcap", "foo.Bar", "protobuf", b"\x01\x02")
    with pytest.raises(McapIOError, match="unknown schema encoding 'protobuf'"):
        list(read_messages(tmp_path / "pb.mcap"))
    _foreign_file(tmp_path / "bad.mcap", "foo_msgs/msg/Bar", "ros2msg", b"foo_msgs/Missing thing\n")
    with pytest.raises(McapIOError, match="unknown schema|cannot decode"):
        list(read_messages(tmp_path / "bad.mcap"))
    # a self-contained definition of a type nobody installed still decodes
    _foreign_file(tmp_path / "ok.mcap", "nonexistent_pkg/msg/Foo", "ros2msg", b"int32 x\n")
    (m,) = list(read_messages(tmp_path / "ok.mcap"))
    assert m[1] == "nonexistent_pkg/msg/Foo" and m[3].x == 5


def test_truncated_file_reads_up_to_last_complete_chunk(tmp_path):
    ep = _episode(2000)
    path = tmp_path / "full.mcap"
    with McapRecorder(path, chunk_size=8 * 1024) as rec:
        _write_episode(rec, ep)
    full = [(t, lt) for t, _, lt, _ in read_messages(path)]
    data = path.read_bytes()
    summ = _mcap_summary(path)
    chunk_ends = sorted(ci.chunk_start_offset + ci.chunk_length for ci in summ.chunk_indexes)
    for frac in (0.05, 0.3, 0.5, 0.77, 0.999):
        cut = int(len(data) * frac)
        p = tmp_path / f"cut{frac}.mcap"
        p.write_bytes(data[:cut])
        with pytest.warns(TruncatedRecordingWarning):
            got = [(t, lt, m) for t, _, lt, m in read_messages(p)]
        # exactly the messages of the chunks that end before the cut
        expected = sum(1 for end in chunk_ends if end <= cut)
        n_expected = sum(ci_msgs for ci_msgs in _messages_per_chunk(path)[:expected])
        assert len(got) == n_expected, (frac, len(got), n_expected)
        assert [(t, lt) for t, lt, _ in got] == full[:len(got)]
        if frac > 0.2:
            assert len(got) > 0
        assert all(len(m.position) == 3 for t, lt, m in got if t.endswith("joint_states"))
        info = mcap_io.recording_info(p)
        assert info["truncated"] and not info["has_summary"]


def _messages_per_chunk(path):
    """Messages in each complete chunk, straight from mcap's stream reader (stops at a truncation)."""
    from mcap.exceptions import EndOfFile
    from mcap.records import Chunk, Message
    from mcap.stream_reader import StreamReader, breakup_chunk

    class Strict:  # a short read (file ends inside a record) is the end, not a partial record
        def __init__(self, f):
            self.f = f

        def read(self, n):
            d = self.f.read(n)
            if len(d) < n:
                raise EndOfFile()
            return d

    out = []
    with open(path, "rb") as f:
        try:
            for rec in StreamReader(Strict(f), emit_chunks=True).records:
                if isinstance(rec, Chunk):
                    out.append(sum(isinstance(r, Message) for r in breakup_chunk(rec)))
        except EndOfFile:
            pass
    return out


# --------------------------------------------------------------------------------------------------
# signals
# --------------------------------------------------------------------------------------------------
WRITER_SCRIPT = textwrap.dedent("""
    import sys, time
    from cooa_tuner import mcap_io as m
    path, mode = sys.argv[1], sys.argv[2]
    m.install_signal_handlers()
    def loop(rec):
        rec.add_topic("/joint_states", "sensor_msgs/msg/JointState")
        i = 0
        while True:
            rec.write("/joint_states", m.encode_joint_state(i * 10**6, m.JOINT_NAMES, [i, 0, 0], [0, 0, 0],
                                                            [0, 0, 0]), i * 10**6)
            i += 1
            if i == 50:
                print("READY", flush=True)
            if i % 100 == 0:
                time.sleep(0.005)
    if mode == "with":
        with m.McapRecorder(path, chunk_size=4096, flush_interval_s=None) as rec:
            loop(rec)
    else:  # the atexit hook closes it
        loop(m.McapRecorder(path, chunk_size=4096, flush_interval_s=None))
""")


def _start_writer(tmp_path, path, mode):
    script = tmp_path / "writer.py"
    script.write_text(WRITER_SCRIPT)
    proc = subprocess.Popen([sys.executable, str(script), str(path), mode], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "READY"
        t0 = time.monotonic()
        while (not Path(path).exists() or Path(path).stat().st_size < 30_000) and time.monotonic() - t0 < 20:
            time.sleep(0.02)
        assert Path(path).stat().st_size >= 30_000
    except BaseException:
        proc.kill()
        proc.communicate()
        raise
    return proc


@pytest.mark.parametrize("sig,mode", [(signal.SIGINT, "with"), (signal.SIGTERM, "with"),
                                      (signal.SIGTERM, "atexit"), (signal.SIGINT, "atexit")])
def test_sigint_sigterm_close_with_summary(tmp_path, sig, mode):
    path = tmp_path / "sig.mcap"
    proc = _start_writer(tmp_path, path, mode)
    try:
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    # SIGTERM -> SystemExit(128 + 15); SIGINT -> KeyboardInterrupt, which Python ends by re-raising SIGINT
    assert proc.returncode == (143 if sig == signal.SIGTERM else -signal.SIGINT), err
    summ = _mcap_summary(path)
    assert summ is not None and summ.statistics is not None
    with warnings.catch_warnings():
        warnings.simplefilter("error", TruncatedRecordingWarning)
        msgs = list(read_messages(path))
    assert len(msgs) == summ.statistics.message_count > 0
    assert [int(m[3].position[0]) for m in msgs] == list(range(len(msgs)))
    # the indexes are consistent too (log-time order goes through the chunk and message indexes)
    indexed = list(read_messages(path, log_time_order=True))
    assert [int(m[3].position[0]) for m in indexed] == list(range(len(msgs)))


def test_signal_during_bulk_write_is_deferred(tmp_path):
    """SIGTERM arriving in the middle of a bulk write: the write completes, then SystemExit(143)."""
    old = signal.getsignal(signal.SIGTERM)
    path = tmp_path / "defer.mcap"
    rec = McapRecorder(path, chunk_size=2048)
    rec.add_topic("/a", "std_msgs/msg/Float64MultiArray")

    def items():
        for i in range(2000):
            if i == 1000:
                signal.raise_signal(signal.SIGTERM)     # the handler runs now, inside write_many
            yield "/a", mcap_io.encode_float64_array([i]), i, i, i

    try:
        mcap_io.install_signal_handlers((signal.SIGTERM,))
        with pytest.raises(SystemExit) as exc:
            rec.write_many(items())
        assert exc.value.code == 143
    finally:
        signal.signal(signal.SIGTERM, old)
    assert rec.counts["/a"] == 2000
    rec.close()
    msgs = list(read_messages(path, log_time_order=True))
    assert [int(m[3].data[0]) for m in msgs] == list(range(2000))


def test_sigkill_keeps_every_completed_chunk(tmp_path):
    path = tmp_path / "kill.mcap"
    proc = _start_writer(tmp_path, path, "with")
    proc.kill()
    proc.communicate(timeout=10)
    try:  # no footer: mcap's seeking reader finds no summary (or garbage where the footer would be)
        assert _mcap_summary(path) is None
    except Exception:
        pass
    with pytest.warns(TruncatedRecordingWarning):
        msgs = list(read_messages(path))
    assert len(msgs) > 0
    assert len(msgs) == sum(_messages_per_chunk(path))         # all messages of all complete chunks
    assert [int(m[3].position[0]) for m in msgs] == list(range(len(msgs)))
    assert all(m[1] == "sensor_msgs/msg/JointState" and list(m[3].name) == list(NAMES) for m in msgs)
