"""The 6-DOF diagnosis on data that auv-core did not make (issue 14): each effect hidden in
REMUS 100 records of the independent numpy truth (``remus_truth.py``, from Fossen's published
equations), diagnosed against the shipped vehicle file with its yaw damping free, as a user
would: ``auv.diagnose(train, "remus100", validate=..., params=["damping.linear.N_r"])``.

Records: 240 s of training and 120 s of validation at 2 Hz with 30 % jitter, DVL/AHRS-class
noise, rudder steps of 4-12 deg held 15-30 s, stern-plane steps of 0.5-3 deg, propeller
1100-1500 rpm (the issue's manoeuvres). Each case asserts that the hidden effect is named first,
on its actuator, with its parameters within the stated tolerance, and that nothing false is
named after it.

Tolerances: a current's speed within 5 % and direction within 3 deg (the issue's target); the
other effects' parameters within 10-20 % (their standard errors in these records are 1-5 %; the
tolerance is wider where the parameter trades with another, said per case).
"""

import math

import pytest

import auv
import remus_truth as rt

DEG = math.pi / 180.0


def records(hidden, seed=3, **kw):
    train = rt.record(seed, 240.0, hidden=hidden, **kw)
    valid = rt.record(seed + 100, 120.0, hidden=hidden, **kw)
    return train, valid


def diagnose(hidden, seed=3, **kw):
    train, valid = records(hidden, seed, **kw)
    return auv.diagnose(
        train, "remus100", validate=valid, params=["damping.linear.N_r"], threads=0
    )


def angle_close(a, b, tol):
    return abs((a - b + math.pi) % (2 * math.pi) - math.pi) <= tol


# (case id, hidden effects, expected (effect, actuator, {param: (truth, relative tolerance)}),
#  record options)
CASES = [
    (
        "current",
        rt.Hidden(current_mps=0.3, current_towards_rad=120 * DEG),
        ("ocean_current", None, {"V_c": (0.3, 0.05)}),
        {},
    ),
    (
        "gyro_bias",
        rt.Hidden(gyro_bias_radps=0.5 * DEG),
        ("sensor_bias", None, {"b_r": (0.5 * DEG, 0.1)}),
        {},
    ),
    (
        "rudder_offset",
        rt.Hidden(offset={"delta_r": 1.5 * DEG}),
        ("control_offset", "delta_r", {"delta_r_0": (1.5 * DEG, 0.1)}),
        {},
    ),
    (
        "stern_offset",
        rt.Hidden(offset={"delta_s": 0.5 * DEG}),
        ("control_offset", "delta_s", {"delta_s_0": (0.5 * DEG, 0.15)}),
        {},
    ),
    (
        "rudder_dead_time",
        rt.Hidden(dead_time_s={"delta_r": 1.0}),
        ("actuator_delay", "delta_r", {"tau_d_delta_r": (1.0, 0.1)}),
        {},
    ),
    (
        "stern_dead_time",
        rt.Hidden(dead_time_s={"delta_s": 1.0}),
        ("actuator_delay", "delta_s", {"tau_d_delta_s": (1.0, 0.15)}),
        {},
    ),
    (
        "rudder_stop",
        rt.Hidden(limit={"delta_r": 7 * DEG}),
        ("actuator_saturation", "delta_r", {"delta_r_max": (7 * DEG, 0.05)}),
        {},
    ),
    (
        "stern_stop",
        rt.Hidden(limit={"delta_s": 2 * DEG}),
        ("actuator_saturation", "delta_s", {"delta_s_max": (2 * DEG, 0.1)}),
        {},
    ),
    (
        "rudder_lag",
        rt.Hidden(lag_s={"delta_r": 0.8}),
        ("actuator_lag", "delta_r", {"T_delta_r": (0.8, 0.2)}),
        {},
    ),
    (
        "propeller_lag",
        rt.Hidden(lag_s={"n": 4.0}),
        ("actuator_lag", "n", {"T_n": (4.0, 0.2)}),
        {},
    ),
    (
        "net_weight",
        rt.Hidden(w_minus_b_n=4.0),
        ("buoyancy_offset", None, {"W_minus_B": (4.0, 0.1)}),
        {},
    ),
    (
        "bg",
        rt.Hidden(r_g_z_m=0.03),
        ("restoring_moment", None, {"BG": (0.03, 0.02)}),
        {},
    ),
    (
        "propeller_offset",
        rt.Hidden(offset={"n": 50.0 / 60.0}),
        ("control_offset", "n", {"n_0": (50.0 / 60.0, 0.05)}),
        {},
    ),
    (
        "propeller_dead_time",
        rt.Hidden(dead_time_s={"n": 1.0}),
        ("actuator_delay", "n", {"tau_d_n": (1.0, 0.1)}),
        {},
    ),
    (
        "propeller_stop",
        # Commands 1100-1500 rpm, the shaft stops at 1300.
        rt.Hidden(limit={"n": 1300.0 / 60.0}),
        ("actuator_saturation", "n", {"n_max": (1300.0 / 60.0, 0.05)}),
        {},
    ),
    (
        "stern_lag",
        rt.Hidden(lag_s={"delta_s": 0.8}),
        ("actuator_lag", "delta_s", {"T_delta_s": (0.8, 0.2)}),
        {},
    ),
    (
        "stern_asymmetry",
        rt.Hidden(asymmetry={"delta_s": 0.8}),
        ("thrust_asymmetry", "delta_s", {"k_asym_delta_s": (0.2 / 1.8, 0.2)}),
        {},
    ),
    (
        "cb_forward",
        # 1 mm forward: a bow-up trim moment B x_B of 0.3 N m, about 3 deg of pitch.
        rt.Hidden(cb_x_m=0.001),
        ("buoyancy_offset", None, {"x_B": (0.001, 0.1)}),
        {},
    ),
    (
        "munk",
        # Five percent of the Munk moments the file drops: the straight run is then unstable
        # (sway-yaw eigenvalue +0.34 1/s at 2.2 m/s, in the truth and in auv's vehicle alike),
        # which the plausibility check notes instead of refusing. Measured: f_munk 0.0502.
        rt.Hidden(munk=0.05),
        ("coupling", None, {"f_munk": (0.05, 0.05)}),
        {},
    ),
    (
        "rudder_asymmetry",
        # Negative rudder at 0.8 of the positive gain: k = (1 - 0.8) / (1 + 0.8).
        rt.Hidden(asymmetry={"delta_r": 0.8}),
        ("thrust_asymmetry", "delta_r", {"k_asym_delta_r": (0.2 / 1.8, 0.2)}),
        {},
    ),
]


