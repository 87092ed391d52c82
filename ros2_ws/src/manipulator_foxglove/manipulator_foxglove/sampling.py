"""Sampling: the per-step topics' newest message, ``max_rate_hz`` times a second, never more.

The sampled topics (``sampled_topics``: the 1-3 kHz episode topics and ``/clock``) are real
subscriptions (best effort, keep last 1) of a hidden node that has its own executor; the bridge's
tick spins that executor once per period, which takes at most one message -- the newest -- of each
topic. The messages in between are overwritten inside DDS: no Python runs for them, and the
publisher is never slowed.
"""
from __future__ import annotations

from .qos import sampled_qos

#: The node that owns the sampled subscriptions (hidden: its name starts with '_').
SAMPLER_NODE_NAME = "_foxglove_bridge_sampler"


class Sampler:
    """Keep-last-1 subscriptions on a hidden node, taken when :meth:`spin` is called."""

    def __init__(self, context):
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node

        self.node = Node(SAMPLER_NODE_NAME, context=context, start_parameter_services=False,
                         enable_rosout=False)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.taken = 0                  # messages handed to the callbacks so far
        self.count = 0                  # subscriptions

    def subscribe(self, msg_type, topic: str, on_sample):
        """A sampled raw subscription; ``on_sample(cdr_bytes)`` gets the newest message."""
        def callback(data: bytes) -> None:
            self.taken += 1
            on_sample(data)

        sub = self.node.create_subscription(msg_type, topic, callback, sampled_qos(), raw=True)
        self.count += 1
        return sub

    def unsubscribe(self, sub) -> None:
        if self.node.destroy_subscription(sub):
            self.count -= 1

    def spin(self) -> int:
        """Hand the newest waiting message of every sampled topic to its callback; how many.

        One wait on the subscriptions, then every ready one once (the executor yields each ready
        entity of a wait once, and with a zero timeout ends after them).
        """
        if self.count == 0:
            return 0
        before = self.taken
        for _ in range(self.count + 1):
            n = self.taken
            self.executor.spin_once(timeout_sec=0.0)
            if self.taken == n:
                break
        return self.taken - before

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=0.5)
        self.node.destroy_node()
