"""Writes the vehicle-log fixtures of the Rust tests (tests/log_*.rs) with the `rosbags`
package (pure Python: ROS 1 bags and ROS 2 bags in MCAP storage without ROS installed), from
closed-form signals, so that the expected numbers follow from the formulas below and not from
the code under test.

    python tests/data/logs/make_fixtures.py          # needs rosbags==0.11.*, numpy

Writes, next to this script:
- sensors.mcap   ROS 2 (Humble) messages, CDR: nav_msgs/Odometry, geometry_msgs/{Pose,Twist,
                 Wrench}Stamped, sensor_msgs/{Imu,FluidPressure}, std_msgs/Float64
- sensors.bag    the same messages as ROS 1 (Noetic) types
- nav.csv, wrench.csv   `rostopic echo -p` exports (the issue's pool runs: Euler angles in
                 degrees, irregular and duplicate stamps, the wrench at 100 Hz)

Signals (t in s from T0; ROS REP 103 frames: world ENU, body FLU):
  position ENU   (2 + 0.5 t, -1 + 1.5 t, -3 - 0.1 t)          m
  attitude       roll 0.1 sin t, pitch 0.05 + 0.02 t, yaw 3.0 + 1.2 t   (ZYX about ENU/FLU)
  twist (body)   linear (1.2, 0.1 + 0.05 t, -0.02), angular (0.01, -0.02, 0.3)
  twist (world)  linear ENU (0.5, 1.5, -0.1)                                   (/twist)
  wrench (body)  force (10 + t, 2, -3) N, torque (0.1, 0.2, 0.5 t) N m
  pressure       101325 + 1025 * 9.80665 * (3 + 0.1 t) Pa   (a gap from 0.75 s to 1.5 s)
  /rpm           1200 + 100 t  (std_msgs/Float64, no header)
Header stamps are T0 + k dt; log times are 7 ms later (3 ms for /rpm, which has no header).
/pose has one duplicate stamp and one message logged after its successor (stamp 0.6 s at 0.809 s).
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import numpy as np

T0_NS = 1_700_000_000_000_000_000
LATENCY_NS = 7_000_000
RHO, G, P0 = 1025.0, 9.80665, 101325.0


def attitude(t):
    return 0.1 * math.sin(t), 0.05 + 0.02 * t, 3.0 + 1.2 * t


def quat_zyx(roll, pitch, yaw):
    """(x, y, z, w) of Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


def position(t):
    return 2 + 0.5 * t, -1 + 1.5 * t, -3 - 0.1 * t


def stamp(ts, ns):
    Time = ts.types["builtin_interfaces/msg/Time"]
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def header(ts, ns, frame, ros1):
    H = ts.types["std_msgs/msg/Header"]
    if ros1:
        return H(seq=0, stamp=stamp(ts, ns), frame_id=frame)
    return H(stamp=stamp(ts, ns), frame_id=frame)


def messages(ts, ros1=False):
    """(topic, msgtype, log_ns, message) in write order."""
    g = ts.types
    V3, P, Q = g["geometry_msgs/msg/Vector3"], g["geometry_msgs/msg/Point"], g["geometry_msgs/msg/Quaternion"]
    Pose, Twist, Wrench = g["geometry_msgs/msg/Pose"], g["geometry_msgs/msg/Twist"], g["geometry_msgs/msg/Wrench"]
    cov36 = np.zeros(36, dtype=np.float64)
    cov9 = np.zeros(9, dtype=np.float64)
    out = []

    def pose_at(t):
        q = quat_zyx(*attitude(t))
        return Pose(position=P(*position(t)), orientation=Q(x=q[0], y=q[1], z=q[2], w=q[3]))

    for k in range(21):  # /odom, 10 Hz over 2 s
        t = 0.1 * k
        ns = T0_NS + k * 100_000_000
        m = g["nav_msgs/msg/Odometry"](
            header=header(ts, ns, "odom", ros1),
            child_frame_id="base_link",
            pose=g["geometry_msgs/msg/PoseWithCovariance"](pose=pose_at(t), covariance=cov36),
            twist=g["geometry_msgs/msg/TwistWithCovariance"](
                twist=Twist(linear=V3(1.2, 0.1 + 0.05 * t, -0.02), angular=V3(0.01, -0.02, 0.3)),
                covariance=cov36,
            ),
        )
        out.append(("/odom", "nav_msgs/msg/Odometry", ns + LATENCY_NS, m))
    pose_ks = [0, 1, 2, 4, 3, 5, 5, 6, 7, 8, 9, 10]  # 5 Hz: 4 before 3, 5 twice
    for k in pose_ks:
        t = 0.2 * k
        ns = T0_NS + k * 200_000_000
        m = g["geometry_msgs/msg/PoseStamped"](header=header(ts, ns, "odom", ros1), pose=pose_at(t))
        # The stamp-3 message arrives after the stamp-4 one (out of order by header stamp).
        log_ns = ns + LATENCY_NS + (202_000_000 if k == 3 else 0)
        out.append(("/pose", "geometry_msgs/msg/PoseStamped", log_ns, m))
    for k in range(11):  # /twist (world ENU), 5 Hz
        ns = T0_NS + k * 200_000_000
        m = g["geometry_msgs/msg/TwistStamped"](
            header=header(ts, ns, "odom", ros1),
            twist=Twist(linear=V3(0.5, 1.5, -0.1), angular=V3(0.0, 0.0, 0.0)),
        )
        out.append(("/twist", "geometry_msgs/msg/TwistStamped", ns + LATENCY_NS, m))
    for k in range(41):  # /wrench, 20 Hz
        t = 0.05 * k
        ns = T0_NS + k * 50_000_000
        m = g["geometry_msgs/msg/WrenchStamped"](
            header=header(ts, ns, "base_link", ros1),
            wrench=Wrench(force=V3(10 + t, 2.0, -3.0), torque=V3(0.1, 0.2, 0.5 * t)),
        )
        out.append(("/wrench", "geometry_msgs/msg/WrenchStamped", ns + LATENCY_NS, m))
    for k in range(41):  # /imu, 20 Hz
        t = 0.05 * k
        ns = T0_NS + k * 50_000_000
        q = quat_zyx(*attitude(t))
        m = g["sensor_msgs/msg/Imu"](
            header=header(ts, ns, "imu", ros1),
            orientation=Q(x=q[0], y=q[1], z=q[2], w=q[3]),
            orientation_covariance=cov9,
            angular_velocity=V3(0.01, -0.02, 0.3),
            angular_velocity_covariance=cov9,
            linear_acceleration=V3(0.0, 0.0, 9.81),
            linear_acceleration_covariance=cov9,
        )
        out.append(("/imu", "sensor_msgs/msg/Imu", ns + LATENCY_NS, m))
    for k in range(9):  # /pressure, 4 Hz, none from 0.75 s to 1.5 s
        t = 0.25 * k
        if 0.75 < t < 1.5:
            continue
        ns = T0_NS + k * 250_000_000
        m = g["sensor_msgs/msg/FluidPressure"](
            header=header(ts, ns, "depth", ros1), fluid_pressure=P0 + RHO * G * (3 + 0.1 * t), variance=0.0
        )
        out.append(("/pressure", "sensor_msgs/msg/FluidPressure", ns + LATENCY_NS, m))
    for k in range(17):  # /rpm, 8 Hz, no header
        t = 0.125 * k
        ns = T0_NS + k * 125_000_000
        out.append(("/rpm", "std_msgs/msg/Float64", ns + 3_000_000, g["std_msgs/msg/Float64"](data=1200 + 100 * t)))
    out.sort(key=lambda m: m[2])
    return out


