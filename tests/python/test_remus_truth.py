"""The independent REMUS 100 truth (remus_truth.py): agreement with auv's own simulation of
vehicles/remus100.toml, physics checks of its own, and what each hidden effect does.

remus_truth.py is written from Fossen's published equations, not from auv-core. Where both
integrate with RK4 on the same step grid (log times on multiples of the step), two correct
implementations of the same equations give the same discrete trajectory up to rounding: the
tolerance of the agreement tests is 1e-9 of each channel's range, four orders above the rounding
seen (1e-13) and far below any modelling difference (a 1 % change of one coefficient moves the
states by about 1e-3).
"""

import math

import numpy as np
import pandas as pd
import pytest

import remus_truth as rt

N_1300 = 1300.0 / 60.0  # rev/s
DEG = math.pi / 180.0


def cruise(n=N_1300, secs=60.0, **kw):
    """The steady straight run at shaft speed n (rev/s), x = y = 0."""
    return rt.steady_state([n, 0.0, 0.0], secs=secs, **kw)


def close(a, b, rel, what=""):
    """max |a - b| <= rel * max(range of b, 1e-9)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale = max(float(np.ptp(b)) if b.size > 1 else 0.0, float(np.max(np.abs(b))), 1e-9)
    err = float(np.max(np.abs(a - b)))
    assert err <= rel * scale, f"{what}: max |diff| {err:.3e} > {rel:g} x {scale:.3e}"


# --- The numbers ------------------------------------------------------------------------------


def test_derived_numbers_match_the_vehicle_file(root):
    """The coefficients derived here from Fossen's base numbers are the vehicle file's."""
    tomllib = pytest.importorskip("tomllib")  # Python 3.11+
    veh = tomllib.loads((root / "vehicles" / "remus100.toml").read_text(encoding="utf-8"))
    m = rt.Remus100()
    assert veh["rho_kgpm3"] == rt.RHO and veh["g_mps2"] == rt.G
    assert veh["spheroid"] == {"length_m": rt.LENGTH, "diameter_m": rt.DIAM}
    assert tuple(veh["r_g_m"]) == rt.R_G and tuple(veh["r_b_m"]) == rt.R_B
    assert veh["added_mass"]["lamb_spheroid"]["r44"] == rt.R44
    tc = veh["damping"]["time_constants"]
    assert (tc["T_surge"], tc["T_sway"], tc["T_heave"], tc["T_yaw"]) == (20.0, 20.0, 20.0, 1.0)
    assert (tc["zeta_roll"], tc["zeta_pitch"]) == (rt.ZETA_ROLL, rt.ZETA_PITCH)
    cf = veh["damping"]["crossflow"]
    assert cf["cd_2d"] == pytest.approx(m.cd_2d, rel=1e-14)
    assert cf["strips"] == rt.CROSSFLOW_STRIPS
    ld = veh["damping"]["hull_lift_drag"]
    assert ld["area_m2"] == pytest.approx(m.S_hull, rel=1e-14)
    assert ld["CD_0"] == pytest.approx(m.CD_0, rel=1e-14)
    (th,) = veh["thrusters"]
    d4 = rt.RHO * rt.D_PROP**4
    assert th["T_nn_forward"] == pytest.approx((1 - rt.T_DEDUCTION) * d4 * rt.KT_0, rel=1e-14)
    assert th["T_nu_forward"] == pytest.approx(
        (1 - rt.T_DEDUCTION) * d4 * (rt.KT_MAX - rt.KT_0) / rt.JA_MAX / rt.D_PROP, rel=1e-14
    )
    assert th["Q_nn_forward"] == pytest.approx(rt.K_PROP_SCALE * d4 * rt.D_PROP * rt.KQ_0, rel=1e-14)
    assert th["wake_fraction"] == rt.WAKE and th["advance_speed"] == "ground_speed"
    assert th["n_max_rps"] == pytest.approx(rt.N_MAX, rel=1e-15)
    assert th["time_constant_s"] == rt.T_PROP
    fins = {f["name"]: f for f in veh["fins"]}
    assert fins["delta_r"]["CL_delta"] == rt.CL_RUDDER and fins["delta_s"]["CL_delta"] == rt.CL_STERN
    for f in fins.values():
        assert f["area_m2"] == pytest.approx(2 * rt.S_FIN, rel=1e-15)
        assert f["position_m"] == [-rt.LENGTH / 2, 0.0, 0.0]
        assert f["delta_max_rad"] == pytest.approx(rt.DELTA_MAX, rel=1e-15)
        assert f["time_constant_s"] == rt.T_FIN
    # The spheroid's mass 4/3 pi rho a b^2, and Lamb's k-factors of its L/D = 8.42 between the
    # tabulated values at L/D = 8 (k1 0.029, k2 0.945) and 10 (0.021, 0.960).
    assert m.mass_kg == pytest.approx(4 / 3 * math.pi * 1026 * 0.8 * 0.095**2, rel=1e-15)
    assert veh["spheroid"]["length_m"] / veh["spheroid"]["diameter_m"] == pytest.approx(8.42, abs=0.01)
    k1, k2, kp = m.k_factors
    assert 0.021 < k1 < 0.029 and 0.945 < k2 < 0.960 and 0.0 < kp < 1.0


# --- Agreement with auv -----------------------------------------------------------------------


def auv_simulate(tmp_path, t, cmd, secs, step, *, vehicle="remus100", current=None):
    """auv's RK4 simulation of logged commands (an [input_csv] scenario, 2 Hz output)."""
    import auv

    pd.DataFrame({"t": t, "n": cmd[:, 0], "delta_r": cmd[:, 1], "delta_s": cmd[:, 2]}).to_csv(
        tmp_path / "cmd.csv", index=False, float_format="%.17g"
    )
    spec = {
        "vehicle": vehicle,
        "duration_secs": secs,
        "integrator": {"method": "rk4", "step_secs": step},
        "output": {"rate_hz": 2.0},
        "input_csv": {"file": "cmd.csv"},
    }
    if current is not None:
        spec["current"] = current
    return auv.simulate(auv.load_scenario(spec, base_dir=tmp_path))


