"""Callbacks that survive Ctrl-C and shutdown (for nodes spun by rclpy's C++ EventsExecutor).

With rclpy's signal handling, SIGINT raises KeyboardInterrupt wherever the main thread runs Python
code -- at 1 kHz that is often inside a subscription callback, and the EventsExecutor then logs
``[FATAL] Exception in 'subscriptions' callback`` with a traceback instead of letting ``main`` end
cleanly. SIGTERM shuts the context down while callbacks may still run, so a publish fails with
"publisher's context is invalid". :func:`guarded` wraps a callback: a KeyboardInterrupt inside it
sets ``node.interrupted`` (the node's spin loop ends on it, as on a KeyboardInterrupt between
callbacks), and an error while the context is gone is dropped; any other error propagates.
"""
from __future__ import annotations

import functools


def guarded(node, fn):
    """``fn`` for use as a callback of ``node`` (see the module docstring)."""
    node.interrupted = getattr(node, "interrupted", False)

    @functools.wraps(fn)
    def callback(*args):
        try:
            return fn(*args)
        except KeyboardInterrupt:
            node.interrupted = True
        except Exception:  # noqa: BLE001
            if node.context.ok():
                raise
        return None

    return callback
