"""ROS 2 MCAP recordings in the rosbag2 conventions, written and read without rosbag2 (not on
PyPI).

Foxglove, PlotJuggler, ``ros2 bag`` and ``rosbags`` open them. Modules by concern: ``msgdefs``
(definitions, type hashes, QoS), ``cdr`` (numpy CDR encoders), ``writer`` (:class:`McapRecorder`),
``reader`` (truncated and damaged files: what was read, what was lost), ``episodes`` (headless
episode recordings), ``record`` and ``replay`` (the executables). The names below import from the
package itself (``from manipulator_recording import McapRecorder``). See ``docs/recording.md``.
"""
from .cdr import (
    encode_float64_array,
    encode_float64_arrays,
    encode_joint_state,
    encode_joint_states,
    float64_array_layout,
    joint_state_layout,
)
from .episodes import (
    EPISODE_TOPICS,
    EPISODE_TYPES,
    METRICS_TOPIC,
    METRICS_TYPE,
    episode_prefix,
    episode_topics,
    load_episodes,
    record_batch,
    write_batch,
    write_episode,
)
from .errors import (
    CorruptRecordingWarning,
    McapIOError,
    RecordingWarning,
    TruncatedRecordingWarning,
)
from .msgdefs import (
    DEFAULT_QOS,
    PRIMITIVE_TYPES,
    import_message_class,
    message_definition,
    normalize_type_name,
    parse_qos_yaml,
    qos_from_rclpy,
    qos_profiles_yaml,
    type_hash,
)
from .reader import (
    FileReport,
    RawMessage,
    RecordingReader,
    read_messages,
    recording_files,
    recording_info,
)
from .writer import (
    DEFAULT_CHUNK_SIZE,
    DEFAULT_FLUSH_INTERVAL_S,
    LIBRARY,
    McapRecorder,
    close_all_recorders,
)

__all__ = [
    "McapIOError", "RecordingWarning", "TruncatedRecordingWarning", "CorruptRecordingWarning",
    "McapRecorder", "close_all_recorders",
    "LIBRARY", "DEFAULT_CHUNK_SIZE", "DEFAULT_FLUSH_INTERVAL_S",
    "RecordingReader", "RawMessage", "FileReport", "read_messages", "recording_info",
    "recording_files",
    "message_definition", "type_hash", "normalize_type_name", "import_message_class",
    "PRIMITIVE_TYPES", "DEFAULT_QOS", "qos_profiles_yaml", "qos_from_rclpy", "parse_qos_yaml",
    "encode_joint_state", "encode_joint_states", "encode_float64_array", "encode_float64_arrays",
    "joint_state_layout", "float64_array_layout",
    "write_episode", "write_batch", "record_batch", "load_episodes", "episode_prefix",
    "episode_topics", "EPISODE_TOPICS", "EPISODE_TYPES", "METRICS_TOPIC", "METRICS_TYPE",
]