def uniform_manoeuvre(seed, secs):
    """Issue 14's manoeuvre logged every 0.5 s (a multiple of the steps used), from rest."""
    t = np.arange(0.0, secs + 1e-9, 0.5)
    return t, rt.manoeuvre(np.random.default_rng(seed), t, straight_secs=5.0)


def assert_agree(df, mine, rel):
    np.testing.assert_allclose(df["t"].to_numpy(), mine["t"], rtol=0, atol=1e-12)
    for k in rt.STATES + tuple(n + "_actual" for n in rt.INPUTS):
        close(mine[k], df[k].to_numpy(), rel, k)


def test_agrees_with_auv_on_a_manoeuvre(tmp_path):
    """60 s of rudder, stern-plane and propeller steps from rest at 0.01 s: auv and this
    implementation agree to rounding on every state and actuator."""
    t, cmd = uniform_manoeuvre(5, 60.0)
    assert np.ptp(cmd[:, 1]) > 10 * DEG and np.ptp(cmd[:, 2]) > 1 * DEG and np.ptp(cmd[:, 0]) > 100 / 60
    mine = rt.simulate(t, cmd, step=0.01)
    df = auv_simulate(tmp_path, t, cmd, 60.0, 0.01)
    # The manoeuvre moves every channel: a turn of > 100 deg, depth change, roll.
    assert np.ptp(mine["psi"]) > 2.0 and np.ptp(mine["z"]) > 1.0 and np.ptp(mine["v"]) > 0.1
    assert_agree(df, mine, 1e-9)


def vehicle_cases():
    """(name, auv vehicle parameters, auv current, truth model): the same physics written in
    each one's own terms. The truth's defaults differ from auv's vehicle-file parameters in two
    conventions, named by the extra arguments here (see docs/remus_truth.md):
    - W - B: the truth changes B (mass fixed); the file's `weight_n` changes W, and with it the
      roll/pitch damping (w = sqrt(W BG / M)): `w_minus_b_on="weight"`.
    - BG: the truth keeps the nominal roll/pitch damping; the file's `r_g_m.z` recomputes it
      from the new natural frequencies: `damping_follows_bg=True`.
    - Reverse flow (u_r < 0, here when starting from rest): Fossen's angle of attack is
      atan2(w_r, u_r), up to +-pi, in the linear lift CL_alpha alpha; auv takes the lift and drag
      coefficients at atan(w_r / |u_r|): `reverse_flow="symmetric"`."""
    return [
        ("current 0.3 m/s towards 120 deg", {}, {"speed_mps": 0.3, "beta_c_deg": 120.0},
         rt.Remus100(rt.Hidden(current_mps=0.3, current_towards_rad=120 * DEG))),
        ("W - B = 4 N", {"weight_n": 4.0}, None,
         rt.Remus100(rt.Hidden(w_minus_b_n=4.0), w_minus_b_on="weight")),
        ("BG 0.03 m", {"r_g_m.z": 0.03}, None,
         rt.Remus100(rt.Hidden(r_g_z_m=0.03, damping_follows_bg=True))),
        ("CB x 0.02 m", {"r_b_m.x": 0.02}, None,
         rt.Remus100(rt.Hidden(cb_x_m=0.02), reverse_flow="symmetric")),
        ("rudder lag 0.8 s", {"fins.delta_r.time_constant_s": 0.8}, None,
         rt.Remus100(rt.Hidden(lag_s={"delta_r": 0.8}))),
        ("rudder stop 7 deg", {"fins.delta_r.delta_max_rad": 7 * DEG}, None,
         rt.Remus100(rt.Hidden(limit={"delta_r": 7 * DEG}))),
        ("propeller lag 0.3 s", {"thrusters.n.time_constant_s": 0.3}, None,
         rt.Remus100(rt.Hidden(lag_s={"n": 0.3}))),
    ]  # fmt: skip


@pytest.mark.parametrize("case", vehicle_cases(), ids=lambda c: c[0])
def test_agrees_with_auv_with_a_changed_vehicle(tmp_path, case):
    """The hidden effects that the vehicle file can also express give the same trajectory as
    auv with the file changed accordingly (30 s at 0.02 s: both RK4 on the same grid)."""
    import auv

    name, params, current, model = case
    veh = auv.load_vehicle("remus100")
    if "weight_n" in params:
        params = dict(params, weight_n=veh.param("weight_n") + params["weight_n"])
    veh = veh.with_params(**{k.replace(".", "__"): v for k, v in params.items()})
    t, cmd = uniform_manoeuvre(5, 30.0)
    assert np.max(np.abs(cmd[:, 1])) > 8 * DEG  # beyond the 7 deg stop
    mine = rt.simulate(t, cmd, model=model, step=0.02)
    df = auv_simulate(tmp_path, t, cmd, 30.0, 0.02, vehicle=veh, current=current)
    assert_agree(df, mine, 1e-9)


