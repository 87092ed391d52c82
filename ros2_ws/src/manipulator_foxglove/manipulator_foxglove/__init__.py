"""The live view: a ROS 2 to Foxglove WebSocket bridge on foxglove-sdk (``foxglove_bridge``).

By concern: :mod:`.parameters` (the table, the default topics), :mod:`.qos` (the profile to
subscribe with), :mod:`.throttle` and :mod:`.sampling` (at most ``max_rate_hz`` per topic),
:mod:`.timebase` (server time), :mod:`.sdk` (server, channels, schemas), :mod:`.clients` (the
SDK's listener, the client count), :mod:`.channels` (one bridged topic), :mod:`.status`
(``/diagnostics``) and :mod:`.bridge_node` (the node and ``main``). Only the node needs rclpy at
import.
"""
