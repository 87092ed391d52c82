"""Clients, as foxglove-sdk reports them: its listener callbacks, queued for the node's thread.

foxglove-sdk 0.30.3's Python ``ServerListener`` has no connect or disconnect callback (the Rust
SDK's ``on_client_connect`` is not forwarded), but it calls ``on_subscribe`` for every channel a
client subscribes to and ``on_unsubscribe`` for every one it leaves, also when it disconnects.
:class:`Listener` turns both into events; :class:`ClientTracker` counts the clients that hold at
least one subscription: the clients that look at something (a viewer with a panel open).
"""
from __future__ import annotations

from queue import Empty, SimpleQueue

SUBSCRIBE = "subscribe"
UNSUBSCRIBE = "unsubscribe"


class Listener:
    """foxglove ``ServerListener``: (un)subscriptions become ``(kind, client id, channel id)``.

    Called from the SDK's threads; it only puts a tuple into a queue (no lock, no log, no ROS).
    """

    def __init__(self):
        self.events = SimpleQueue()

    def on_subscribe(self, client, channel) -> None:
        self.events.put((SUBSCRIBE, int(client.id), int(channel.id)))

    def on_unsubscribe(self, client, channel) -> None:
        self.events.put((UNSUBSCRIBE, int(client.id), int(channel.id)))

    def drain(self):
        """The events that came since the last call, oldest first."""
        while True:
            try:
                yield self.events.get_nowait()
            except Empty:
                return


class ClientTracker:
    """The number of clients with at least one subscription, from the listener's events."""

    def __init__(self):
        self._subscriptions = {}        # client id -> number of channels it subscribes to

    def subscribed(self, client: int) -> None:
        self._subscriptions[client] = self._subscriptions.get(client, 0) + 1

    def unsubscribed(self, client: int) -> None:
        n = self._subscriptions.get(client, 0) - 1
        if n > 0:
            self._subscriptions[client] = n
        else:
            self._subscriptions.pop(client, None)

    @property
    def count(self) -> int:
        return len(self._subscriptions)

    def subscriptions(self) -> int:
        """Channel subscriptions over all clients."""
        return sum(self._subscriptions.values())