# Effects the diagnosis misses in these records (measured): expected failures until it finds
# them (strict: a pass is reported, so the mark cannot outlive the fix).
KNOWN_MISSES = {}
# (Munk coupling 5 % was fitted, taking up 90 % of the held-out cost, then refused as unstable
# (0.38 1/s): the truth is unstable there too, by the Munk moment, until the check learnt to
# tell that physics from a fit gone wrong, and the candidate freed the Munk share itself
# instead of four constant cross-derivatives.)
# (BG came back within 3 %, then a false stern-plane asymmetry of 4 % was named, until the
# vehicle file's BG_m moved the centre of gravity in the rigid-body mass matrix as the truth
# does, not only in the restoring moment.)
# (A rudder asymmetry, the negative side at 0.8 of the positive gain, was missed here until the
# integration steps were limited by the fastest actuator mode (OeModel::max_step): the
# sensitivities of the fins' states had been wrong on steady stretches.)

PARAMS = [
    pytest.param(
        c,
        id=c[0],
        marks=[pytest.mark.xfail(strict=True, reason=KNOWN_MISSES[c[0]])]
        if c[0] in KNOWN_MISSES
        else [],
    )
    for c in CASES
]


@pytest.mark.parametrize("case", PARAMS)
def test_each_hidden_effect_is_named_on_its_actuator(case):
    _, hidden, (effect, actuator, params), kw = case
    d = diagnose(hidden, **kw)
    text = d.to_json(indent=1)
    assert d.effects[:1] == [effect], text
    f = d.findings[0]
    assert f.get("actuator") == actuator, f
    for name, (truth, rel) in params.items():
        v = f["params"][name]
        assert abs(v - truth) <= rel * abs(truth), f"{name} = {v}, truth {truth}\n{text}"
    # Nothing false after it.
    assert d.effects == [effect], text
    assert d.extended["plausibility"]["passed"], d.extended["plausibility"]


def test_current_direction_within_3_degrees():
    d = diagnose(rt.Hidden(current_mps=0.3, current_towards_rad=120 * DEG))
    f = d.findings[0]
    assert angle_close(f["params"]["beta_c"], 120 * DEG, 3 * DEG), f


def test_no_effect_no_finding():
    d = diagnose(rt.Hidden())
    assert d.findings == [], d.to_json(indent=1)
    # The yaw damping comes back from the data: the file's -7.454 N m s within 2 %.
    assert abs(d.extended["params"]["damping.linear.N_r"] + 7.454) < 0.02 * 7.454


def test_two_effects_in_one_record_are_found_in_turn():
    hidden = rt.Hidden(
        current_mps=0.25, current_towards_rad=30 * DEG, offset={"delta_r": 1.0 * DEG}
    )
    d = diagnose(hidden)
    assert sorted(d.effects) == ["control_offset", "ocean_current"], d.to_json(indent=1)
    by = {f["effect"]: f for f in d.findings}
    assert abs(by["ocean_current"]["params"]["V_c"] - 0.25) <= 0.05 * 0.25
    assert angle_close(by["ocean_current"]["params"]["beta_c"], 30 * DEG, 3 * DEG)
    assert by["control_offset"]["actuator"] == "delta_r"
    assert abs(by["control_offset"]["params"]["delta_r_0"] - 1.0 * DEG) <= 0.15 * DEG


def test_the_munk_moments_and_a_rudder_offset_are_found_in_turn():
    # The Munk share leaves the extended model unstable in a straight run (as the truth is):
    # the plausibility note must hold in the next round too, or the offset's fit would be
    # refused as unstable. Measured: f_munk 0.0505, offset 1.01 deg.
    d = diagnose(rt.Hidden(munk=0.05, offset={"delta_r": 1.0 * DEG}))
    text = d.to_json(indent=1)
    assert d.effects == ["coupling", "control_offset"], text
    by = {f["effect"]: f for f in d.findings}
    assert abs(by["coupling"]["params"]["f_munk"] - 0.05) <= 0.05 * 0.05, text
    assert by["control_offset"]["actuator"] == "delta_r"
    assert abs(by["control_offset"]["params"]["delta_r_0"] - 1.0 * DEG) <= 0.1 * DEG, text
    plaus = d.extended["plausibility"]
    assert plaus["passed"] and "Munk moment" in plaus["notes"][0], plaus
