"""foxglove-sdk glue: the WebSocket server, ``ros2msg`` channels, the SDK's own logging.

:func:`start_server` starts the server in a context of the bridge's own (one-line error when it
cannot listen); :func:`ros2msg_channel` makes the channel of a ROS topic (schema = the full
definition text as rosbag2 writes it, messages = CDR); :func:`quiet_sdk_logging` keeps the SDK's
Rust log records out of Python.
"""
from __future__ import annotations

import os

from manipulator_common.message_definitions import import_message_class, message_definition

#: What foxglove-sdk 0.30 speaks (it refuses the older ``foxglove.websocket.v1``).
SUBPROTOCOL = "foxglove.sdk.v1"

__all__ = ["SUBPROTOCOL", "ServerStartError", "import_message_class", "message_definition",
           "quiet_sdk_logging", "ros2msg_channel", "start_server", "url_of"]


class ServerStartError(RuntimeError):
    """The WebSocket server cannot listen (port in use, no such interface)."""


def quiet_sdk_logging() -> None:
    """Keep foxglove-sdk's log records in Rust, unless ``FOXGLOVE_LOG_LEVEL`` asks for them.

    Forwarding them to Python makes the SDK's threads wait for the GIL while holding the SDK's
    locks, which deadlocked against a ROS callback here. Call before the first server starts.
    """
    if "FOXGLOVE_LOG_LEVEL" in os.environ:
        return
    import foxglove

    foxglove.set_log_level("CRITICAL")  # the SDK logs nothing at CRITICAL or above: forwarding off


def start_server(*, name: str, host: str, port: int, listener, backlog: int):
    """``(context, server)``: a WebSocket server with the ``time`` capability on its own context.

    Raises :class:`ServerStartError` ``'cannot start the WebSocket server on HOST:PORT: ...'``.
    """
    import foxglove
    from foxglove.websocket import Capability

    quiet_sdk_logging()
    ctx = foxglove.Context()
    try:
        server = foxglove.start_server(name=name, host=host, port=port,
                                       capabilities=[Capability.Time], server_listener=listener,
                                       context=ctx, message_backlog_size=backlog)
    except RuntimeError as exc:
        reason = str(exc).replace("FoxgloveError: ", "")
        raise ServerStartError(f"cannot start the WebSocket server on {host}:{port}: {reason}") \
            from None
    return ctx, server


def url_of(host: str, port: int) -> str:
    """``ws://host:port`` (an IPv6 address in brackets)."""
    return f"ws://{host if ':' not in host else '[' + host + ']'}:{port}"


def ros2msg_channel(ctx, topic: str, type_name: str):
    """``(channel, message class)`` of a ROS topic: schema ``ros2msg``, messages ``cdr``.

    Raises ``ValueError`` (a :class:`~manipulator_common.message_definitions.DefinitionError`)
    when the type's Python class or definition text is not installed here.
    """
    from foxglove import Channel, Schema

    cls = import_message_class(type_name)
    text = message_definition(type_name)
    schema = Schema(name=type_name, encoding="ros2msg", data=text.encode("utf-8"))
    channel = Channel(topic, schema=schema, message_encoding="cdr", context=ctx,
                      metadata={"ros_type": type_name})
    return channel, cls
