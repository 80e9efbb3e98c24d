"""Writes the seed corpus of the log fuzz targets (crates/auv-fuzz, docs/robustness.md) with
the `rosbags` package, an independent writer of ROS 2 MCAP and ROS 1 bags: small excerpts
(a few messages per topic) of the test fixtures' closed-form signals
(tests/data/logs/make_fixtures.py), so that byte mutations stay cheap and land in the
structure rather than in long runs of similar messages.

    .venv/bin/python tests/fuzz/corpus/make_log_seeds.py     # needs rosbags==0.11.*, numpy

log_mcap/auv_run.mcap (auv's own JSON MCAP) is written by `auv run` (see the end of main).
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[2]
spec = importlib.util.spec_from_file_location("fixtures", ROOT / "tests/data/logs/make_fixtures.py")
fx = importlib.util.module_from_spec(spec)
spec.loader.exec_module(fx)


def excerpt(msgs, per_topic, topics):
    """The first `per_topic` messages of each of `topics`, in log-time order."""
    seen: dict[str, int] = {}
    out = []
    for m in msgs:
        if m[0] in topics and seen.get(m[0], 0) < per_topic:
            seen[m[0]] = seen.get(m[0], 0) + 1
            out.append(m)
    return out


def mcap(name, topics, per_topic):
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    f = fx.write_mcap(HERE / "log_mcap" / name, excerpt(fx.messages(ts), per_topic, topics), ts)
    os.replace(f, HERE / "log_mcap" / name)
    shutil.rmtree((HERE / "log_mcap" / name).with_suffix(""))


def bag(name, topics, per_topic, compression):
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC)
    path = HERE / "log_bag" / name
    if path.exists():
        path.unlink()
    w = Writer(path)
    if compression:
        w.set_compression(getattr(Writer.CompressionFormat, compression))
    with w:
        conns = {}
        for topic, msgtype, ns, m in excerpt(fx.messages(ts, ros1=True), per_topic, topics):
            if topic not in conns:
                conns[topic] = w.add_connection(topic, msgtype, typestore=ts)
            w.write(conns[topic], ns, ts.serialize_ros1(m, msgtype))


def main():
    mcap("ros2_sensors.mcap", {"/odom", "/wrench", "/pressure", "/rpm"}, 3)
    mcap("ros2_rpm_pressure.mcap", {"/pressure", "/rpm"}, 4)
    bag("wrench_rpm_lz4.bag", {"/wrench", "/rpm", "/pressure"}, 3, "LZ4")
    bag("wrench_rpm_bz2.bag", {"/wrench", "/rpm"}, 3, "BZ2")
    bag("odom_plain.bag", {"/odom", "/rpm"}, 2, None)
    fx.write_csvs(HERE / "log_csv")
    for name, keep in [("nav.csv", 8), ("wrench.csv", 12)]:
        p = HERE / "log_csv" / name
        p.write_text("\n".join(p.read_text().splitlines()[:keep]) + "\n")
    for d in ["log_mcap", "log_bag", "log_csv"]:
        for p in sorted((HERE / d).iterdir()):
            print(p.relative_to(HERE), p.stat().st_size, "bytes")
    # auv's own MCAP: target/release/auv run scenarios/remus100_turn.toml with a 1 s
    # duration, -o log_mcap/auv_run.mcap (written by hand, see docs/robustness.md).


if __name__ == "__main__":
    sys.exit(main())
