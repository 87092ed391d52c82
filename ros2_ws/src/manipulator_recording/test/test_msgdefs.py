"""manipulator_recording.msgdefs: definition texts as rosbag2 writes them, checked against the
independent rosbags parser and rosidl's type hashes for every installed message type; every .msg
primitive (wstring included, issue 9), bounded strings and arrays in a package of our own; QoS in
rosbag2's form.
"""
import glob
import os
import sys
from pathlib import Path

import pytest
import yaml

import manipulator_recording as mr
from manipulator_recording import McapIOError, McapRecorder, msgdefs

SEP = "\n" + "=" * 80 + "\n"


def _share_file(pkg, name, ext=".msg"):
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) + [sys.prefix]:
        f = Path(prefix, "share", pkg, "msg", name + ext)
        if f.is_file():
            return f
    raise FileNotFoundError(f"{pkg}/msg/{name}{ext}")


# -------------------------------------------------------------------------------------------------
# the installed types
# -------------------------------------------------------------------------------------------------
def test_definition_text_is_rosbag2s():
    """JointState: its .msg, then each dependency once, sorted, depth first, spelled as referenced.
    """
    text = mr.message_definition("sensor_msgs/msg/JointState")
    expected = (_share_file("sensor_msgs", "JointState").read_text()
                + SEP + "MSG: std_msgs/Header\n" + _share_file("std_msgs", "Header").read_text()
                + SEP + "MSG: builtin_interfaces/Time\n"
                + _share_file("builtin_interfaces", "Time").read_text())
    assert text == expected
    assert mr.message_definition("sensor_msgs/JointState") == text   # pkg/Type accepted
    ma = mr.message_definition("visualization_msgs/msg/MarkerArray")
    heads = [line for line in ma.splitlines() if line.startswith("MSG: ")]
    assert len(heads) == len(set(heads)) and heads[0] == "MSG: visualization_msgs/Marker"
    assert all(ma.split(SEP)[i + 1].startswith(h + "\n") for i, h in enumerate(heads))


def _installed_types():
    out = []
    for f in sorted(glob.glob(os.path.join(sys.prefix, "share", "*", "msg", "*.msg"))):
        p = Path(f)
        out.append(f"{p.parent.parent.name}/msg/{p.stem}")
    return out


def test_every_installed_type_parses_in_rosbags_and_hashes_like_rosidl():
    """Every .msg of the ROS wheels (156 types): the definition builds, the independent rosbags
    parser accepts it, and the RIHS01 hash rosbags computes from our text equals the one rosidl
    generated (the .json next to the .msg) -- the text is complete and exact. rosbags hashes
    ``char`` as ``uint8`` (types with a char field are left out of the hash comparison, not of the
    parse).
    """
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    types = _installed_types() + ["manipulator_interfaces/msg/EpisodeMetrics",
                                  "manipulator_interfaces/msg/TuningProgress",
                                  "manipulator_interfaces/msg/PlantTiming"]
    assert len(types) > 100
    compared = 0
    for tname in types:
        text = mr.message_definition(tname)
        store = get_typestore(Stores.EMPTY)
        store.register(get_types_from_msg(text, tname))
        h = mr.type_hash(tname)
        assert h.startswith("RIHS01_"), tname
        has_char = any(line.split()[:1] and line.split()[0].split("[")[0] == "char"
                       for part in text.split(SEP) for line in part.splitlines())
        if not has_char:
            assert store.hash_rihs01(tname) == h, tname
            compared += 1
    assert compared >= len(types) - 6


@pytest.mark.parametrize("tname",
                         ["sensor_msgs/msg/JointState", "visualization_msgs/msg/MarkerArray",
                          "manipulator_interfaces/msg/TuningProgress"])
def test_mcap_ros2_builds_a_decoder(tname):
    from mcap_ros2._dynamic import generate_dynamic

    assert tname in generate_dynamic(tname, mr.message_definition(tname))


def test_unknown_type_definition():
    with pytest.raises(McapIOError, match="no .msg definition for 'nonexistent_pkg/msg/Foo'"):
        mr.message_definition("nonexistent_pkg/msg/Foo")
    with pytest.raises(McapIOError, match="invalid ROS message type name"):
        mr.normalize_type_name("not a type")


