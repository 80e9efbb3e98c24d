"""Speed of `auv log convert` on a log of more than 1 GB, beside the Python `mcap` reader
(`mcap` + `mcap-ros2-support`) decoding the same fields of the same file.

    python benches/log_convert.py generate /tmp/auv-bench/nav.mcap   # writes the log (rosbags)
    python benches/log_convert.py measure  /tmp/auv-bench/nav.mcap   # both readers under /usr/bin/time -v

Needs: rosbags==0.11.*, mcap==1.6.*, mcap-ros2-support==0.6.*, numpy; the `auv` binary
(AUV_BIN, default target/release/auv). The log is a ROS 2 bag in MCAP storage (uncompressed, as
`ros2 bag record --storage mcap` writes by default) of a vehicle's topics over SECONDS of run time:

    /odom    nav_msgs/msg/Odometry           50 Hz   (mapped: position, quaternion, twist)
    /imu     sensor_msgs/msg/Imu            200 Hz   (mapped: angular velocity)
    /wrench  geometry_msgs/msg/WrenchStamped 100 Hz  (mapped: force, torque)
    /sonar   sensor_msgs/msg/Image            5 Hz   (200 kB frames; not mapped)

Both readers read every message of the three mapped topics and decode the same 15 fields;
`auv log convert` also converts frames and resamples onto the /odom stamps and writes the CSV
(its output), the Python reader keeps the decoded fields in lists (no resampling: its time is a
lower bound for a pandas conversion).
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SECONDS = int(os.environ.get("AUV_BENCH_LOG_SECONDS", "900"))
T0_NS = 1_700_000_000_000_000_000

MAP = """
[time]
base = "/odom"
[position]
topic = "/odom"
field = "pose.pose.position"
frame = "enu"
[attitude]
topic = "/odom"
field = "pose.pose.orientation"
frame = "enu_flu"
[velocity]
topic = "/odom"
field = "twist.twist.linear"
frame = "flu"
[angular_velocity]
topic = "/imu"
field = "angular_velocity"
frame = "flu"
[wrench]
topic = "/wrench"
frame = "flu"
"""


def generate(path: Path) -> None:
    import numpy as np
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    g = ts.types
    Time, Header = g["builtin_interfaces/msg/Time"], g["std_msgs/msg/Header"]
    V3, P, Q = g["geometry_msgs/msg/Vector3"], g["geometry_msgs/msg/Point"], g["geometry_msgs/msg/Quaternion"]
    cov36, cov9 = np.zeros(36), np.zeros(9)
    rng = np.random.default_rng(1)
    image = rng.integers(0, 255, 200_000, dtype=np.uint8)
    d = path.with_suffix("")
    if d.exists():
        import shutil

        shutil.rmtree(d)

    def hdr(ns, frame):
        return Header(stamp=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000), frame_id=frame)

    with Writer(d, version=8, storage_plugin=StoragePlugin.MCAP) as w:
        c_odom = w.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=ts)
        c_imu = w.add_connection("/imu", "sensor_msgs/msg/Imu", typestore=ts)
        c_wr = w.add_connection("/wrench", "geometry_msgs/msg/WrenchStamped", typestore=ts)
        c_img = w.add_connection("/sonar", "sensor_msgs/msg/Image", typestore=ts)
        for ms in range(0, SECONDS * 1000, 5):  # 200 Hz tick
            ns = T0_NS + ms * 1_000_000
            t = ms / 1000.0
            yaw = 0.2 * t
            q = Q(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))
            m = g["sensor_msgs/msg/Imu"](header=hdr(ns, "imu"), orientation=q, orientation_covariance=cov9,
                                         angular_velocity=V3(0.0, 0.0, 0.2), angular_velocity_covariance=cov9,
                                         linear_acceleration=V3(0.0, 0.0, 9.81), linear_acceleration_covariance=cov9)
            w.write(c_imu, ns, ts.serialize_cdr(m, "sensor_msgs/msg/Imu"))
            if ms % 10 == 0:
                m = g["geometry_msgs/msg/WrenchStamped"](header=hdr(ns, "base_link"), wrench=g["geometry_msgs/msg/Wrench"](
                    force=V3(20.0, 0.0, 1.0), torque=V3(0.0, 0.0, 0.5 * math.sin(t))))
                w.write(c_wr, ns, ts.serialize_cdr(m, "geometry_msgs/msg/WrenchStamped"))
            if ms % 20 == 0:
                pose = g["geometry_msgs/msg/Pose"](position=P(math.cos(yaw) * 10, math.sin(yaw) * 10, -2.0), orientation=q)
                m = g["nav_msgs/msg/Odometry"](
                    header=hdr(ns, "odom"), child_frame_id="base_link",
                    pose=g["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=cov36),
                    twist=g["geometry_msgs/msg/TwistWithCovariance"](
                        twist=g["geometry_msgs/msg/Twist"](linear=V3(2.0, 0.0, 0.0), angular=V3(0.0, 0.0, 0.2)),
                        covariance=cov36))
                w.write(c_odom, ns, ts.serialize_cdr(m, "nav_msgs/msg/Odometry"))
            if ms % 200 == 0:
                m = g["sensor_msgs/msg/Image"](header=hdr(ns, "sonar"), height=400, width=500, encoding="mono8",
                                               is_bigendian=0, step=500, data=image)
                w.write(c_img, ns, ts.serialize_cdr(m, "sensor_msgs/msg/Image"))
    f = next(d.glob("*.mcap"))
    os.replace(f, path)
    import shutil

    shutil.rmtree(d)
    print(f"{path}: {path.stat().st_size / 1e9:.3f} GB, {SECONDS} s of log")


def python_reader(path: Path) -> None:
    """The same fields with the Python mcap reader and its ROS 2 decoder."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    cols = {k: [] for k in ["t", "x", "y", "z", "qx", "qy", "qz", "qw", "u", "v", "w",
                            "it", "p", "q", "r", "wt", "X", "Y", "Z", "K", "M", "N"]}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, m in reader.iter_decoded_messages(topics=["/odom", "/imu", "/wrench"]):
            s = m.header.stamp
            if channel.topic == "/odom":
                p, o, v = m.pose.pose.position, m.pose.pose.orientation, m.twist.twist.linear
                for k, val in zip(["t", "x", "y", "z", "qx", "qy", "qz", "qw", "u", "v", "w"],
                                  [s.sec * 10**9 + s.nanosec, p.x, p.y, p.z, o.x, o.y, o.z, o.w, v.x, v.y, v.z]):
                    cols[k].append(val)
            elif channel.topic == "/imu":
                a = m.angular_velocity
                for k, val in zip(["it", "p", "q", "r"], [s.sec * 10**9 + s.nanosec, a.x, a.y, a.z]):
                    cols[k].append(val)
            else:
                fo, to = m.wrench.force, m.wrench.torque
                for k, val in zip(["wt", "X", "Y", "Z", "K", "M", "N"],
                                  [s.sec * 10**9 + s.nanosec, fo.x, fo.y, fo.z, to.x, to.y, to.z]):
                    cols[k].append(val)
    print(f"python mcap reader: {len(cols['t'])} /odom, {len(cols['it'])} /imu, {len(cols['wt'])} /wrench messages")


