"""`auv.read_log` and `auv log` on logs written in the test venv by `rosbags` (ROS 2 bags in MCAP
storage and ROS 1 bags, without ROS installed).

The round trip: a REMUS 100 simulation (scenarios/remus100_turn.toml) written as a ROS 2 bag in
ROS REP 103 frames (ENU world, FLU body) with quaternions (nav_msgs/Odometry at the output rate,
50 Hz) and the commands on std_msgs/Float64 topics at 10 Hz (rudder in degrees, propeller in
rpm); converted back it equals the simulation in NED/FRD to 1e-9. The frame conversion for the
bag is written here with scipy's rotations, independently of the crate's. Why 1e-9: the stamps
are integer nanoseconds (t is exact to 0.5 ns), and the states pass through a quaternion and
back (~1e-16 relative per operation, positions up to ~100 m): 1e-9 leaves a margin of 10^4."""

import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import auv

ROOT = pathlib.Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "tests" / "data" / "logs"
sys.path.insert(0, str(FIXTURES))
import make_fixtures  # noqa: E402  (the fixture writer of the Rust tests, shared)

rosbags = pytest.importorskip("rosbags")
from rosbags.typesys import Stores, get_typestore  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

T0_NS = 1_700_000_000_000_000_000

ROUND_TRIP_MAP = """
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
topic = "/odom"
field = "twist.twist.angular"
frame = "flu"

[columns.delta_r]
topic = "/rudder"
field = "data"
unit = "deg"

[columns.delta_s]
topic = "/stern"
field = "data"

[columns.n]
topic = "/rpm"
field = "data"
unit = "rpm"
"""

NED_FROM_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
FLU_FROM_FRD = np.diag([1.0, -1.0, -1.0])


def rep103_bag(sim, path, cmd_every=5):
    """The simulation as a ROS 2 bag (MCAP): /odom in ENU/FLU, commands every `cmd_every` rows
    (10 Hz for 50 Hz output)."""
    ts = get_typestore(Stores.ROS2_HUMBLE)
    g = ts.types
    V3, P, Q = g["geometry_msgs/msg/Vector3"], g["geometry_msgs/msg/Point"], g["geometry_msgs/msg/Quaternion"]
    cov = np.zeros(36)
    t = sim["t"].to_numpy()
    ns = T0_NS + np.rint(t * 1e9).astype(np.int64)
    # SNAME: R_ned_frd = Rz(psi) Ry(theta) Rx(phi); REP 103: R_enu_flu = T R_ned_frd F.
    r_ned_frd = Rotation.from_euler("ZYX", sim[["psi", "theta", "phi"]].to_numpy()).as_matrix()
    r_enu_flu = NED_FROM_ENU.T @ r_ned_frd @ FLU_FROM_FRD.T
    quats = Rotation.from_matrix(r_enu_flu).as_quat()  # (x, y, z, w)
    msgs = []
    for k in range(len(t)):
        x, y, z = sim["x"][k], sim["y"][k], sim["z"][k]
        q = quats[k]
        odom = g["nav_msgs/msg/Odometry"](
            header=make_fixtures.header(ts, int(ns[k]), "odom", False),
            child_frame_id="base_link",
            pose=g["geometry_msgs/msg/PoseWithCovariance"](
                pose=g["geometry_msgs/msg/Pose"](position=P(y, x, -z), orientation=Q(x=q[0], y=q[1], z=q[2], w=q[3])),
                covariance=cov),
            twist=g["geometry_msgs/msg/TwistWithCovariance"](
                twist=g["geometry_msgs/msg/Twist"](
                    linear=V3(sim["u"][k], -sim["v"][k], -sim["w"][k]),
                    angular=V3(sim["p"][k], -sim["q"][k], -sim["r"][k])),
                covariance=cov))
        msgs.append(("/odom", "nav_msgs/msg/Odometry", int(ns[k]) + 2_000_000, odom))
        if k % cmd_every == 0:  # commands, logged at their own instants
            F = g["std_msgs/msg/Float64"]
            msgs.append(("/rudder", "std_msgs/msg/Float64", int(ns[k]), F(data=math.degrees(sim["delta_r"][k]))))
            msgs.append(("/stern", "std_msgs/msg/Float64", int(ns[k]), F(data=float(sim["delta_s"][k]))))
            msgs.append(("/rpm", "std_msgs/msg/Float64", int(ns[k]), F(data=60.0 * sim["n"][k])))
    msgs.sort(key=lambda m: m[2])
    return make_fixtures.write_mcap(path, msgs, ts)


@pytest.fixture(scope="module")
def turn():
    return auv.simulate(str(ROOT / "scenarios" / "remus100_turn.toml"))