def test_reverse_propeller_asymmetry_agrees_with_auv(tmp_path):
    """Reverse thrust at 0.6 of Fossen's: the truth's asymmetry gain on n against auv's reverse
    coefficients T_nn_reverse, Q_nn_reverse (backing from rest: reverse flow, so the lift
    convention is auv's)."""
    import auv

    veh = auv.load_vehicle("remus100")
    veh = veh.with_params(
        thrusters__n__T_nn_reverse=0.6 * veh.param("thrusters.n.T_nn_reverse"),
        thrusters__n__Q_nn_reverse=0.6 * veh.param("thrusters.n.Q_nn_reverse"),
    )
    t = np.arange(0.0, 20.0 + 1e-9, 0.5)
    cmd = np.zeros((len(t), 3))
    cmd[:, 0] = np.where(t < 10.0, -900.0 / 60.0, 600.0 / 60.0)
    cmd[:, 1] = np.where(t < 5.0, 0.0, 5 * DEG)
    model = rt.Remus100(rt.Hidden(asymmetry={"n": 0.6}), reverse_flow="symmetric")
    mine = rt.simulate(t, cmd, model=model, step=0.02)
    assert mine["u"][20] < -0.5  # backing at 10 s
    assert_agree(auv_simulate(tmp_path, t, cmd, 20.0, 0.02, vehicle=veh), mine, 1e-9)


# --- Physics checks of the truth itself -------------------------------------------------------

ALL_OFF = {k: False for k in rt.TERMS}


@pytest.mark.parametrize("munk", [0.0, 1.0])
def test_kinetic_energy_is_conserved_by_coriolis(munk):
    """With damping, restoring and every force off, M nu' = -C(nu) nu with C skew-symmetric
    conserves 1/2 nu^T M nu; RK4's drift shrinks with h^4 (about 16x per halving)."""
    m = rt.Remus100(rt.Hidden(munk=munk), terms=dict(ALL_OFF, coriolis=True))
    x0 = [0, 0, 0, 0.1, -0.2, 0.3, 1.5, 0.3, -0.2, 0.2, -0.1, 0.3, 0, 0, 0]
    drift = {}
    for h in (0.04, 0.02):
        res = rt.simulate([0.0], np.zeros((1, 3)), model=m, x0=x0, step=h, t_out=np.linspace(0, 20, 21))
        e = np.array([m.kinetic_energy(s) for s in res["state"]])
        drift[h] = np.max(np.abs(e - e[0])) / e[0]
    assert drift[0.02] < 1e-5
    assert drift[0.04] / drift[0.02] > 10.0


def test_energy_with_restoring_forces_is_conserved():
    """With W - B, a CB offset and a new BG, kinetic plus potential energy (-W z_CG + B z_CB) is
    conserved when the dissipative and driving forces are off: g(eta) is the potential's
    gradient in body axes."""
    hid = rt.Hidden(w_minus_b_n=3.0, cb_x_m=0.01, r_g_z_m=0.03)
    m = rt.Remus100(hid, terms=dict(ALL_OFF, coriolis=True, restoring=True))
    x0 = [0, 0, 0, 0.3, -0.2, 0.3, 1.5, 0.3, -0.2, 0.2, -0.1, 0.3, 0, 0, 0]
    drift = {}
    for h in (0.02, 0.01):
        res = rt.simulate([0.0], np.zeros((1, 3)), model=m, x0=x0, step=h, t_out=np.linspace(0, 20, 41))
        e = np.array([m.kinetic_energy(s) + m.potential_energy(s) for s in res["state"]])
        ke = np.array([m.kinetic_energy(s) for s in res["state"]])
        drift[h] = np.max(np.abs(e - e[0])) / ke[0]
    assert np.ptp(ke) > 0.05 * ke[0]  # energy does move between kinetic and potential
    assert np.ptp(res["theta"]) > 0.5  # a large pitch swing (47 deg)
    # RK4's drift, not a physical one: 1e-7 at 0.01 s, 27x less than at 0.02 s.
    assert drift[0.01] < 1e-6
    assert drift[0.02] / drift[0.01] > 10.0


def test_coriolis_terms_equal_fossens_m2c():
    """The hand-expanded C_RB(nu_r) nu_r and C_A(nu_r) nu_r (Munk entries zeroed, a fraction
    put back) equal Fossen's m2c on random states."""
    rng = np.random.default_rng(0)
    for munk in (0.0, 0.3, 1.0):
        m = rt.Remus100(rt.Hidden(munk=munk), terms=dict(ALL_OFF, coriolis=True))
        ca_kept = np.ones((6, 6))
        for i, j in rt.MUNK_ENTRIES:
            ca_kept[i, j] = munk
        for _ in range(5):
            s = np.concatenate([rng.normal(0, 0.3, 6), rng.normal(0, 1, 6), np.zeros(3)])
            nu = s[6:12]
            c = rt.m2c(m.M_RB, nu) + ca_kept * rt.m2c(m.M_A, nu)
            expect = -m.Minv @ (c @ nu)
            got = np.array(m.rhs(list(s), (0.0, 0.0, 0.0))[6:12])
            np.testing.assert_allclose(got, expect, rtol=1e-12, atol=1e-12 * np.max(np.abs(expect)))