def test_dependencies_of_field_lines():
    """The parser's view of .msg lines (hand-made expectations)."""
    text = ("# comment: Header is not a field\n"
            "  # indented comment Foo\n"
            "int32 X=3\n"
            "string S=\"Bar baz # no comment\"\n"
            "wstring w\n"
            "wstring<=4 wb\n"
            "string<=10[<=3] sb\n"
            "char c\n"
            "byte[8] by\n"
            "Inner i\n"
            "Inner[] ii\n"
            "other_pkg/Thing[<=2] t\n"
            "other_pkg/msg/Other o\n"
            "---\n"
            "uint64 response\n")
    assert msgdefs.msg_dependencies(text, "my_pkg") == ["my_pkg/Inner", "other_pkg/Thing",
                                                        "other_pkg/msg/Other"]
    assert msgdefs.PRIMITIVE_TYPES == {"bool", "byte", "char", "float32", "float64", "int8",
                                       "uint8", "int16",
                                       "uint16", "int32", "uint32", "int64", "uint64", "string",
                                       "wstring"}


# -------------------------------------------------------------------------------------------------
# a package of our own: every primitive, wstring (issue 9), bounded strings, arrays
# -------------------------------------------------------------------------------------------------
ALL_PRIMITIVES = """\
# every primitive type of a .msg field, bounded strings, every array form
int8 CONST_A = -3
string CONST_S = "a # not a comment"
std_msgs/Header header
bool b
byte by
char ch
float32 f32
float64 f64
int8 i8
uint8 u8
int16 i16
uint16 u16
int32 i32
uint32 u32
int64 i64
uint64 u64
string s
string<=10 bounded_s
float64[3] fixed
int32[] unbounded
uint16[<=4] bounded
string[2] strings_fixed
string<=5[<=3] bounded_strings
Inner inner
Inner[2] inners
rec_test_msgs/Inner[<=2] more_inners
builtin_interfaces/Duration d
float64 with_default 1.5
"""
INNER = "uint8 a\nstring name\n"
WIDE = """\
wstring w
wstring<=8 wb
wstring[2] wa
wstring[<=3] wl
AllPrimitives all
"""


@pytest.fixture
def test_msgs_prefix(tmp_path, monkeypatch):
    """An ament prefix with the package rec_test_msgs (AllPrimitives, Inner, Wide) on
    AMENT_PREFIX_PATH.
    """
    prefix = tmp_path / "prefix"
    (prefix / "share" / "ament_index" / "resource_index" / "packages").mkdir(parents=True)
    (prefix / "share" / "ament_index" / "resource_index" / "packages"
     / "rec_test_msgs").write_text("")
    msg = prefix / "share" / "rec_test_msgs" / "msg"
    msg.mkdir(parents=True)
    (msg / "AllPrimitives.msg").write_text(ALL_PRIMITIVES)
    (msg / "Inner.msg").write_text(INNER)
    (msg / "Wide.msg").write_text(WIDE)
    monkeypatch.setenv("AMENT_PREFIX_PATH",
                       f"{prefix}{os.pathsep}{os.environ.get('AMENT_PREFIX_PATH', '')}")
    msgdefs.clear_caches()
    yield prefix
    msgdefs.clear_caches()


def _all_primitives_text():
    return (ALL_PRIMITIVES
            + SEP + "MSG: builtin_interfaces/Duration\n"
            + _share_file("builtin_interfaces", "Duration").read_text()
            + SEP + "MSG: rec_test_msgs/Inner\n" + INNER
            + SEP + "MSG: std_msgs/Header\n" + _share_file("std_msgs", "Header").read_text()
            + SEP + "MSG: builtin_interfaces/Time\n"
            + _share_file("builtin_interfaces", "Time").read_text())


def test_definition_with_every_primitive_and_array_form(test_msgs_prefix):
    """The text equals the one assembled by hand from the files (dependencies sorted; Inner,
    Inner[2] and rec_test_msgs/Inner[<=2] are one dependency).
    """
    assert mr.message_definition("rec_test_msgs/msg/AllPrimitives") == _all_primitives_text()