def test_round_trip_of_a_remus_turn_through_a_ros2_bag(turn, tmp_path):
    bag = rep103_bag(turn, tmp_path / "turn.mcap")
    df = auv.read_log(bag, ROUND_TRIP_MAP)
    assert len(df) == len(turn)
    for c in ["t", "x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r", "delta_r", "delta_s", "n"]:
        a, b = turn[c].to_numpy(), df[c].to_numpy()
        tol = 1e-9 * np.maximum(1.0, np.abs(a))
        assert np.all(np.abs(a - b) <= tol), f"{c}: max error {np.max(np.abs(a - b))}"
    assert list(df.columns[:7]) == ["t", "x", "y", "z", "phi", "theta", "psi"]
    rep = {r["topic"]: r for r in df.attrs["report"]["topics"]}
    assert rep["/odom"]["stamps"] == "header stamps"
    assert rep["/rpm"]["stamps"] == "log times (no header stamp)"
    assert df.attrs["t0_ns"] == T0_NS


def test_read_log_data_identifies_like_the_simulation(tmp_path):
    """The DataFrame of `read_log` is data for `auv.identify` as it is: a zig-zag through a ROS 2
    bag gives the fit of the simulation itself (the data agree to 1e-9)."""
    sim = auv.simulate(str(ROOT / "scenarios" / "remus100_zigzag.toml"))
    # The zig-zag's rudder switches at control ticks: commands on every output row.
    df = auv.read_log(rep103_bag(sim, tmp_path / "zz.mcap", cmd_every=1), ROUND_TRIP_MAP)
    a = auv.identify(sim, "steering")
    b = auv.identify(df, "steering")
    for p in ["a11", "a12", "a21", "a22", "b1", "b2"]:
        assert abs(a.params[p] - b.params[p]) <= 1e-6 * abs(a.params[p]), p


def test_the_cli_converts_the_same_bag(turn, tmp_path, auv_bin):
    bag = rep103_bag(turn, tmp_path / "turn.mcap")
    (tmp_path / "map.toml").write_text(ROUND_TRIP_MAP)
    out = tmp_path / "back.csv"
    r = subprocess.run([str(auv_bin), "log", "convert", str(bag), "--map", str(tmp_path / "map.toml"), "-o", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    import pandas as pd

    back = pd.read_csv(out)
    assert np.allclose(back["psi"], turn["psi"], rtol=0, atol=1e-9)
    # A ROS 2 bag directory (as `ros2 bag record` leaves it) reads the same.
    d = tmp_path / "dir"
    d.mkdir()
    bag.rename(d / "dir_0.mcap")
    df = auv.read_log(d, ROUND_TRIP_MAP)
    assert np.allclose(df["x"], turn["x"], rtol=0, atol=1e-9)


def test_ros1_bag_written_by_rosbags(tmp_path):
    """A ROS 1 bag with the fixture's messages: the same columns as the ROS 2 MCAP."""
    make_fixtures.write_bag(tmp_path / "s.bag")
    m = """
[time]
base = "/imu"
[attitude]
topic = "/imu"
field = "orientation"
frame = "enu_flu"
[angular_velocity]
topic = "/imu"
field = "angular_velocity"
frame = "flu"
[columns.z]
topic = "/pressure"
field = "fluid_pressure"
unit = "Pa"
density_kg_m3 = 1025.0
max_gap_secs = 0.3
"""
    a = auv.read_log(tmp_path / "s.bag", m)
    b = auv.read_log(FIXTURES / "sensors.mcap", m)
    assert list(a.columns) == ["t", "z", "phi", "theta", "psi", "p", "q", "r"]
    assert np.array_equal(a["t"], b["t"])
    for c in a.columns[1:]:
        assert np.allclose(a[c], b[c], rtol=0, atol=1e-12, equal_nan=True), c
    s = a["t"].to_numpy()
    assert np.allclose(a["psi"], math.pi / 2 - (3.0 + 1.2 * s), atol=1e-12)
    gap = (s > 0.75) & (s < 1.5)
    assert a["z"][gap].isna().all() and np.allclose(a["z"][~gap], 3.0 + 0.1 * s[~gap], atol=1e-12)


def test_map_errors_name_the_line(tmp_path):
    with pytest.raises(auv.DataError, match=r"no log has topic `/imu2` \(map line 3, column 9\)"):
        auv.read_log(FIXTURES / "sensors.mcap", "[columns.p]\n\ntopic = \"/imu2\"\nfield = \"angular_velocity.x\"\n")
    with pytest.raises(auv.DataError, match=r"map line 3, column 1: unknown field `feild`"):
        auv.read_log(FIXTURES / "sensors.mcap", "[columns.p]\ntopic = \"/imu\"\nfeild = \"x\"\n")
    cut = tmp_path / "cut.mcap"
    cut.write_bytes((FIXTURES / "sensors.mcap").read_bytes()[:5000])
    with pytest.raises(auv.DataError, match="truncated"):
        auv.read_log(cut, "[columns.p]\ntopic = \"/imu\"\nfield = \"angular_velocity.x\"\n")


def test_inspect_log_lists_topics():
    topics = {t["topic"]: t for t in auv.inspect_log(FIXTURES / "sensors.bag", fields=True)}
    assert topics["/wrench"]["type"] == "geometry_msgs/WrenchStamped"
    assert topics["/wrench"]["count"] == 41
    assert topics["/wrench"]["fields"]["wrench.torque.z"] == "float64"