def test_crossflow_equals_fossens_strip_sum():
    """The cross-flow drag (closed form where no station's flow changes sign, else the loop)
    equals Fossen's crossFlowDrag sum over 21 stations, written out here."""
    m = rt.Remus100(terms=dict(ALL_OFF, crossflow=True))
    rng = np.random.default_rng(1)
    cd = np.interp(0.5, rt.HOERNER_B2T, rt.HOERNER_CD)
    for _ in range(20):
        v, r = rng.normal(0, 0.3), rng.normal(0, 0.3)
        y = n = 0.0
        x = -0.8
        for _i in range(21):
            ucf = abs(v + x * r) * (v + x * r)
            y -= 0.5 * 1026 * 0.19 * cd * ucf * 0.08
            n -= 0.5 * 1026 * 0.19 * cd * x * ucf * 0.08
            x += 0.08
        s = [0.0] * 15
        s[7], s[11] = v, r
        got = np.array(m.rhs(s, (0.0, 0.0, 0.0))[6:12])
        expect = m.Minv @ np.array([0.0, y, 0.0, 0.0, 0.0, n])
        np.testing.assert_allclose(got, expect, rtol=1e-11, atol=1e-14)


def test_rk4_converges_at_fourth_order():
    """Rudder, stern-plane and propeller steps from cruise, 6 s: the error against h = 5 ms
    falls 2^4 per halving of the step (observed order 4.1-4.6)."""
    x0 = cruise(secs=60.0)
    t = [0.0, 1.0, 4.0]
    cmd = np.array([[N_1300, 0, 0], [N_1300, 8 * DEG, 2 * DEG], [1400 / 60, -6 * DEG, -1 * DEG]])
    steps = (0.08, 0.04, 0.02, 0.005)
    end = {h: rt.simulate(t, cmd, x0=x0, step=h, t_out=[0.0, 6.0])["state"][-1] for h in steps}
    scale = np.maximum(np.abs(end[0.005]), 1e-3)
    err = [np.max(np.abs(end[h] - end[0.005]) / scale) for h in steps[:-1]]
    orders = [math.log2(a / b) for a, b in zip(err, err[1:])]
    assert all(3.7 < o < 4.9 for o in orders), orders
    assert err[-1] < 1e-5


def propeller_thrust(n, va):
    """Fossen's forward thrust (1 - t) rho D^4 (KT_0 n^2 + (KT_max - KT_0)/J_max (V_a/D) n), N,
    from the published numbers (written out, not the module's)."""
    return 0.9 * 1026 * 0.14**4 * (0.4566 * n * n + (0.1798 - 0.4566) / 0.6632 * (va / 0.14) * n)


def hull_drag(u_r, m):
    """Straight-run resistance 0.5 rho u^2 S CD_0 plus the decayed linear surge damping, N."""
    s = 0.7 * 1.6 * 0.19
    cd0 = 0.42 * math.pi * 0.095**2 / s
    return 0.5 * 1026 * u_r * u_r * s * cd0 + m.M[0, 0] / 20 * math.exp(-3 * u_r) * u_r


def bisect(f, lo, hi):
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if (f(lo) > 0) == (f(mid) > 0):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def test_steady_speed_at_1525_rpm():
    """Full shaft speed from rest: the steady speed solves thrust = resistance (2.5536 m/s;
    Fossen's remus100.py: 'maximum speed of 2.5 m/s ... at 1525 rpm'), and the propeller's roll
    moment rho D^5 KQ n^2 / 10 heels the vehicle until W BG sin(phi) balances it."""
    n = 1525 / 60
    s = rt.steady_state([n, 0.0, 0.0], secs=100.0)
    m = rt.Remus100()
    u = bisect(lambda u: propeller_thrust(n, 0.944 * u) - hull_drag(u, m), 1.0, 4.0)
    assert u == pytest.approx(2.5536, abs=1e-4)
    assert s[6] == pytest.approx(u, rel=1e-6)
    assert 2.4 < s[6] < 2.6
    va = 0.944 * s[6]
    torque = 1026 * 0.14**5 * (0.07 * n * n + (0.0312 - 0.07) / 0.6632 * (va / 0.14) * n) / 10
    assert s[3] == pytest.approx(math.asin(torque / (m.W * 0.02)), rel=1e-5)


# --- Hidden effects ---------------------------------------------------------------------------