def _values(store):
    """An AllPrimitives message (rosbags classes) with a value in every field."""
    import numpy as np

    T = store.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    Duration, Inner = T["builtin_interfaces/msg/Duration"], T["rec_test_msgs/msg/Inner"]
    return T["rec_test_msgs/msg/AllPrimitives"](
        header=Header(stamp=Time(sec=12, nanosec=345), frame_id="world"), b=True, by=0x2B, ch=65,
        f32=np.float32(1.5), f64=-2.25, i8=-8, u8=200, i16=-1600, u16=60000, i32=-32_000_000,
        u32=4_000_000_000, i64=-(2 ** 62), u64=2 ** 63 + 5, s="héllo", bounded_s="ten chars.",
        fixed=np.array([1.0, 2.0, 3.0]), unbounded=np.array([-1, 0, 7], dtype=np.int32),
        bounded=np.array([1, 2], dtype=np.uint16), strings_fixed=["x", "yz"],
        bounded_strings=["a", "bcd"],
        inner=Inner(a=1, name="one"), inners=[Inner(a=2, name="two"), Inner(a=3, name="three")],
        more_inners=[Inner(a=4, name="four")], d=Duration(sec=-2, nanosec=300_000_000),
        with_default=1.5)


def _check_decoded(m):
    assert (m.header.stamp.sec == 12 and m.header.stamp.nanosec == 345
            and m.header.frame_id == "world")
    assert (bool(m.b), int(m.by), int(m.ch)) == (True, 0x2B, 65)
    assert float(m.f32) == 1.5 and float(m.f64) == -2.25
    assert [int(v) for v in (m.i8, m.u8, m.i16, m.u16, m.i32, m.u32, m.i64, m.u64)] == \
        [-8, 200, -1600, 60000, -32_000_000, 4_000_000_000, -(2 ** 62), 2 ** 63 + 5]
    assert (m.s, m.bounded_s) == ("héllo", "ten chars.")
    assert [float(v) for v in m.fixed] == [1, 2, 3] and [int(v) for v in m.unbounded] == [-1, 0, 7]
    assert [int(v) for v in m.bounded] == [1, 2]
    assert list(m.strings_fixed) == ["x", "yz"] and list(m.bounded_strings) == ["a", "bcd"]
    assert (m.inner.a, m.inner.name) == (1, "one")
    assert [(i.a, i.name) for i in m.inners] == [(2, "two"), (3, "three")]
    assert [(i.a, i.name) for i in m.more_inners] == [(4, "four")]
    assert (m.d.sec, m.d.nanosec) == (-2, 300_000_000) and m.with_default == 1.5


def test_every_primitive_round_trips_through_mcap_ros2_and_rosbags(test_msgs_prefix, tmp_path):
    """A message of the type (CDR from rosbags' serializer, built from OUR definition text) written
    to a recording decodes with every value through mcap_ros2 (our reader) and through rosbags'
    reader.
    """
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    tname = "rec_test_msgs/msg/AllPrimitives"
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(mr.message_definition(tname), tname))
    cdr = bytes(store.serialize_cdr(_values(store), tname))
    path = tmp_path / "all.mcap"
    with McapRecorder(path) as rec:
        rec.add_topic("/all", tname)
        rec.write("/all", cdr, 5, 5)
    ((topic, t, lt, msg),) = list(mr.read_messages(path))
    assert (topic, t, lt) == ("/all", tname, 5)
    _check_decoded(msg)
    with AnyReader([path]) as reader:
        ((conn, ts, raw),) = list(reader.messages())
        assert raw == cdr
        _check_decoded(reader.deserialize(raw, conn.msgtype))