def write_mcap(path: Path, msgs=None, typestore=None):
    """A ROS 2 bag in MCAP storage; returns the .mcap file (rosbags writes a directory)."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = typestore or get_typestore(Stores.ROS2_HUMBLE)
    msgs = messages(ts) if msgs is None else msgs
    d = path.with_suffix("")
    if d.exists():
        import shutil

        shutil.rmtree(d)
    with Writer(d, version=8, storage_plugin=StoragePlugin.MCAP) as w:
        conns = {}
        for topic, msgtype, ns, m in msgs:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, msgtype, typestore=ts)
            w.write(conns[topic], ns, ts.serialize_cdr(m, msgtype))
    f = next(d.glob("*.mcap"))
    return f


def write_bag(path: Path):
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC)
    if path.exists():
        path.unlink()
    w = Writer(path)
    w.set_compression(Writer.CompressionFormat.LZ4)
    with w:
        conns = {}
        for topic, msgtype, ns, m in messages(ts, ros1=True):
            if topic not in conns:
                conns[topic] = w.add_connection(topic, msgtype, typestore=ts)
            w.write(conns[topic], ns, ts.serialize_ros1(m, msgtype))


def write_csvs(dirpath: Path):
    """The issue's pool runs: nav state at ~20 Hz with jitter and a duplicate, Euler angles in
    degrees (NED/FRD already), the wrench at 100 Hz; `%time` is 2 ms after the stamp."""
    rows = ["%time,field.header.seq,field.header.stamp,field.header.frame_id,field.position.x,field.position.y,"
            "field.position.z,field.orientation.x,field.orientation.y,field.orientation.z,field.velocity.x,"
            "field.velocity.y,field.velocity.z"]
    jitter = [0, 3, -2, 0, 4, 1, -3, 0, 2, 0, 0]  # ms
    seq = 0
    for k in range(11):
        t_ns = k * 50_000_000 + jitter[k] * 1_000_000
        t = t_ns / 1e9
        ns = T0_NS + t_ns
        heading = 170.0 + 40.0 * t  # deg, wraps past 180 at t = 0.25 s in the export
        h = (heading + 180.0) % 360.0 - 180.0
        row = (f"{ns + 2_000_000},{seq},{ns},odom,{1.0 + t:.17g},{2.0 * t:.17g},{0.5:.17g},"
               f"{1.5:.17g},{-0.5:.17g},{h:.17g},{1.0:.17g},{0.2:.17g},{0.0:.17g}")
        rows.append(row)
        seq += 1
        if k == 5:  # the same message logged twice
            rows.append(row)
    (dirpath / "nav.csv").write_text("\n".join(rows) + "\n")
    rows = ["%time,field.header.seq,field.header.stamp,field.header.frame_id,field.wrench.force.x,"
            "field.wrench.force.y,field.wrench.force.z,field.wrench.torque.x,field.wrench.torque.y,field.wrench.torque.z"]
    for k in range(51):
        ns = T0_NS + k * 10_000_000
        t = k * 0.01
        rows.append(f"{ns + 1_000_000},{k},{ns},base_link,{5.0 + t:.17g},0,0,0,0,{0.25 * k:.17g}")
    (dirpath / "wrench.csv").write_text("\n".join(rows) + "\n")


def main():
    here = Path(__file__).resolve().parent
    f = write_mcap(here / "sensors.mcap")
    os.replace(f, here / "sensors.mcap")
    import shutil

    shutil.rmtree(here / "sensors")
    write_bag(here / "sensors.bag")
    write_csvs(here)
    for p in ["sensors.mcap", "sensors.bag", "nav.csv", "wrench.csv"]:
        print(p, (here / p).stat().st_size, "bytes")


if __name__ == "__main__":
    sys.exit(main())
