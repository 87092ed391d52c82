"""A URDF of the three-link arm, generated from its parameters (``manipulator_sim.dynamics.ArmParams``).

The robot (plain URDF, no xacro) is the model of :mod:`manipulator_sim.dynamics`:

============  =========  ==========  =============================================================
joint         type       parent      child, origin in the parent frame
============  =========  ==========  =============================================================
base_joint    fixed      world       base_link at (0, 0, 0)
joint1        revolute   base_link   link1 at (0, 0, 0), axis z
joint2        revolute   link1       link2 at (l1, 0, 0), axis z
joint3        revolute   link2       link3 at (l2, 0, 0), axis z
tool_joint    fixed      link3       end_effector at (l3, 0, 0)
============  =========  ==========  =============================================================

Each link lies along its frame's x axis; its point mass ``m_i`` (the ``<inertial>``) sits at the link's
end, (l_i, 0, 0), with a tiny inertia (:data:`POINT_INERTIA`) since the model's masses are points. The
joint angles are relative, as in the model, so the frames' composition is eqs. 1-6 (tested against
``ThreeLinkArm.forward_kinematics``). The arm moves in the x-y plane of ``world``; gravity acts along
-y of ``world`` (URDF has no gravity element: a simulator or viewer must know it). Joint limits: angles
+/- 2 pi (the plant has none), effort = the torque limit, velocity = the divergence bound.

``three_link_arm.urdf`` (package data under ``manipulator_sim/urdf/``, installed to
``share/manipulator_sim/urdf/``) is this generator's output for the default arm; for other parameter
files::

    python -m manipulator_sim.urdf --arm-params my_arm.yaml -o my_arm.urdf
    ros2 run manipulator_sim generate_urdf --arm-params my_arm.yaml -o my_arm.urdf

:func:`robot_description_message` gives the ``std_msgs/String`` for ``/robot_description`` and
:func:`robot_description_qos` the QoS to publish it with (reliable, transient local, keep last 1: late
subscribers such as robot_state_publisher or the Foxglove bridge still get it).

Imports without rclpy (the message and QoS functions import it on use).
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from .dynamics import DEFAULT_MAX_VELOCITY, DEFAULT_TORQUE_LIMIT, ArmParams

__all__ = ["JOINTS", "LINKS", "POINT_INERTIA", "ROBOT_NAME", "default_urdf_path", "load_arm_params",
           "main", "robot_description_message", "robot_description_qos", "urdf_xml", "write_urdf"]

ROBOT_NAME = "three_link_arm"
#: Movable joints, in the order of every joint array (``manipulator_sim.topics.JOINT_NAMES``).
JOINTS = ("joint1", "joint2", "joint3")
LINKS = ("link1", "link2", "link3")
ROOT_LINK = "world"
BASE_LINK = "base_link"
TOOL_LINK = "end_effector"
#: Principal moments (kg m^2) of each link's inertial: the model's masses are points, but URDF
#: consumers (KDL, simulators) want a positive-definite inertia.
POINT_INERTIA = 1e-6
#: Joint angle limits (rad): the plant has none; +/- 2 pi keeps the joints revolute, as the model.
ANGLE_LIMIT = 2.0 * math.pi
#: Visual sizes (m), as the arm markers draw it (manipulator_sim.markers).
LINK_RADIUS = 0.01
JOINT_RADIUS = 0.025
MASS_RADIUS = 0.03
COLORS = {  # rgba, the markers' colours
    "link": (0.25, 0.45, 0.85, 1.0),
    "joint": (0.15, 0.15, 0.15, 1.0),
    "mass": (0.9, 0.3, 0.1, 1.0),
}


def _num(v: float) -> str:
    """A float in the shortest form that reads back exactly (``repr``), without a trailing ``.0``."""
    v = float(v)
    if v == 0.0:
        return "0"
    if v.is_integer() and abs(v) < 1e15:
        return str(int(v))
    return repr(v)


def _vec(*vals) -> str:
    return " ".join(_num(v) for v in vals)


def urdf_xml(arm_params: ArmParams | None = None, *, name: str = ROBOT_NAME,
             torque_limit: float = DEFAULT_TORQUE_LIMIT, max_velocity: float = DEFAULT_MAX_VELOCITY,
             source: str = "default arm parameters (manipulator_sim/config/arm_default.yaml)") -> str:
    """The URDF text of the arm with ``arm_params`` (default ``ArmParams()``); see the module docstring.

    ``source`` goes into the header comment (where the parameters came from). Raises ``ValueError``
    naming the field for a non-finite or non-positive ``torque_limit`` / ``max_velocity``.
    """
    arm = ArmParams() if arm_params is None else arm_params
    if not isinstance(arm, ArmParams):
        raise ValueError(f"arm_params must be an ArmParams, got {type(arm).__name__}")
    for fname, v in (("torque_limit", torque_limit), ("max_velocity", max_velocity)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise ValueError(f"'{fname}' must be a finite number > 0, got {v!r}")
    if not name or any(c in name for c in "<>&\"'"):
        raise ValueError(f"'name' must be a non-empty XML-safe string, got {name!r}")
    m, lengths = arm.masses, arm.lengths
    src = source.replace("--", "- -")
    out = [
        '<?xml version="1.0"?>',
        "<!-- The three-link planar arm of manipulator_sim, generated by manipulator_sim.urdf (do not edit;",
        "     regenerate with 'python -m manipulator_sim.urdf', see its help for other parameter files).",
        f"     From {src}: masses {_vec(*m)} kg (point masses at the link ends),",
        f"     lengths {_vec(*lengths)} m. Gravity {_num(arm.gravity)} m/s^2 along -y of '{ROOT_LINK}'.",
        "     Joint angles are relative (theta_i of the model); the arm moves in the x-y plane. -->",
        f'<robot name="{name}">',
    ]
    for mat, rgba in COLORS.items():
        out.append(f'  <material name="{mat}"><color rgba="{_vec(*rgba)}"/></material>')
    out += [
        f'  <link name="{ROOT_LINK}"/>',
        f'  <joint name="base_joint" type="fixed">',
        f'    <parent link="{ROOT_LINK}"/>',
        f'    <child link="{BASE_LINK}"/>',
        '    <origin xyz="0 0 0" rpy="0 0 0"/>',
        "  </joint>",
        f'  <link name="{BASE_LINK}">',
        "    <visual>",
        '      <origin xyz="0 0 0" rpy="0 0 0"/>',
        f'      <geometry><sphere radius="{_num(JOINT_RADIUS)}"/></geometry>',
        '      <material name="joint"/>',
        "    </visual>",
        "  </link>",
    ]
    parent = BASE_LINK
    offset = 0.0
    for i, (joint, link) in enumerate(zip(JOINTS, LINKS)):
        length = lengths[i]
        out += [
            f'  <joint name="{joint}" type="revolute">',
            f'    <parent link="{parent}"/>',
            f'    <child link="{link}"/>',
            f'    <origin xyz="{_vec(offset, 0, 0)}" rpy="0 0 0"/>',
            '    <axis xyz="0 0 1"/>',
            f'    <limit lower="{_num(-ANGLE_LIMIT)}" upper="{_num(ANGLE_LIMIT)}" effort="{_num(torque_limit)}" '
            f'velocity="{_num(max_velocity)}"/>',
            "  </joint>",
            f'  <link name="{link}">',
            "    <inertial>",
            f'      <origin xyz="{_vec(length, 0, 0)}" rpy="0 0 0"/>',
            f'      <mass value="{_num(m[i])}"/>',
            f'      <inertia ixx="{_num(POINT_INERTIA)}" ixy="0" ixz="0" iyy="{_num(POINT_INERTIA)}" iyz="0" '
            f'izz="{_num(POINT_INERTIA)}"/>',
            "    </inertial>",
            "    <visual>",
            f'      <origin xyz="{_vec(length / 2, 0, 0)}" rpy="{_vec(0, math.pi / 2, 0)}"/>',
            f'      <geometry><cylinder radius="{_num(LINK_RADIUS)}" length="{_num(length)}"/></geometry>',
            '      <material name="link"/>',
            "    </visual>",
            "    <visual>",
            f'      <origin xyz="{_vec(length, 0, 0)}" rpy="0 0 0"/>',
            f'      <geometry><sphere radius="{_num(MASS_RADIUS if i == 2 else JOINT_RADIUS)}"/></geometry>',
            f'      <material name="{"mass" if i == 2 else "joint"}"/>',
            "    </visual>",
            "  </link>",
        ]
        parent, offset = link, length
    out += [
        '  <joint name="tool_joint" type="fixed">',
        f'    <parent link="{parent}"/>',
        f'    <child link="{TOOL_LINK}"/>',
        f'    <origin xyz="{_vec(offset, 0, 0)}" rpy="0 0 0"/>',
        "  </joint>",
        f'  <link name="{TOOL_LINK}"/>',
        "</robot>",
        "",
    ]
    return "\n".join(out)


def default_urdf_path() -> Path:
    """The committed URDF of the default arm: the installed ``share/manipulator_sim/urdf`` copy when the
    package is in the ament index, else the one next to this module."""
    try:
        from ament_index_python.packages import get_package_share_directory

        p = Path(get_package_share_directory("manipulator_sim")) / "urdf" / f"{ROBOT_NAME}.urdf"
        if p.is_file():
            return p
    except Exception:  # noqa: BLE001 - not in an ament index: the source tree
        pass
    return Path(__file__).resolve().parent / "urdf" / f"{ROBOT_NAME}.urdf"


def load_arm_params(path: str | Path | None) -> ArmParams:
    """``ArmParams`` from a YAML file (``ArmParams.from_yaml``), or the defaults for ''/None."""
    return ArmParams.from_yaml(path) if path else ArmParams()


def write_urdf(path: str | Path, arm_params: ArmParams | None = None, **kw) -> Path:
    """Write :func:`urdf_xml` to ``path``; returns the path."""
    path = Path(path)
    path.write_text(urdf_xml(arm_params, **kw))
    return path


def robot_description_message(arm_params: ArmParams | None = None, **kw):
    """``std_msgs/String`` with the URDF of the arm (for ``/robot_description``)."""
    from std_msgs.msg import String

    return String(data=urdf_xml(arm_params, **kw))


def robot_description_qos():
    """The QoS of ``/robot_description``: reliable, transient local, keep last 1 (as
    robot_state_publisher publishes it), so a subscriber that joins later still gets the URDF."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="generate_urdf",
                                 description="Write the URDF of the three-link arm for an arm parameters file.")
    ap.add_argument("--arm-params", default="", metavar="YAML",
                    help="arm parameters (masses, lengths, gravity; top level or under 'arm:'); default: the "
                         "default arm")
    ap.add_argument("-o", "--output", default="-", metavar="FILE", help="output file ('-' = stdout, the default)")
    ap.add_argument("--name", default=ROBOT_NAME, help=f"robot name (default {ROBOT_NAME})")
    ap.add_argument("--torque-limit", type=float, default=DEFAULT_TORQUE_LIMIT, help="joint effort limit (N m)")
    ap.add_argument("--max-velocity", type=float, default=DEFAULT_MAX_VELOCITY, help="joint velocity limit (rad/s)")
    args = ap.parse_args(argv)
    try:
        arm = load_arm_params(args.arm_params)
        text = urdf_xml(arm, name=args.name, torque_limit=args.torque_limit, max_velocity=args.max_velocity,
                        source=f"arm parameters file {args.arm_params}" if args.arm_params else
                        "default arm parameters (manipulator_sim/config/arm_default.yaml)")
    except ValueError as exc:
        print(f"generate_urdf: error: {exc}", file=sys.stderr)
        return 2
    if args.output == "-":
        sys.stdout.write(text)
    else:
        try:
            Path(args.output).write_text(text)
        except OSError as exc:
            print(f"generate_urdf: error: cannot write {args.output}: {exc.strerror}", file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