def timed(cmd: list[str]) -> tuple[float, float, float]:
    """Wall seconds, CPU seconds (user + system) and peak RSS (MB) of `cmd` from /usr/bin/time -v.
    On a shared machine the CPU time is the stable measure; wall clock follows the load."""
    r = subprocess.run(["/usr/bin/time", "-v", *cmd], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"{cmd} failed:\n{r.stdout}\n{r.stderr}")
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (\S+)", r.stderr).group(1)
    parts = [float(x) for x in wall.split(":")]
    secs = sum(p * 60 ** i for i, p in enumerate(reversed(parts)))
    rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", r.stderr).group(1)) / 1024
    cpu = sum(float(re.search(rf"{k} time \(seconds\): (\S+)", r.stderr).group(1)) for k in ["User", "System"])
    return secs, cpu, rss


def measure(path: Path) -> None:
    auv = os.environ.get("AUV_BIN", str(Path(__file__).resolve().parents[1] / "target/release/auv"))
    size = path.stat().st_size
    with tempfile.TemporaryDirectory() as d:
        m = Path(d) / "map.toml"
        m.write_text(MAP)
        out = Path(d) / "out.csv"
        # A first read puts the file in the page cache for both (each is then timed warm).
        subprocess.run(["cat", str(path)], stdout=subprocess.DEVNULL, check=True)
        rows = []
        for _ in range(2):
            rows.append(("auv log convert", *timed([auv, "log", "convert", str(path), "--map", str(m), "-o", str(out)])))
            rows.append(("python mcap + mcap-ros2-support",
                         *timed([sys.executable, __file__, "python-reader", str(path)])))
        print(f"{path}: {size / 1e9:.3f} GB; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
        print(f"{'reader':<34} {'wall s':>8} {'CPU s':>8} {'MB/CPU s':>9} {'peak RSS MB':>12}")
        for name, secs, cpu, rss in rows:
            print(f"{name:<34} {secs:8.2f} {cpu:8.2f} {size / 1e6 / cpu:9.0f} {rss:12.1f}")
        csv_rows = sum(1 for _ in open(out)) - 1
        print(f"auv wrote {csv_rows} rows")


if __name__ == "__main__":
    if len(sys.argv) != 3 or sys.argv[1] not in {"generate", "measure", "python-reader"}:
        sys.exit(__doc__)
    {"generate": generate, "measure": measure, "python-reader": python_reader}[sys.argv[1]](Path(sys.argv[2]))
