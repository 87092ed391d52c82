"""RViz markers of the three-link arm and of its end-effector path.

A ``visualization_msgs/MarkerArray`` in the x-y plane of ``frame_id`` (gravity along -y, the
model's frame), namespace ``arm``, fixed ids (below). :func:`arm_markers` builds one in a call
without state (the replay tool, scripts); :class:`ArmMarkerBuilder` keeps its messages and the
path between calls (the plant node: tens of microseconds per array, off the 1 kHz step's critical
path). Imports without rclpy; the message classes are imported on first use. Details:
``docs/model.md``, section 7.
"""
from __future__ import annotations

from collections import deque

import numpy as np

from .dynamics import ArmParams, forward_kinematics_into

NAMESPACE = "arm"
#: The markers' ids (fixed, so every array replaces the previous one):
#: links -- LINE_STRIP, base (0, 0) -> joint 2 -> joint 3 -> end effector;
#: joints -- SPHERE_LIST, the three joints (base, joint 2, joint 3);
#: end_effector -- SPHERE, the end effector;
#: path -- LINE_STRIP, recent end-effector positions (oldest first).
ID_LINKS, ID_JOINTS, ID_END_EFFECTOR, ID_PATH = range(4)

# Colours (r, g, b, a)
LINK_COLOR = (0.25, 0.45, 0.85, 1.0)
JOINT_COLOR = (0.15, 0.15, 0.15, 1.0)
END_EFFECTOR_COLOR = (0.9, 0.3, 0.1, 1.0)
PATH_COLOR = (0.1, 0.7, 0.2, 0.8)


def _arm_vector(arm_params) -> np.ndarray:
    if isinstance(arm_params, ArmParams):
        return arm_params.as_array()
    a = np.asarray(arm_params, dtype=np.float64).reshape(-1)
    if a.size < 6:
        raise ValueError("arm_params must be an ArmParams or the arm "
                         "vector [m1, m2, m3, l1, l2, l3, g]")
    return a


def joint_positions(q, arm_params) -> np.ndarray:
    """(4, 2) array: base, end of link 1 (joint 2), end of link 2 (joint 3), end effector."""
    out = np.zeros((4, 2))
    fk = np.empty((3, 2))
    forward_kinematics_into(np.asarray(q, dtype=np.float64).reshape(3),
                            _arm_vector(arm_params), fk)
    out[1:] = fk
    return out


def to_time_msg(stamp):
    """``builtin_interfaces/Time`` from a Time message, integer nanoseconds, float seconds or None
    (0).
    """
    from builtin_interfaces.msg import Time

    if stamp is None:
        return Time()
    if isinstance(stamp, Time):
        return stamp
    if hasattr(stamp, "to_msg"):  # rclpy.time.Time
        return stamp.to_msg()
    if isinstance(stamp, (int, np.integer)):
        ns = int(stamp)
    else:
        ns = int(round(float(stamp) * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


class ArmMarkerBuilder:
    """Builds the arm's MarkerArray, reusing its messages; keeps the recent end-effector path.

    ``path_length`` is the number of path points kept (0 = no path marker content).
    """

    def __init__(self, arm_params, frame_id: str = "world", path_length: int = 300,
                 link_width: float = 0.02, joint_diameter: float = 0.05,
                 end_effector_diameter: float = 0.06, path_width: float = 0.006):
        from geometry_msgs.msg import Point
        from std_msgs.msg import ColorRGBA
        from visualization_msgs.msg import Marker, MarkerArray

        self._Point = Point
        self._arm = _arm_vector(arm_params)
        self._fk = np.empty((3, 2))
        self.path = deque(maxlen=max(int(path_length), 1))
        self._keep_path = int(path_length) > 0

        def marker(mid, mtype, scale, color):
            m = Marker()
            m.header.frame_id = frame_id
            m.ns = NAMESPACE
            m.id = mid
            m.type = mtype
            m.action = Marker.ADD
            m.pose.orientation.w = 1.0
            m.scale.x = m.scale.y = m.scale.z = float(scale)
            m.color = ColorRGBA(r=color[0], g=color[1], b=color[2], a=color[3])
            return m

        self._links = marker(ID_LINKS, Marker.LINE_STRIP, link_width, LINK_COLOR)
        self._joints = marker(ID_JOINTS, Marker.SPHERE_LIST, joint_diameter, JOINT_COLOR)
        self._ee = marker(ID_END_EFFECTOR, Marker.SPHERE,
                          end_effector_diameter, END_EFFECTOR_COLOR)
        self._path = marker(ID_PATH, Marker.LINE_STRIP, path_width, PATH_COLOR)
        self._link_points = [Point() for _ in range(4)]  # base stays at the origin
        self._links.points = self._link_points
        self._joints.points = self._link_points[:3]
        self._array = MarkerArray(markers=[self._links, self._joints, self._ee, self._path])

    # -- path ----------------------------------------------------------------------------------
    def add_path_point(self, x: float, y: float) -> None:
        if self._keep_path:
            self.path.append(self._Point(x=float(x), y=float(y)))

    def clear_path(self) -> None:
        self.path.clear()

    def set_path(self, points) -> None:
        """Replace the path by ``points``: an (n, 2) array / sequence of (x, y), or of ``Point``.
        """
        self.path.clear()
        for p in points:
            if isinstance(p, self._Point):
                self.path.append(p)
            else:
                self.add_path_point(p[0], p[1])

    # -- markers -------------------------------------------------------------------------------
    def update(self, q, add_to_path: bool = True):
        """Forward kinematics of ``q`` into the arm markers; returns the end effector (x, y)."""
        fk = self._fk
        forward_kinematics_into(q, self._arm, fk)
        pts = self._link_points
        for i in range(3):
            pts[i + 1].x = float(fk[i, 0])
            pts[i + 1].y = float(fk[i, 1])
        ex, ey = float(fk[2, 0]), float(fk[2, 1])
        self._ee.pose.position.x = ex
        self._ee.pose.position.y = ey
        if add_to_path:
            self.add_path_point(ex, ey)
        return ex, ey

    def build(self, q, stamp=None, add_to_path: bool = True):
        """The MarkerArray for joint angles ``q`` (a float64 array of 3), stamped ``stamp``
        (``builtin_interfaces/Time``, int ns, float s or None). The returned message is reused by
        the next call: publish it before building again.
        """
        q = np.asarray(q, dtype=np.float64)
        self.update(q[:3] if q.size > 3 else q, add_to_path)
        t = to_time_msg(stamp)
        for m in self._array.markers:
            m.header.stamp = t
        self._path.points = list(self.path)
        return self._array


def arm_markers(q, arm_params, frame_id: str = "world", stamp=None, path_points=()):
    """MarkerArray of the arm at joint angles ``q`` and of ``path_points`` (end-effector positions,
    an (n, 2) array or a sequence of (x, y); the current end effector is NOT appended).

    ``arm_params``: :class:`~manipulator_sim.dynamics.ArmParams` or the arm vector.
    """
    if not isinstance(path_points, np.ndarray):
        path_points = list(path_points)
    b = ArmMarkerBuilder(arm_params, frame_id=frame_id, path_length=max(len(path_points), 1))
    b.set_path(path_points)
    return b.build(q, stamp, add_to_path=False)
