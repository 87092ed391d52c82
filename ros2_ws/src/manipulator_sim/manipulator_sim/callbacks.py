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


class SignalFlag:
    """SIGINT and SIGTERM set :attr:`signum` instead of raising, for a node's ``spin_once`` loop.

    Why: rclpy's own handlers raise KeyboardInterrupt wherever the main thread is (SIGINT) or shut the
    context down under running callbacks (SIGTERM); with rclpy's C++ EventsExecutor an interrupt
    inside pybind11's argument conversion even surfaces as ``RuntimeError: Unable to convert call
    argument``. A flag ends the loop between callbacks, and the node then shuts down in order while
    its context is still valid. Call :func:`init` (rclpy.init without rclpy's signal handlers) first;
    a second signal raises KeyboardInterrupt, for a node that does not stop."""

    def __init__(self):
        import signal

        self.signum = None
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, self._handler)

    def _handler(self, signum, frame):  # noqa: ARG002
        if self.signum is not None:
            raise KeyboardInterrupt
        self.signum = signum

    def __bool__(self) -> bool:
        return self.signum is not None

    @staticmethod
    def ignore() -> None:
        """Ignore further signals (during the final teardown)."""
        import signal

        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, signal.SIG_IGN)


def init(args=None) -> SignalFlag:
    """``rclpy.init(args)`` without rclpy's signal handlers, and a :class:`SignalFlag` in their place."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    return SignalFlag()