def test_wstring_type_records(test_msgs_prefix, tmp_path):
    """Issue 9: a type with wstring fields (and wstring<=N, wstring[N], wstring[<=N]) gets its
    definition (before: "no .msg definition for 'rec_test_msgs/wstring'"), records, reads
    back raw byte for byte, and mcap_ros2 builds a decoder for it; decoding a wstring
    value is not implemented in mcap_ros2 (nor in rosbags): a one-line McapIOError that
    says so and where the bytes are.
    """
    from mcap_ros2.decoder import DecoderFactory

    tname = "rec_test_msgs/msg/Wide"
    text = mr.message_definition(tname)
    assert text == WIDE + SEP + "MSG: rec_test_msgs/AllPrimitives\n" + _all_primitives_text()
    payload = b"\x00\x01\x00\x00" + b"\x02\x00\x00\x00" + "hi".encode("utf-32-le")
    path = tmp_path / "wide.mcap"
    with McapRecorder(path) as rec:
        rec.add_topic("/wide", tname)
        rec.write("/wide", payload, 7, 7)
    (raw,) = list(mr.RecordingReader(path).iter_raw())
    assert raw.data == payload and raw.type_name == tname and raw.schema.data.decode() == text
    assert DecoderFactory().decoder_for("cdr", raw.schema) is not None
    with pytest.raises(McapIOError,
                       match=r"^cannot decode the messages on /wide .*wstring.*iter_raw") as exc:
        list(mr.read_messages(path))
    assert "\n" not in str(exc.value)


# -------------------------------------------------------------------------------------------------
# QoS
# -------------------------------------------------------------------------------------------------
def test_qos_yaml_rosbag2_format():
    from rosbags.interfaces import QosDurability, QosHistory, QosReliability
    from rosbags.rosbag2.metadata import parse_qos

    text = mr.qos_profiles_yaml()
    (p,) = yaml.safe_load(text)
    assert p["reliability"] == "reliable" and p["durability"] == "volatile" and p["depth"] == 10
    assert p["deadline"] == {"sec": 9223372036, "nsec": 854775807}
    (q,) = parse_qos(text)
    assert (q.history, q.reliability, q.durability) == (QosHistory.KEEP_LAST,
                                                        QosReliability.RELIABLE,
                                                         QosDurability.VOLATILE)
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    (r,) = yaml.safe_load(mr.qos_profiles_yaml(
        [QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT)]))
    assert r["reliability"] == "best_effort" and r["depth"] == 5


def test_parse_qos_yaml_names_and_old_integers():
    (a,) = mr.parse_qos_yaml(mr.qos_profiles_yaml([{**mr.DEFAULT_QOS,
                                                    "durability": "transient_local",
                                                    "depth": 1,
                                                    "deadline": {"sec": 0, "nsec": 5_000_000}}]))
    assert (a["durability"] == "transient_local" and a["depth"] == 1
            and a["deadline"] == {"sec": 0, "nsec": 5_000_000})
    # rosbag2 format <= 8 stored the enum values
    (b,) = mr.parse_qos_yaml("- history: 1\n  depth: 7\n  reliability: 2\n  "
                             "durability: 1\n  liveliness: 1\n")
    assert (b["history"], b["depth"], b["reliability"], b["durability"]) == ("keep_last", 7,
                                                                             "best_effort",
                                                                           "transient_local")
    assert (mr.parse_qos_yaml("") == [] and mr.parse_qos_yaml(": not yaml [") == []
            and mr.parse_qos_yaml("3") == [])


def test_replay_qos():
    from rclpy.duration import Duration
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy

    latched = {**mr.DEFAULT_QOS, "durability": "transient_local", "depth": 1,
               "deadline": {"sec": 2, "nsec": 5}, "reliability": "best_effort"}
    q, note = msgdefs.replay_qos([latched, dict(latched)])
    assert note == ""
    assert (q.reliability, q.durability, q.history, q.depth) == (ReliabilityPolicy.BEST_EFFORT,
                                                                 DurabilityPolicy.TRANSIENT_LOCAL,
                                                                 HistoryPolicy.KEEP_LAST, 1)
    assert q.deadline == Duration(seconds=2, nanoseconds=5)
    assert msgdefs.replay_qos([latched], depth=50)[0].depth == 50
    q, note = msgdefs.replay_qos([latched, {**mr.DEFAULT_QOS, "depth": 20}])
    assert (q.reliability, q.durability, q.depth) == (ReliabilityPolicy.RELIABLE,
                                                      DurabilityPolicy.TRANSIENT_LOCAL, 20)
    assert "2 recorded publishers with different QoS" in note
    q, note = msgdefs.replay_qos([])
    assert (q.reliability == ReliabilityPolicy.RELIABLE
            and q.durability == DurabilityPolicy.VOLATILE)
    assert q.deadline == Duration()   # infinite -> the RMW default