def rot(phi, th, psi):
    """R(Theta), body to NED."""
    cf, sf, ct, st, cp, sp = (f(a) for a in (phi, th, psi) for f in (math.cos, math.sin))
    return np.array(
        [
            [cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
            [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
            [-st, ct * sf, ct * cf],
        ]
    )


def in_current(x0, hidden):
    """A state moving with the same velocity relative to the water as x0, in the current."""
    x = np.array(x0, dtype=float)
    x[6:9] += rot(*x[3:6]).T @ np.array(hidden.current_ned_mps)
    return x


def test_current_moves_the_water_not_the_vehicle():
    """With the advance speed relative to the water the motion relative to the water does not
    see a uniform current at all (Galilean invariance): the same nu_r and attitude, and the
    position drifts by v_c t."""
    still = rt.Hidden(advance_speed="water_speed")
    cur = rt.Hidden(current_mps=0.3, current_towards_rad=120 * DEG, advance_speed="water_speed")
    t = [0.0, 5.0, 20.0]
    cmd = np.array([[N_1300, 0, 0], [N_1300, 8 * DEG, 2 * DEG], [1200 / 60, -5 * DEG, -1 * DEG]])
    x0 = cruise(hidden=still, secs=30.0)
    out = np.arange(0.0, 31.0, 1.0)
    a = rt.simulate(t, cmd, hidden=still, x0=x0, t_out=out, step=0.02)["state"]
    b = rt.simulate(t, cmd, hidden=cur, x0=in_current(x0, cur), t_out=out, step=0.02)["state"]
    vc = np.array(cur.current_ned_mps)
    nu_r = np.array([s[6:9] - rot(*s[3:6]).T @ vc for s in b])
    # Exact in the equations; RK4 in the two coordinates (nu and nu_r, related through the
    # attitude) differs by its truncation error, 8e-11 at 0.02 s (5e-12 at 0.01 s).
    close(nu_r, a[:, 6:9], 1e-9, "nu_r")
    close(b[:, 3:6], a[:, 3:6], 1e-9, "attitude")
    close(b[:, 9:12], a[:, 9:12], 1e-9, "rates")
    np.testing.assert_allclose(b[:, 0:3] - a[:, 0:3], np.outer(out, vc), atol=1e-9)


def test_current_shifts_the_speed_over_ground():
    """Straight run at 1300 rpm in 0.3 m/s towards 120 deg, heading north: the water's body
    velocity R^T v_c adds to the speed through the water. The file's advance speed is over
    ground, so the propeller sees V_a = 0.944 |nu| and the speed through the water settles where
    thrust(V_a) = resistance(u_r): here u_r is lower than without current, as the ground speed
    (hence V_a) is higher; with the advance speed through the water u_r is unchanged."""
    cur = rt.Hidden(current_mps=0.3, current_towards_rad=120 * DEG)
    x_still = cruise()
    res = rt.simulate([0.0], np.array([[N_1300, 0, 0]]), hidden=cur, x0=in_current(x_still, cur),
                      t_out=[0.0, 60.0], step=0.05)["state"][-1]  # fmt: skip
    m = rt.Remus100(cur)
    uc, vc, wc = rot(*res[3:6]).T @ np.array(cur.current_ned_mps)
    # Heading stays north: the water's along-track component is V_c cos(beta_c - psi).
    assert res[5] == pytest.approx(0.0, abs=1e-3)
    assert uc == pytest.approx(0.3 * math.cos(120 * DEG - res[5]), abs=2e-4)
    assert vc == pytest.approx(0.3 * math.sin(120 * DEG - res[5]), abs=2e-4)

    def ground(u):
        return math.sqrt((u + uc) ** 2 + vc**2 + wc**2)

    u_r = bisect(lambda u: propeller_thrust(N_1300, 0.944 * ground(u)) - hull_drag(u, m), 0.5, 4.0)
    assert res[6] == pytest.approx(u_r + uc, abs=1e-5)
    # Sideways the vehicle moves with the water: v_r keeps the cruise's residual sway (1e-4 m/s
    # from the roll transient; at speed the linear sway damping has decayed by exp(-3 U)).
    assert abs(x_still[7]) < 3e-4
    assert res[7] - vc == pytest.approx(x_still[7], abs=3e-5)
    # Here the ground speed is below the speed through the water, so V_a is lower, the thrust
    # higher and u_r above the current-free speed, by the thrust's speed term only (6 cm/s).
    u_still = x_still[6]
    assert ground(u_r) < u_r and 0.0 < u_r - u_still < 0.1
    # The water-speed advance leaves u_r exactly at the current-free speed.
    wat = rt.Hidden(current_mps=0.3, current_towards_rad=120 * DEG, advance_speed="water_speed")
    x_wat = cruise(hidden=rt.Hidden(advance_speed="water_speed"))
    res_w = rt.simulate([0.0], np.array([[N_1300, 0, 0]]), hidden=wat, x0=in_current(x_wat, wat),
                        t_out=[0.0, 60.0], step=0.05)["state"][-1]  # fmt: skip
    uc_w = (rot(*res_w[3:6]).T @ np.array(wat.current_ned_mps))[0]
    assert res_w[6] - uc_w == pytest.approx(x_wat[6], abs=1e-9)


def test_net_weight_sinks_the_vehicle_at_its_heave_mass():
    """From rest, W - B = 4 N accelerates the vehicle down at (W - B) / (m - Z_wdot): heave does
    not couple with the other DOFs in M when r_g is on the z axis (0.5 % damping correction
    at 0.2 s)."""
    m = rt.Remus100(rt.Hidden(w_minus_b_n=4.0))
    res = rt.simulate([0.0], np.zeros((1, 3)), model=m, step=0.01, t_out=[0.0, 0.2])
    acc = 4.0 / (m.mass_kg * (1.0 + m.k_factors[1]))
    assert res["w"][-1] == pytest.approx(acc * 0.2, rel=0.01)
    assert res["z"][-1] > 0.0  # down


@pytest.mark.parametrize("bg", [0.02, 0.03])
def test_cb_offset_trims_the_pitch_by_the_restoring_moments(bg):
    """At rest with the CB 1 cm forward the vehicle settles nose up at tan(theta) = x_b B /
    (z_g W): the buoyancy's moment against the weight's (BG)."""
    hid = rt.Hidden(cb_x_m=0.01, r_g_z_m=bg)
    res = rt.simulate([0.0], np.zeros((1, 3)), hidden=hid, step=0.05, t_out=[0.0, 100.0])
    assert res["theta"][-1] == pytest.approx(math.atan(0.01 / bg), abs=2e-5)
    assert res["theta"][-1] > 0.0


def turn(hidden=None, rudder=8 * DEG, secs=20.0, t_step=5.0, x0=None, step=0.05, dt=0.5):
    """A rudder step at t_step from the 1300 rpm cruise, logged every dt."""
    t = np.arange(0.0, secs + 1e-9, dt)
    cmd = np.zeros((len(t), 3))
    cmd[:, 0] = N_1300
    cmd[t >= t_step, 1] = rudder
    x0 = cruise() if x0 is None else x0
    return rt.simulate(t, cmd, hidden=hidden, x0=x0, step=step)


@pytest.fixture(scope="module")
def x_cruise():
    return cruise()


def test_rudder_offset_acts_as_a_constant_deflection(x_cruise):
    """A +1.5 deg rudder zero offset with the rudder commanded at zero turns the vehicle to
    port exactly as a 1.5 deg command does."""
    a = turn(rt.Hidden(offset={"delta_r": 1.5 * DEG}), rudder=0.0, x0=x_cruise)
    x0 = x_cruise.copy()
    x0[13] = 1.5 * DEG  # the servo already at 1.5 deg
    b = turn(None, rudder=1.5 * DEG, t_step=0.0, x0=x0)
    close(a["state"][:, :12], b["state"][:, :12], 1e-12, "states")
    close(a["delta_r_actual"], b["delta_r_actual"], 1e-12, "actual")
    assert np.all(a["r"][a["t"] > 5.0] < -0.005)  # port (SNAME: delta_r > 0 turns the bow to port)


def test_dead_time_shifts_the_response_in_time(x_cruise):
    """A 1 s rudder dead time: the yaw rate after a step is the undelayed one 1 s later."""
    a = turn(rt.Hidden(dead_time_s={"delta_r": 1.0}), x0=x_cruise, dt=0.25)
    b = turn(None, x0=x_cruise, dt=0.25)
    shift = 4  # 1 s at 0.25 s
    # To 1e-6 of the response: the cruise state is steady to that level (its residual sway
    # decays over minutes), so shifting the start by 1 s changes little else.
    close(a["state"][shift:, 3:12], b["state"][:-shift, 3:12], 1e-6, "attitude and velocities")
    close(a["r"][shift:], b["r"][:-shift], 1e-6, "r shifted")
    close(a["delta_r_actual"][shift:], b["delta_r_actual"][:-shift], 1e-9, "actual shifted")
    assert abs(a["r"][24] - b["r"][24]) > 0.01  # 1 s after the step (t = 6 s) they differ


def test_rudder_stop_limits_the_deflection(x_cruise):
    """A 7 deg stop: a 12 deg command turns as a 7 deg one; a 5 deg command is unaffected."""
    stop = rt.Hidden(limit={"delta_r": 7 * DEG})
    a = turn(stop, rudder=12 * DEG, x0=x_cruise)
    b = turn(None, rudder=7 * DEG, x0=x_cruise)
    close(a["state"], b["state"], 1e-12, "12 deg against a 7 deg stop")
    assert np.max(np.abs(a["delta_r_actual"])) <= 7 * DEG + 1e-15
    below = turn(stop, rudder=5 * DEG, x0=x_cruise)["state"]
    close(below, turn(None, rudder=5 * DEG, x0=x_cruise)["state"], 1e-14, "5 deg")
    assert abs(turn(None, rudder=12 * DEG, x0=x_cruise)["r"][-1]) > 1.3 * abs(a["r"][-1])


def test_servo_lag_is_first_order_and_keeps_the_steady_turn(x_cruise):
    """A 0.8 s rudder servo: the deflection follows 1 - exp(-t/0.8) after the step, the turn
    builds up later, and the steady turn rate is unchanged."""
    a = turn(rt.Hidden(lag_s={"delta_r": 0.8}), x0=x_cruise, step=0.02)
    b = turn(None, x0=x_cruise, step=0.02)
    after = a["t"] >= 5.0
    tau = a["t"][after] - 5.0
    close(a["delta_r_actual"][after], 8 * DEG * (1 - np.exp(-tau / 0.8)), 1e-8, "lag")
    i1 = int(np.searchsorted(a["t"], 6.0))
    assert abs(a["r"][i1]) < 0.7 * abs(b["r"][i1])
    assert a["r"][-1] == pytest.approx(b["r"][-1], rel=1e-6)


def test_fin_asymmetry_scales_the_negative_side(x_cruise):
    """A rudder whose negative deflections act at 0.7: -8 deg turns as -5.6 deg does; +8 deg is
    unchanged."""
    asym = rt.Hidden(asymmetry={"delta_r": 0.7})
    neg = turn(asym, rudder=-8 * DEG, x0=x_cruise)["state"][:, :12]  # the servo states differ
    close(neg, turn(None, rudder=-5.6 * DEG, x0=x_cruise)["state"][:, :12], 1e-12, "-8 deg at 0.7")
    pos = turn(asym, rudder=8 * DEG, x0=x_cruise)["state"]
    close(pos, turn(None, rudder=8 * DEG, x0=x_cruise)["state"], 1e-14, "+8 deg")


CHAIN_T = np.arange(0.0, 6.0 + 1e-9, 0.25)
CHAIN_STEP = {"n": 200 / 60, "delta_r": 10 * DEG, "delta_s": -3 * DEG}  # step sizes at 1 s
CHAIN_OFFSET = {"n": 20 / 60, "delta_r": 1.5 * DEG, "delta_s": -1.0 * DEG}


def chain(hidden, name):
    """Actuator states only (every force off: the lags do not depend on the motion): a step of
    `name`'s command at t = 1 s from its cruise value, the other inputs held."""
    cmd = np.tile([N_1300, 0.0, 0.0], (len(CHAIN_T), 1))
    j = rt.INPUTS.index(name)
    cmd[CHAIN_T >= 1.0, j] += CHAIN_STEP[name]
    x0 = np.zeros(15)
    x0[12] = N_1300
    m = rt.Remus100(hidden, terms=ALL_OFF)
    return rt.simulate(CHAIN_T, cmd, model=m, x0=x0, step=0.01)


@pytest.mark.parametrize("name", rt.INPUTS)
def test_each_actuator_effect_acts_on_its_own_actuator(name):
    """Zero offset, dead time, stop and lag of each input change that input's actuation as
    defined, and leave the other two alone."""
    base = chain(None, name)
    lag0 = rt.T_PROP if name == "n" else rt.T_FIN
    start = N_1300 if name == "n" else 0.0
    after = CHAIN_T >= 1.0
    tau = CHAIN_T[after] - 1.0
    # The nominal chain: first-order lag of the step.
    # RK4 at 0.01 s on the 0.1 s fin lag: 2e-7 of the step.
    lagged = start + CHAIN_STEP[name] * (1 - np.exp(-tau / lag0))
    close(base[name + "_actual"][after], lagged, 1e-6, "nominal")
    assert np.all(base[name + "_actual"][~after] == start)
    off = CHAIN_OFFSET[name]
    step = CHAIN_STEP[name]
    cases = {
        "offset": (rt.Hidden(offset={name: off}), base[name + "_actual"] + off),
        "dead time": (rt.Hidden(dead_time_s={name: 0.5}),
                      np.interp(CHAIN_T - 0.5, CHAIN_T, base[name + "_actual"])),
        "lag": (rt.Hidden(lag_s={name: 0.6}),
                np.where(CHAIN_T >= 1.0, start + step * (1 - np.exp(-(CHAIN_T - 1.0) / 0.6)), start)),
    }  # fmt: skip
    # A stop halfway up the step: the servo heads for the stop instead.
    cases["stop"] = (
        rt.Hidden(limit={name: abs(start + 0.5 * step)}),
        np.where(CHAIN_T >= 1.0, start + 0.5 * step * (1 - np.exp(-(CHAIN_T - 1.0) / lag0)), start),
    )
    for what, (hid, expect) in cases.items():
        got = chain(hid, name)
        # The dead time moves the step onto a 0.25 s sample, so interpolation is exact there.
        close(got[name + "_actual"], expect, 1e-6, f"{name} {what}")
        for other in rt.INPUTS:
            if other != name:
                close(got[other + "_actual"], base[other + "_actual"], 0.0, f"{other} under {name} {what}")


@pytest.mark.parametrize("name", ["delta_r", "delta_s"])
def test_fin_asymmetry_acts_on_its_own_fin(name):
    """Negative deflection of one fin at gain 0.7 gives the forces of 0.7 times the deflection,
    with the other fin and positive deflections unchanged (the right-hand side at cruise)."""
    j = 12 + rt.INPUTS.index(name)
    s = [0.0] * 15
    s[6], s[7], s[8], s[12] = 2.0, 0.1, 0.05, N_1300
    asym = rt.Remus100(rt.Hidden(asymmetry={name: 0.7}))
    nominal = rt.Remus100()
    for d in (-0.1, 0.1):
        a, b = list(s), list(s)
        a[j], b[j] = d, d * (0.7 if d < 0 else 1.0)
        fa, fb = np.array(asym.rhs(a, (0, 0, 0))[:12]), np.array(nominal.rhs(b, (0, 0, 0))[:12])
        np.testing.assert_allclose(fa, fb, rtol=1e-13, atol=1e-15)
    other = 12 + rt.INPUTS.index("delta_s" if name == "delta_r" else "delta_r")
    a = list(s)
    a[other] = -0.1
    np.testing.assert_array_equal(asym.rhs(a, (0, 0, 0)), nominal.rhs(a, (0, 0, 0)))


def test_reverse_thrust_asymmetry_scales_the_thrust():
    """Astern at -15 rev/s at rest: the surge acceleration (drag-free at u = 0) is 0.6 times
    Fossen's with the gain 0.6, and ahead thrust is unchanged."""
    s = [0.0] * 15
    s[12] = -15.0
    acc = [rt.Remus100(rt.Hidden(asymmetry={"n": k})).rhs(s, (0, 0, 0))[6] for k in (1.0, 0.6)]
    assert acc[0] < 0 and acc[1] == pytest.approx(0.6 * acc[0], rel=1e-12)
    s[12] = 15.0
    ahead = [rt.Remus100(rt.Hidden(asymmetry={"n": k})).rhs(s, (0, 0, 0))[6] for k in (1.0, 0.6)]
    assert ahead[0] == ahead[1] > 0


def test_munk_moment_destabilises_the_turn(x_cruise):
    """Putting back a fraction of the Munk moment N = -(Y_vdot - X_udot) u v (the coupling the
    file drops) tightens the turn: the yaw rate grows with the fraction."""
    r = [abs(turn(rt.Hidden(munk=f), x0=x_cruise)["r"][-1]) for f in (0.0, 0.05, 0.1)]
    assert r[0] < r[1] < r[2] and r[2] > 1.3 * r[0]


def test_gyro_bias_is_in_the_measured_yaw_rate_only():
    """A 0.5 deg/s gyro bias adds to r and nothing else (same seed: same noise)."""
    kw = dict(secs=20.0, step=0.05, warmup_secs=20.0)
    a = rt.record(4, hidden=rt.Hidden(gyro_bias_radps=0.5 * DEG), **kw)
    b = rt.record(4, **kw)
    np.testing.assert_allclose(a["r"] - b["r"], 0.5 * DEG, rtol=0, atol=1e-15)
    for c in rt.COLUMNS:
        if c != "r":
            np.testing.assert_array_equal(a[c], b[c])


# --- Records and the CLI ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def rec():
    return rt.record(7, secs=240.0, step=0.05, truth=True)


def test_record_samples_the_issue_manoeuvre(rec):
    """2 Hz with up to 30 % jitter; rudder steps of 4-12 deg, stern-plane steps of 0.5-3 deg,
    1100-1500 rpm, switching at sample times; FORMATS.md columns."""
    assert list(rec.columns[: len(rt.COLUMNS)]) == list(rt.COLUMNS)
    dt = np.diff(rec["t"])
    assert dt.min() >= 0.35 - 1e-12 and dt.max() <= 0.65 + 1e-12 and abs(dt.mean() - 0.5) < 0.02
    assert 230.0 < rec["t"].iloc[-1] <= 240.0
    rpm = rec["n"] * 60
    assert rpm.min() >= 1100 and rpm.max() <= 1500 and rpm.nunique() >= 3
    dr = np.abs(rec["delta_r"][rec["t"] >= 10.0]) / DEG
    assert dr.min() >= 4 and dr.max() <= 12 and (np.diff(np.sign(rec["delta_r"])) != 0).sum() >= 6
    ds = np.abs(rec["delta_s"][rec["delta_s"] != 0]) / DEG
    assert ds.min() >= 0.5 and ds.max() <= 3
    assert np.all(np.abs(rec["psi"]) <= math.pi)


def test_record_noise_has_the_stated_levels(rec):
    """The measured minus the true states: zero-mean white noise of NOISE's standard deviations
    (480 samples: 3 sigma of a sample std is 10 %)."""
    for c, sd in rt.NOISE.items():
        e = rec[c] - rec["true_" + c]
        if c == "psi":
            e = (e + math.pi) % (2 * math.pi) - math.pi
        assert e.std() == pytest.approx(sd, rel=0.1), c
        assert abs(e.mean()) < 4 * sd / math.sqrt(len(e)), c
    for c in ("x", "y"):
        np.testing.assert_array_equal(rec[c], rec["true_" + c])


def test_cli_writes_a_csv_for_auv_diagnose(tmp_path):
    out = tmp_path / "train.csv"
    code = rt.main(["--seed", "3", "--secs", "20", "--step", "0.05", "--warmup", "10",
                    "--current", "0.3,120", "--offset", "delta_r=1.5", "--lag", "delta_s=0.3",
                    "--rudder", "6,14", "-o", str(out)])  # fmt: skip
    assert code == 0
    df = pd.read_csv(out)
    assert list(df.columns) == list(rt.COLUMNS)
    again = rt.record(
        3, 20.0, step=0.05, warmup_secs=10.0,
        hidden=rt.Hidden(current_mps=0.3, current_towards_rad=120 * DEG, offset={"delta_r": 1.5 * DEG},
                         lag_s={"delta_s": 0.3}),
        rudder_deg=(6.0, 14.0),
    )  # fmt: skip
    dr = np.abs(df["delta_r"][df["delta_r"] != 0]) / DEG
    assert len(dr) > 0 and dr.min() >= 6.0 and dr.max() <= 14.0
    np.testing.assert_allclose(df.to_numpy(), again.to_numpy(), rtol=1e-15, atol=0)


@pytest.mark.parametrize(
    "args, message",
    [
        (["--offset", "rudder=1"], "INPUT=VALUE with INPUT one of"),
        (["--current", "0.3"], "SPEED,TOWARDS_DEG"),
        (["--dead-time", "delta_r=-1"], "negative"),
        (["--munk", "2"], "munk"),
        (["--lag", "n=x"], "not a number"),
        (["--rudder", "12,4"], "LO > HI"),
        (["--rpm", "1100"], "LO,HI"),
    ],
)
def test_cli_rejects_bad_input_with_exit_2_and_writes_nothing(tmp_path, capsys, args, message):
    out = tmp_path / "bad.csv"
    with pytest.raises(SystemExit) as e:
        rt.main(["--seed", "1", "--secs", "5", "-o", str(out), *args])
    assert e.value.code == 2
    assert message in capsys.readouterr().err
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_api_rejects_bad_arguments():
    with pytest.raises(ValueError, match="no input `rudder`"):
        rt.Hidden(offset={"rudder": 0.1})
    with pytest.raises(ValueError, match="strictly increasing"):
        rt.simulate([0.0, 0.0], np.zeros((2, 3)))
    with pytest.raises(ValueError, match="shape"):
        rt.simulate([0.0, 1.0], np.zeros((2, 2)))
    with pytest.raises(ValueError, match="terms: no term"):
        rt.Remus100(terms={"drag": False})
