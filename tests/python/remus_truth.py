"""An independent REMUS 100 truth simulator: test data that auv-core did not make.

Written from Fossen's published equations (T. I. Fossen, *Handbook of Marine Craft Hydrodynamics
and Motion Control*, 2nd ed., Wiley 2021, sec. 8.4.2, and his PythonVehicleSimulator
``remus100.py`` / ``gnc.py``, commit 7e1db8e), not from auv-core, so that a mistake shared by
auv's simulator and its fit cannot hide in data made by the same code. numpy only (pandas for the
DataFrame of :func:`record`).

The model (SI units, SNAME names, body origin CO at the spheroid's centre, x forward, z down):

    eta' = [R(Theta) v ; T(Theta) omega]                       (v, omega over ground)
    nu'  = Dnu_c + M^-1 (tau + tau_liftdrag + tau_crossflow - C(nu_r) nu_r - D(nu_r) nu_r - g(eta))
    nu_r = nu - [R(Theta)^T v_c ; 0],   Dnu_c = [(R^T v_c) x omega ; 0]

- ``M = M_RB + M_A``: the solid neutrally buoyant spheroid (m = 4/3 pi rho a b^2, Ix = 2/5 m b^2,
  Iy = Iz = 1/5 m (a^2 + b^2) about the CG, moved to the CO by H(r_g)^T M H(r_g)), and Lamb's
  k-factors for the added mass, roll added inertia 0.3 Ix.
- ``C = C_RB(nu_r) + C_A(nu_r)`` from ``m2c``; Fossen zeroes eight entries of C_A (the Munk
  moments and their skew partners); ``munk`` puts a fraction of them back (a coupling the
  vehicle file lacks).
- ``D``: diagonal, from time constants with M (surge, sway, heave 20 s, yaw 1 s) and damping
  ratios in roll (0.3) and pitch (0.8) with w = sqrt(W BG / M_ii); surge and sway scaled by
  exp(-3 U_r).
- Cross-flow drag in sway and yaw by strip theory, Hoerner's 2-D coefficient at B/2T = 0.5,
  summed as Fossen's ``crossFlowDrag`` does (21 stations -L/2, -L/2 + L/20, ..., L/2, each with
  weight L/20).
- Hull lift and drag as a wing (``forceLiftDrag``: span D, S = 0.7 L D, CD_0 from Cd = 0.42,
  Oswald 0.7) at the angle of attack atan2(w_r, u_r).
- Fins at x = -L/2: lift 0.5 rho U^2 A CL delta, drag 0.5 rho U^2 A CL delta^2 (Fossen uses the
  lift coefficient for both), U^2 = u_r^2 + v_r^2 (rudder) or u_r^2 + w_r^2 (stern planes).
  Rudder sign: ours (SNAME, vehicles/remus100.toml) is opposite to Fossen's, delta_r > 0 turns the
  bow to port; delta_s > 0 pitches the bow down in both.
- Propeller (Wageningen B-series linear fits, Allen et al. 2000): thrust (1 - t) rho D^4 (KT_0 |n| n
  + (KT_max - KT_0)/J_max (V_a/D) |n|) for n > 0, (1 - t) rho D^4 KT_0 |n| n otherwise, with
  V_a = 0.944 U; roll moment rho D^5 KQ(...) |n| n / 10 (Fossen's factor). n in rev/s.
- Restoring forces ``gvect`` from W, B, r_g, r_b.
- Actuators: first-order lags (fins 0.1 s, propeller 1 s), limits 15 deg and 1525 rpm.

Where vehicles/remus100.toml states a convention that differs from Fossen's code, this follows
the file: the current is projected with the full attitude, ``R(Theta)^T v_c`` (Fossen's code uses
psi only), with its exact body-frame derivative ``(R^T v_c) x omega`` (his keeps r only); the
propeller's advance speed uses the speed over ground (``advance_speed = "ground_speed"``, as both
Fossen and the file do; ``advance_speed="water_speed"`` is the alternative); n in rev/s; RK4
instead of his forward Euler.

Hidden effects (:class:`Hidden`): a current, W - B, the CB's x offset, the CG height (BG), per
actuator a zero offset, dead time, limit, forward/reverse (positive/negative) gain ratio and lag
time constant, a yaw-rate gyro bias (a sensor effect) and the dropped Munk terms.

The actuator chain of input j (n in rev/s, fins in rad), from the logged command c_j:

    c_j(t - tau_j)  ->  clip to +-limit_j  ->  T_j x' = c - x  ->  x + offset_j  ->  gain
    (dead time)         (servo stop)          (lag state x)       (zero offset)     (k_j below 0)

Integration is RK4 between breakpoints (the sample times, and the sample times shifted by each
dead time), each interval cut into equal steps of at most ``step`` seconds, so that the commands,
held from the sample at which they were logged to the next (zero-order hold), switch exactly at
integration step ends.

CLI (writes the FORMATS.md CSV; ``--help`` lists the options)::

    python tests/python/remus_truth.py --seed 3 --secs 240 --current 0.3,120 -o train.csv
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
import tempfile
from typing import Dict, Mapping, Optional, Sequence, Tuple

import numpy as np

#: Input names in input order (n in rev/s, fins in rad), as in vehicles/remus100.toml.
INPUTS: Tuple[str, ...] = ("n", "delta_r", "delta_s")
#: Rigid-body state names in state order (NED position, ZYX Euler angles, body velocities).
STATES: Tuple[str, ...] = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
#: The columns of the measured-data CSV of FORMATS.md that :func:`record` writes.
COLUMNS: Tuple[str, ...] = ("t",) + STATES + INPUTS
#: DVL/AHRS-class white measurement noise, standard deviation in SI units (the values of
#: tests/vehicle_gen/mod.rs NOISE: 1 cm/s, 0.002 rad/s = 0.11 deg/s, 0.002 rad = 0.11 deg, 2 cm).
NOISE: Dict[str, float] = {
    "u": 0.01,
    "v": 0.01,
    "w": 0.01,
    "p": 0.002,
    "q": 0.002,
    "r": 0.002,
    "phi": 0.002,
    "theta": 0.002,
    "psi": 0.002,
    "z": 0.02,
}

# ---------------------------------------------------------------------------------------------
# Fossen's numbers (remus100.py, gnc.py). Everything else is derived from these.
RHO = 1026.0  # sea water, kg/m^3
G = 9.81  # m/s^2
LENGTH = 1.6  # m
DIAM = 0.19  # m
R_G = (0.0, 0.0, 0.02)  # CG from the CO, m
R_B = (0.0, 0.0, 0.0)  # CB from the CO, m
CD_HULL = 0.42  # Allen et al. (2000): drag on the frontal area pi b^2
OSWALD = 0.7
R44 = 0.3  # roll added inertia / Ix
S_FIN = 0.00665  # one fin, m^2
CL_RUDDER = 0.5
CL_STERN = 0.7
T_SURGE, T_SWAY, T_HEAVE, T_YAW = 20.0, 20.0, 20.0, 1.0  # s
ZETA_ROLL, ZETA_PITCH = 0.3, 0.8
DECAY = 3.0  # exp(-3 U_r) on linear surge and sway damping, s/m
D_PROP = 0.14  # m
T_DEDUCTION = 0.1
WAKE = 0.056  # V_a = (1 - w) U = 0.944 U
JA_MAX = 0.6632
KT_0, KQ_0 = 0.4566, 0.0700
KT_MAX, KQ_MAX = 0.1798, 0.0312
K_PROP_SCALE = 0.1  # Fossen scales the propeller roll moment by 1/10 to match experiments
DELTA_MAX = math.radians(15.0)  # rad
N_MAX = 1525.0 / 60.0  # rev/s
T_FIN, T_PROP = 0.1, 1.0  # actuator time constants, s
CROSSFLOW_STRIPS = 20
# Hoerner's 2-D cross-flow drag coefficient against B/2T (Fossen's digitised table, gnc.Hoerner).
HOERNER_B2T = (
    0.0109, 0.1766, 0.3530, 0.4519, 0.4728, 0.4929, 0.4933, 0.5585, 0.6464, 0.8336,
    0.9880, 1.3081, 1.6392, 1.8600, 2.3129, 2.6000, 3.0088, 3.4508, 3.7379, 4.0031,
)  # fmt: skip
HOERNER_CD = (
    1.9661, 1.9657, 1.8976, 1.7872, 1.5837, 1.2786, 1.2108, 1.0836, 0.9986, 0.8796,
    0.8284, 0.7599, 0.6914, 0.6571, 0.6307, 0.5962, 0.5868, 0.5859, 0.5599, 0.5593,
)  # fmt: skip


def smtrx(a: Sequence[float]) -> np.ndarray:
    """The skew-symmetric matrix S(a) with S(a) b = a x b."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def hmtrx(r: Sequence[float]) -> np.ndarray:
    """The 6x6 transformation H(r) = [[I, S(r)^T], [0, I]] (M_CO = H^T M_CG H)."""
    h = np.eye(6)
    h[0:3, 3:6] = smtrx(r).T
    return h


def m2c(m: np.ndarray, nu: Sequence[float]) -> np.ndarray:
    """Fossen's Coriolis-centripetal matrix of a 6x6 mass matrix (Handbook eq. 3.46, ``m2c``):
    ``C = [[0, -S(M11 v + M12 w)], [-S(M11 v + M12 w), -S(M21 v + M22 w)]]``."""
    m = 0.5 * (m + m.T)
    nu = np.asarray(nu, dtype=float)
    a = m[0:3, 0:3] @ nu[0:3] + m[0:3, 3:6] @ nu[3:6]
    b = m[3:6, 0:3] @ nu[0:3] + m[3:6, 3:6] @ nu[3:6]
    c = np.zeros((6, 6))
    c[0:3, 3:6] = -smtrx(a)
    c[3:6, 0:3] = -smtrx(a)
    c[3:6, 3:6] = -smtrx(b)
    return c


#: The entries of C_A that Fossen sets to zero (remus100.py): Munk moments and skew partners.
MUNK_ENTRIES = ((4, 0), (0, 4), (4, 2), (2, 4), (5, 0), (0, 5), (5, 1), (1, 5))


def lamb_k_factors(a: float, b: float) -> Tuple[float, float, float]:
    """Lamb's k-factors (k1 surge, k2 sway/heave, k' pitch/yaw) of a prolate spheroid with
    semi-axes a > b (Fossen's remus100.py, after Lamb 1932)."""
    e = math.sqrt(1.0 - (b / a) ** 2)
    log = math.log((1.0 + e) / (1.0 - e))
    alpha0 = 2.0 * (1.0 - e**2) / e**3 * (0.5 * log - e)
    beta0 = 1.0 / e**2 - (1.0 - e**2) / (2.0 * e**3) * log
    k1 = alpha0 / (2.0 - alpha0)
    k2 = beta0 / (2.0 - beta0)
    kp = e**4 * (beta0 - alpha0) / ((2.0 - e**2) * (2.0 * e**2 - (2.0 - e**2) * (beta0 - alpha0)))
    return k1, k2, kp


def gvect(w: float, b: float, theta: float, phi: float, r_g, r_b) -> np.ndarray:
    """Restoring forces and moments about the CO of a submerged body (``gvect``), N and N m."""
    sth, cth, sphi, cphi = math.sin(theta), math.cos(theta), math.sin(phi), math.cos(phi)
    gx, gy, gz = (r_g[i] * w - r_b[i] * b for i in range(3))
    return np.array(
        [
            (w - b) * sth,
            -(w - b) * cth * sphi,
            -(w - b) * cth * cphi,
            -gy * cth * cphi + gz * cth * sphi,
            gz * sth + gx * cth * cphi,
            -gx * cth * sphi - gy * sth,
        ]
    )


# ---------------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Hidden:
    """Effects hidden in the truth, each off by default. Per-actuator maps are keyed by input
    name (``n``, ``delta_r``, ``delta_s``); fins in rad, the propeller in rev/s.

    - ``current_mps``, ``current_towards_rad``: a constant irrotational current of this speed
      flowing towards this direction (clockwise from north, Fossen's beta_c); ``current_down_mps``
      its downward component.
    - ``w_minus_b_n``: net weight W - B, N (B changed, mass unchanged; > 0 sinks).
    - ``cb_x_m``: the centre of buoyancy's x offset from the CO, m (> 0 forward: bow-up moment).
    - ``r_g_z_m``: the CG's z (= BG, as the CB is at the CO), m (Fossen: 0.02). The damping keeps
      the nominal vehicle's numbers unless ``damping_follows_bg`` (then D44, D55 follow the new
      natural frequencies, as the time-constant recipe would give).
    - ``offset``: actuator zero offset (the actual deflection or shaft speed minus the servo's).
    - ``dead_time_s``: dead time between the logged command and the actuator, s.
    - ``limit``: the servo stop (|command| is clipped), replacing 15 deg / 1525 rpm.
    - ``asymmetry``: the gain for negative deflection / reverse shaft speed relative to positive
      (fins: the effective deflection is k delta for delta < 0; propeller: thrust and torque are k
      times Fossen's reverse thrust for n < 0).
    - ``lag_s``: the actuator's first-order time constant, replacing 0.1 s (fins) / 1 s (n).
    - ``gyro_bias_radps``: a constant bias of the measured yaw rate r, rad/s (sensor only).
    - ``munk``: the fraction (0..1) of the C_A entries Fossen drops that is put back.
    - ``advance_speed``: ``"ground_speed"`` (the file's and Fossen's V_a = 0.944 |v|) or
      ``"water_speed"`` (0.944 |v_r|).
    """

    current_mps: float = 0.0
    current_towards_rad: float = 0.0
    current_down_mps: float = 0.0
    w_minus_b_n: float = 0.0
    cb_x_m: float = 0.0
    r_g_z_m: float = R_G[2]
    damping_follows_bg: bool = False
    offset: Mapping[str, float] = dataclasses.field(default_factory=dict)
    dead_time_s: Mapping[str, float] = dataclasses.field(default_factory=dict)
    limit: Mapping[str, float] = dataclasses.field(default_factory=dict)
    asymmetry: Mapping[str, float] = dataclasses.field(default_factory=dict)
    lag_s: Mapping[str, float] = dataclasses.field(default_factory=dict)
    gyro_bias_radps: float = 0.0
    munk: float = 0.0
    advance_speed: str = "ground_speed"

    def __post_init__(self):
        for name in ("offset", "dead_time_s", "limit", "asymmetry", "lag_s"):
            m = getattr(self, name)
            for k, v in m.items():
                if k not in INPUTS:
                    raise ValueError(f"{name}: no input `{k}` (inputs: {', '.join(INPUTS)})")
                if not math.isfinite(v):
                    raise ValueError(f"{name}.{k}: {v} is not finite")
            object.__setattr__(self, name, dict(m))
        for k, v in self.dead_time_s.items():
            if v < 0:
                raise ValueError(f"dead_time_s.{k}: {v} s is negative")
        for k, v in self.limit.items():
            if v <= 0:
                raise ValueError(f"limit.{k}: {v} is not positive")
        for k, v in self.asymmetry.items():
            if v <= 0:
                raise ValueError(f"asymmetry.{k}: {v} is not positive")
        for k, v in self.lag_s.items():
            if v <= 0:
                raise ValueError(f"lag_s.{k}: {v} s is not positive")
        for name in ("current_mps", "current_towards_rad", "current_down_mps", "w_minus_b_n",
                     "cb_x_m", "r_g_z_m", "gyro_bias_radps", "munk"):  # fmt: skip
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"{name}: {getattr(self, name)} is not finite")
        if self.current_mps < 0:
            raise ValueError(f"current_mps: {self.current_mps} m/s is negative")
        if self.r_g_z_m <= R_B[2]:
            raise ValueError(f"r_g_z_m: {self.r_g_z_m} m puts the CG at or above the CB")
        if not 0.0 <= self.munk <= 1.0:
            raise ValueError(f"munk: {self.munk} is not in [0, 1]")
        if self.advance_speed not in ("ground_speed", "water_speed"):
            raise ValueError(f"advance_speed: `{self.advance_speed}` is not ground_speed or water_speed")

    @property
    def current_ned_mps(self) -> Tuple[float, float, float]:
        """The current's velocity in NED, m/s."""
        v, b = self.current_mps, self.current_towards_rad
        return (v * math.cos(b), v * math.sin(b), self.current_down_mps)


# Terms of the equations that can be switched off (for the energy check).
TERMS = ("damping", "crossflow", "liftdrag", "restoring", "fins", "propeller", "coriolis")


class Remus100:
    """Fossen's REMUS 100 with hidden effects: parameters and the right-hand side.

    ``terms`` switches off parts of the equations (names in :data:`TERMS`), for physics checks.
    The state is ``x y z phi theta psi u v w p q r`` then the three actuator lag states
    ``n delta_r delta_s`` (rev/s, rad), 15 in all.

    Two conventions where auv's vehicle file differs from the defaults (both physical
    choices; docs/remus_truth.md measures the differences):

    - ``reverse_flow``: ``"fossen"`` takes the hull's angle of attack atan2(w_r, u_r) into the
      linear lift CL_alpha alpha (``forceLiftDrag``), so that |alpha| nears pi when u_r < 0;
      ``"symmetric"`` takes the lift and drag coefficients at atan(w_r / |u_r|) (auv's), both
      rotating the forces by atan2(w_r, u_r). The same for u_r > 0.
    - ``w_minus_b_on``: ``"buoyancy"`` makes W - B by lowering B; ``"weight"`` by raising W (the
      file's ``weight_n``), which also raises the restoring moments z_g W and the roll/pitch
      damping 2 zeta sqrt(W BG M_ii).
    """

    def __init__(
        self,
        hidden: Optional[Hidden] = None,
        *,
        terms: Optional[Mapping[str, bool]] = None,
        reverse_flow: str = "fossen",
        w_minus_b_on: str = "buoyancy",
    ):
        self.hidden = hidden if hidden is not None else Hidden()
        if reverse_flow not in ("fossen", "symmetric"):
            raise ValueError(f"reverse_flow: `{reverse_flow}` is not fossen or symmetric")
        if w_minus_b_on not in ("buoyancy", "weight"):
            raise ValueError(f"w_minus_b_on: `{w_minus_b_on}` is not buoyancy or weight")
        self.reverse_flow = reverse_flow
        self.w_minus_b_on = w_minus_b_on
        self.terms = {t: True for t in TERMS}
        for k, v in (terms or {}).items():
            if k not in self.terms:
                raise ValueError(f"terms: no term `{k}` ({', '.join(TERMS)})")
            self.terms[k] = bool(v)
        h = self.hidden
        a, b = LENGTH / 2.0, DIAM / 2.0
        self.mass_kg = 4.0 / 3.0 * math.pi * RHO * a * b**2
        m = self.mass_kg
        self.I_cg = (2.0 / 5.0 * m * b**2, 1.0 / 5.0 * m * (a**2 + b**2), 1.0 / 5.0 * m * (a**2 + b**2))
        self.W = m * G
        self.B = self.W - h.w_minus_b_n
        if w_minus_b_on == "weight":
            self.B = self.W
            self.W = self.B + h.w_minus_b_n
        self.r_g = (R_G[0], R_G[1], h.r_g_z_m)
        self.r_b = (h.cb_x_m, R_B[1], R_B[2])
        self.M_RB = self._m_rb(self.r_g)
        k1, k2, kp = lamb_k_factors(a, b)
        self.k_factors = (k1, k2, kp)
        self.M_A = np.diag([m * k1, m * k2, m * k2, R44 * self.I_cg[0], kp * self.I_cg[1], kp * self.I_cg[1]])
        self.M = self.M_RB + self.M_A
        self.Minv = np.linalg.inv(self.M)
        # Linear damping from the nominal vehicle's M, W and BG (or the hidden BG on request).
        r_g_damp = self.r_g if h.damping_follows_bg else R_G
        m_damp = self._m_rb(r_g_damp) + self.M_A
        bg = r_g_damp[2] - R_B[2]
        w_roll = math.sqrt(self.W * bg / m_damp[3, 3])
        w_pitch = math.sqrt(self.W * bg / m_damp[4, 4])
        self.D_lin = np.array(
            [
                m_damp[0, 0] / T_SURGE,
                m_damp[1, 1] / T_SWAY,
                m_damp[2, 2] / T_HEAVE,
                m_damp[3, 3] * 2.0 * ZETA_ROLL * w_roll,
                m_damp[4, 4] * 2.0 * ZETA_PITCH * w_pitch,
                m_damp[5, 5] / T_YAW,
            ]
        )
        self.S_hull = 0.7 * LENGTH * DIAM
        self.CD_0 = CD_HULL * math.pi * b**2 / self.S_hull
        self.cd_2d = float(np.interp(DIAM / (2.0 * DIAM), HOERNER_B2T, HOERNER_CD))
        lag = {"n": T_PROP, "delta_r": T_FIN, "delta_s": T_FIN}
        lag.update(h.lag_s)
        self.lag_s = tuple(float(lag[k]) for k in INPUTS)
        lim = {"n": N_MAX, "delta_r": DELTA_MAX, "delta_s": DELTA_MAX}
        lim.update(h.limit)
        self.limit = tuple(float(lim[k]) for k in INPUTS)
        self.offset = tuple(float(h.offset.get(k, 0.0)) for k in INPUTS)
        self.dead_time_s = tuple(float(h.dead_time_s.get(k, 0.0)) for k in INPUTS)
        self.asymmetry = tuple(float(h.asymmetry.get(k, 1.0)) for k in INPUTS)
        self.rhs = self._make_rhs()

    def _m_rb(self, r_g) -> np.ndarray:
        m = self.mass_kg
        m_cg = np.diag([m, m, m, *self.I_cg])
        hm = hmtrx(r_g)
        return hm.T @ m_cg @ hm

    def applied_command(self, c: Sequence[float]) -> Tuple[float, float, float]:
        """The servo reference for a (delayed) command: clipped to the limits."""
        return tuple(max(-lim, min(lim, float(ci))) for ci, lim in zip(c, self.limit))

    def actuation(self, lag_state: Sequence[float]) -> Tuple[float, float, float]:
        """The physical shaft speed (rev/s) and fin angles (rad) of a lag state: plus the zero
        offset (the asymmetry gain acts in the forces)."""
        return tuple(x + o for x, o in zip(lag_state, self.offset))

    def _make_rhs(self):
        """The right-hand side f(state, servo reference) as a closure over float constants
        (pure Python floats: about ten times faster than numpy on 15 states)."""
        on = self.terms
        h = self.hidden
        cos, sin, sqrt, exp, atan2, tan = math.cos, math.sin, math.sqrt, math.exp, math.atan2, math.tan
        vcn, vce, vcd = h.current_ned_mps
        ground_advance = h.advance_speed == "ground_speed"
        mrb = self.M_RB
        mrb = 0.5 * (mrb + mrb.T)
        m11 = [[float(mrb[i, j]) for j in range(3)] for i in range(3)]
        m12 = [[float(mrb[i, j + 3]) for j in range(3)] for i in range(3)]
        m21 = [[float(mrb[i + 3, j]) for j in range(3)] for i in range(3)]
        m22 = [[float(mrb[i + 3, j + 3]) for j in range(3)] for i in range(3)]
        A11, A22, A33, A44, A55, A66 = (float(x) for x in np.diag(self.M_A))
        f_munk = float(h.munk)
        minv = [[float(self.Minv[i, j]) for j in range(6)] for i in range(6)]
        d1, d2, d3, d4, d5, d6 = (float(x) for x in self.D_lin)
        coriolis = on["coriolis"]
        damping = on["damping"]
        # Hull lift and drag (forceLiftDrag): AR = b^2 / S with span b = D.
        ar = DIAM**2 / self.S_hull
        cl_alpha = math.pi * ar / (1.0 + math.sqrt(1.0 + (ar / 2.0) ** 2))
        cd0 = self.CD_0
        k_ind = 1.0 / (math.pi * OSWALD * ar)
        symmetric = self.reverse_flow == "symmetric"
        q_ld = 0.5 * RHO * self.S_hull if on["liftdrag"] else 0.0
        # Cross-flow drag (crossFlowDrag): Fossen's 21 stations of weight L/20.
        dx = LENGTH / CROSSFLOW_STRIPS
        stations = [-LENGTH / 2.0 + i * dx for i in range(CROSSFLOW_STRIPS + 1)]
        k_cf = 0.5 * RHO * DIAM * self.cd_2d * dx
        half_l, n_st = LENGTH / 2.0, float(len(stations))
        sum_x2 = math.fsum(x * x for x in stations)
        crossflow = on["crossflow"]
        # Restoring.
        W, B = self.W, self.B
        gx, gy, gz = (self.r_g[i] * W - self.r_b[i] * B for i in range(3))
        restoring = on["restoring"]
        # Fins (A = 2 S_fin at x = -L/2); drag with the lift coefficient, as Fossen.
        fins = on["fins"]
        q_r = 0.5 * RHO * 2.0 * S_FIN * CL_RUDDER if fins else 0.0
        q_s = 0.5 * RHO * 2.0 * S_FIN * CL_STERN if fins else 0.0
        x_r = x_s = -LENGTH / 2.0
        # Propeller.
        prop = on["propeller"]
        kt_n = RHO * D_PROP**4 * KT_0 if prop else 0.0
        kt_u = RHO * D_PROP**4 * (KT_MAX - KT_0) / JA_MAX / D_PROP if prop else 0.0
        kq_n = RHO * D_PROP**5 * KQ_0 if prop else 0.0
        kq_u = RHO * D_PROP**5 * (KQ_MAX - KQ_0) / JA_MAX / D_PROP if prop else 0.0
        wake = 1.0 - WAKE
        ded = 1.0 - T_DEDUCTION
        on0, or0, os0 = self.offset
        kn, kr, ks = self.asymmetry
        tn, tr, ts = self.lag_s

        def rhs(s, c):
            _, _, _, phi, th, psi, u, v, w, p, q, r, xn, xr, xs = s
            cf, sf, ct, st, cp, sp = cos(phi), sin(phi), cos(th), sin(th), cos(psi), sin(psi)
            # R(Theta), body to NED, ZYX.
            r00, r01, r02 = cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st
            r10, r11, r12 = sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf
            r20, r21, r22 = -st, ct * sf, ct * cf
            # Current in body axes, R^T v_c, and its derivative (R^T v_c) x omega.
            uc = r00 * vcn + r10 * vce + r20 * vcd
            vc = r01 * vcn + r11 * vce + r21 * vcd
            wc = r02 * vcn + r12 * vce + r22 * vcd
            ur, vr, wr = u - uc, v - vc, w - wc
            U_r = sqrt(ur * ur + vr * vr + wr * wr)
            # Generalised forces, accumulated in f0..f5.
            f0 = f1 = f2 = f3 = f4 = f5 = 0.0
            if coriolis:
                # -C_RB(nu_r) nu_r = [a x w ; a x v_r + b x w].
                a0 = (
                    m11[0][0] * ur + m11[0][1] * vr + m11[0][2] * wr
                    + m12[0][0] * p + m12[0][1] * q + m12[0][2] * r
                )
                a1 = (
                    m11[1][0] * ur + m11[1][1] * vr + m11[1][2] * wr
                    + m12[1][0] * p + m12[1][1] * q + m12[1][2] * r
                )
                a2 = (
                    m11[2][0] * ur + m11[2][1] * vr + m11[2][2] * wr
                    + m12[2][0] * p + m12[2][1] * q + m12[2][2] * r
                )
                b0 = (
                    m21[0][0] * ur + m21[0][1] * vr + m21[0][2] * wr
                    + m22[0][0] * p + m22[0][1] * q + m22[0][2] * r
                )
                b1 = (
                    m21[1][0] * ur + m21[1][1] * vr + m21[1][2] * wr
                    + m22[1][0] * p + m22[1][1] * q + m22[1][2] * r
                )
                b2 = (
                    m21[2][0] * ur + m21[2][1] * vr + m21[2][2] * wr
                    + m22[2][0] * p + m22[2][1] * q + m22[2][2] * r
                )
                f0 += a1 * r - a2 * q
                f1 += a2 * p - a0 * r
                f2 += a0 * q - a1 * p
                f3 += a1 * wr - a2 * vr + b1 * r - b2 * q
                f4 += a2 * ur - a0 * wr + b2 * p - b0 * r
                f5 += a0 * vr - a1 * ur + b0 * q - b1 * p
                # -C_A(nu_r) nu_r with Fossen's zeroed entries (fraction munk put back).
                f1 -= -A33 * wr * p
                f2 -= A22 * vr * p
                f3 -= (A33 - A22) * vr * wr + (A66 - A55) * q * r
                f4 -= (A44 - A66) * p * r
                f5 -= (A55 - A44) * p * q
                if f_munk:
                    f0 -= f_munk * (A33 * wr * q - A22 * vr * r)
                    f1 -= f_munk * A11 * ur * r
                    f2 -= -f_munk * A11 * ur * q
                    f4 -= f_munk * (A11 - A33) * ur * wr
                    f5 -= f_munk * (A22 - A11) * ur * vr
            if damping:
                decay = exp(-DECAY * U_r)
                f0 -= d1 * decay * ur
                f1 -= d2 * decay * vr
                f2 -= d3 * wr
                f3 -= d4 * p
                f4 -= d5 * q
                f5 -= d6 * r
            if q_ld:
                alpha = atan2(wr, ur)
                cl = cl_alpha * (atan2(wr, abs(ur)) if symmetric else alpha)
                cd = cd0 + cl * cl * k_ind
                qd = q_ld * U_r * U_r
                ca, sa = cos(alpha), sin(alpha)
                f0 += -ca * qd * cd + sa * qd * cl
                f2 += -sa * qd * cd - ca * qd * cl
            if crossflow:
                if abs(vr) >= half_l * abs(r):
                    # No station changes sign: the sums in closed form (the stations are
                    # symmetric about the CO, so the odd moments of x vanish).
                    sgn = 1.0 if vr > 0.0 else -1.0
                    yh = -sgn * (n_st * vr * vr + sum_x2 * r * r)
                    nh = -sgn * 2.0 * sum_x2 * vr * r
                else:
                    yh = nh = 0.0
                    for xl in stations:
                        vx = vr + xl * r
                        ucf = abs(vx) * vx
                        yh -= ucf
                        nh -= xl * ucf
                f1 += k_cf * yh
                f5 += k_cf * nh
            if restoring:
                f0 -= (W - B) * st
                f1 -= -(W - B) * ct * sf
                f2 -= -(W - B) * ct * cf
                f3 -= -gy * ct * cf + gz * ct * sf
                f4 -= gz * st + gx * ct * cf
                f5 -= -gx * ct * sf - gy * st
            # Actuation: lag state + zero offset; negative side scaled by the asymmetry gain.
            dr = xr + or0
            ds = xs + os0
            if dr < 0.0:
                dr *= kr
            if ds < 0.0:
                ds *= ks
            if fins:
                urh2 = ur * ur + vr * vr
                urv2 = ur * ur + wr * wr
                y_r = q_r * urh2 * dr  # our delta_r = -Fossen's: + turns to port
                z_s = -q_s * urv2 * ds
                f0 += -q_r * urh2 * dr * dr - q_s * urv2 * ds * ds
                f1 += y_r
                f2 += z_s
                f4 += -x_s * z_s
                f5 += x_r * y_r
            if prop:
                n = xn + on0
                if ground_advance:
                    va = wake * sqrt(u * u + v * v + w * w)
                else:
                    va = wake * U_r
                an = abs(n)
                if n > 0.0:
                    thrust = kt_n * an * n + kt_u * va * an
                    torque = kq_n * an * n + kq_u * va * an
                else:
                    thrust = kn * kt_n * an * n
                    torque = kn * kq_n * an * n
                f0 += ded * thrust
                f3 += K_PROP_SCALE * torque
            # nu' = Dnu_c + M^-1 tau.
            du = (
                minv[0][0] * f0 + minv[0][1] * f1 + minv[0][2] * f2
                + minv[0][3] * f3 + minv[0][4] * f4 + minv[0][5] * f5
            )
            dv = (
                minv[1][0] * f0 + minv[1][1] * f1 + minv[1][2] * f2
                + minv[1][3] * f3 + minv[1][4] * f4 + minv[1][5] * f5
            )
            dw = (
                minv[2][0] * f0 + minv[2][1] * f1 + minv[2][2] * f2
                + minv[2][3] * f3 + minv[2][4] * f4 + minv[2][5] * f5
            )
            dp = (
                minv[3][0] * f0 + minv[3][1] * f1 + minv[3][2] * f2
                + minv[3][3] * f3 + minv[3][4] * f4 + minv[3][5] * f5
            )
            dq = (
                minv[4][0] * f0 + minv[4][1] * f1 + minv[4][2] * f2
                + minv[4][3] * f3 + minv[4][4] * f4 + minv[4][5] * f5
            )
            dr_ = (
                minv[5][0] * f0 + minv[5][1] * f1 + minv[5][2] * f2
                + minv[5][3] * f3 + minv[5][4] * f4 + minv[5][5] * f5
            )
            du += vc * r - wc * q
            dv += wc * p - uc * r
            dw += uc * q - vc * p
            # Kinematics.
            tt = tan(th)
            return (
                r00 * u + r01 * v + r02 * w,
                r10 * u + r11 * v + r12 * w,
                r20 * u + r21 * v + r22 * w,
                p + (q * sf + r * cf) * tt,
                q * cf - r * sf,
                (q * sf + r * cf) / ct,
                du,
                dv,
                dw,
                dp,
                dq,
                dr_,
                (c[0] - xn) / tn,
                (c[1] - xr) / tr,
                (c[2] - xs) / ts,
            )

        return rhs

    # -----------------------------------------------------------------------------------------
    def kinetic_energy(self, s: Sequence[float]) -> float:
        """1/2 nu^T M nu, J (nu over ground; the energy check runs without current)."""
        nu = np.asarray(s[6:12], dtype=float)
        return 0.5 * float(nu @ self.M @ nu)

    def potential_energy(self, s: Sequence[float]) -> float:
        """Potential of weight and buoyancy, J: -W z_CG + B z_CB (z down), from the NED
        depths of the CG and CB, so that g(eta) is its gradient."""
        phi, th = s[3], s[4]
        down = np.array([-math.sin(th), math.cos(th) * math.sin(phi), math.cos(th) * math.cos(phi)])
        z = s[2]
        return -self.W * (z + down @ self.r_g) + self.B * (z + down @ self.r_b)


def rk4_step(f, s, c, h):
    """One classical Runge-Kutta step of s' = f(s, c) with c held."""
    k1 = f(s, c)
    s2 = [si + 0.5 * h * ki for si, ki in zip(s, k1)]
    k2 = f(s2, c)
    s3 = [si + 0.5 * h * ki for si, ki in zip(s, k2)]
    k3 = f(s3, c)
    s4 = [si + h * ki for si, ki in zip(s, k3)]
    k4 = f(s4, c)
    return [si + h / 6.0 * (a + 2.0 * b + 2.0 * cc + d) for si, a, b, cc, d in zip(s, k1, k2, k3, k4)]


def _check_log(t: np.ndarray, cmd: np.ndarray):
    if t.ndim != 1 or len(t) < 1:
        raise ValueError("t: needs at least one sample time")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ValueError("t: sample times must be finite and strictly increasing")
    if cmd.shape != (len(t), 3):
        raise ValueError(f"commands: shape {cmd.shape}, expected ({len(t)}, 3) for n, delta_r, delta_s")
    if not np.all(np.isfinite(cmd)):
        raise ValueError("commands: not finite")


def simulate(
    t: Sequence[float],
    commands: np.ndarray,
    *,
    model: Optional[Remus100] = None,
    hidden: Optional[Hidden] = None,
    x0: Optional[Sequence[float]] = None,
    step: float = 0.01,
    t_out: Optional[Sequence[float]] = None,
) -> Dict[str, np.ndarray]:
    """Noise-free simulation of logged commands.

    ``commands`` is (len(t), 3): ``n`` (rev/s), ``delta_r``, ``delta_s`` (rad) logged at ``t``;
    the command logged at t[k] applies from t[k] to t[k + 1] (and the last one after t[-1]).
    ``x0`` is the 15-element state at t[0] (default: at rest, actuators at rest). ``t_out``
    (default ``t``) is increasing from t[0] on, and may run past t[-1]. Returns ``t`` (=
    ``t_out``), the state columns, ``<input>_actual`` (the physical actuation: lag state plus
    zero offset) and ``state`` (the 15-element states), one row per output time. Raises
    ValueError for bad arguments, FloatingPointError if the state stops being finite."""
    model = model if model is not None else Remus100(hidden)
    t = np.asarray(t, dtype=float)
    cmd = np.asarray(commands, dtype=float)
    _check_log(t, cmd)
    t_out = t if t_out is None else np.asarray(t_out, dtype=float)
    if t_out.ndim != 1 or np.any(np.diff(t_out) <= 0) or t_out[0] < t[0]:
        raise ValueError("t_out: must be increasing and start at or after t[0]")
    if not step > 0:
        raise ValueError(f"step: {step} s is not positive")
    s = [0.0] * 15 if x0 is None else [float(x) for x in x0]
    if len(s) != 15:
        raise ValueError(f"x0: {len(s)} values, expected 15")
    t_end = float(t_out[-1])
    # Breakpoints: output times, and each actuator's switch times t[k] + tau_j.
    switch = [t + tau for tau in model.dead_time_s]
    inner = [sw[(sw > t[0]) & (sw < t_end)] for sw in switch]
    bp = np.unique(np.concatenate([t_out, *inner, t[(t > t[0]) & (t < t_end)]]))
    bp = bp[bp >= t[0]]
    if bp[0] > t[0]:
        bp = np.concatenate([[t[0]], bp])
    # The servo reference of each interval [bp[i], bp[i + 1]).
    idx = [np.clip(np.searchsorted(sw, bp[:-1], side="right") - 1, 0, len(t) - 1) for sw in switch]
    refs = [
        model.applied_command((cmd[idx[0][i], 0], cmd[idx[1][i], 1], cmd[idx[2][i], 2]))
        for i in range(len(bp) - 1)
    ]
    out_at = set(np.searchsorted(bp, t_out).tolist())
    states = []
    f = model.rhs
    if 0 in out_at:
        states.append(list(s))
    for i in range(len(bp) - 1):
        span = bp[i + 1] - bp[i]
        n_sub = max(1, math.ceil(span / step - 1e-9))
        hh = float(span / n_sub)
        c = refs[i]
        for _ in range(n_sub):
            s = rk4_step(f, s, c, hh)
        if not all(math.isfinite(x) for x in s):
            raise FloatingPointError(f"the simulation diverged at t = {bp[i + 1]} s")
        if i + 1 in out_at:
            states.append(list(s))
    arr = np.array(states)
    res: Dict[str, np.ndarray] = {"t": t_out.copy()}
    for j, name in enumerate(STATES):
        res[name] = arr[:, j]
    for j, name in enumerate(INPUTS):
        res[name + "_actual"] = arr[:, 12 + j] + model.offset[j]
    res["state"] = arr
    return res


def steady_state(
    command: Sequence[float],
    *,
    model: Optional[Remus100] = None,
    hidden: Optional[Hidden] = None,
    secs: float = 60.0,
    step: float = 0.05,
) -> np.ndarray:
    """The state after holding one command (n rev/s, delta_r, delta_s rad) for ``secs`` from
    rest, with x and y reset to 0 (a vehicle cruising before a log starts)."""
    model = model if model is not None else Remus100(hidden)
    res = simulate([0.0], np.array([command], dtype=float), model=model, step=step, t_out=[0.0, secs])
    s = res["state"][-1].copy()
    s[0] = s[1] = 0.0
    return s


# ---------------------------------------------------------------------------------------------
def sample_times(
    rng: np.random.Generator, secs: float, rate_hz: float = 2.0, jitter: float = 0.3
) -> np.ndarray:
    """Sample times from 0 to at most ``secs``: nominal interval 1/rate_hz, each interval
    multiplied by 1 + U(-jitter, jitter)."""
    if not (rate_hz > 0 and 0 <= jitter < 1 and secs > 0):
        raise ValueError("sample_times: rate_hz > 0, 0 <= jitter < 1, secs > 0")
    dt = 1.0 / rate_hz
    n = int(secs * rate_hz * 1.5) + 2
    t = np.concatenate([[0.0], np.cumsum(dt * (1.0 + rng.uniform(-jitter, jitter, n)))])
    return t[t <= secs + 1e-9]


def manoeuvre(
    rng: np.random.Generator,
    t: np.ndarray,
    *,
    straight_secs: float = 10.0,
    rpm: Tuple[float, float] = (1100.0, 1500.0),
    rudder_deg: Tuple[float, float] = (4.0, 12.0),
    stern_deg: Tuple[float, float] = (0.5, 3.0),
) -> np.ndarray:
    """Logged commands (len(t), 3) at the sample times, as in issue 14: rudder steps of
    ``rudder_deg`` (4-12 deg) held 15-30 s, stern-plane steps of ``stern_deg`` (0.5-3 deg)
    held 15-30 s, the propeller at ``rpm`` (1100-1500 rpm, uniform) held 20-60 s, after
    ``straight_secs`` with the fins at zero. Fin signs alternate mostly (80 %), so the vehicle
    turns both ways and its depth stays bounded. The ranges change the values only, not the
    random draws (same seed: same step times)."""
    secs = float(t[-1])
    for name, (lo, hi) in (("rpm", rpm), ("rudder_deg", rudder_deg), ("stern_deg", stern_deg)):
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise ValueError(f"{name}: ({lo}, {hi}) is not a range LO <= HI")

    def steps(lo, hi, hold_lo, hold_hi, signed, start):
        times, values, tt, sign = [], [], start, 1.0 if rng.uniform() < 0.5 else -1.0
        while tt <= secs:
            times.append(tt)
            mag = rng.uniform(lo, hi)
            values.append(sign * mag if signed else mag)
            if rng.uniform() < 0.8:
                sign = -sign
            tt += rng.uniform(hold_lo, hold_hi)
        return np.array(times), np.array(values)

    out = np.zeros((len(t), 3))
    for j, (lo, hi, h0, h1, signed, start, scale) in enumerate(
        [
            (*rpm, 20.0, 60.0, False, 0.0, 1.0 / 60.0),
            (*rudder_deg, 15.0, 30.0, True, straight_secs, math.pi / 180.0),
            (*stern_deg, 15.0, 30.0, True, straight_secs + rng.uniform(0.0, 10.0), math.pi / 180.0),
        ]
    ):
        times, values = steps(lo, hi, h0, h1, signed, start)
        if len(times) == 0:  # the record ends before the first step
            continue
        # The value scheduled at the latest step time <= t[k] is logged at sample k (so
        # commands change exactly at sample times); before the first step: 0 (fins).
        k = np.searchsorted(times, t, side="right") - 1
        col = np.where(k >= 0, values[np.clip(k, 0, None)], 0.0 if signed else values[0])
        out[:, j] = col * scale
    return out


def record(
    seed: int,
    secs: float = 240.0,
    *,
    hidden: Optional[Hidden] = None,
    rate_hz: float = 2.0,
    jitter: float = 0.3,
    noise: Optional[Mapping[str, float]] = None,
    step: float = 0.01,
    warmup_secs: float = 60.0,
    wrap_heading: bool = True,
    truth: bool = False,
    rpm: Tuple[float, float] = (1100.0, 1500.0),
    rudder_deg: Tuple[float, float] = (4.0, 12.0),
    stern_deg: Tuple[float, float] = (0.5, 3.0),
    reverse_flow: str = "fossen",
    w_minus_b_on: str = "buoyancy",
):
    """A logged REMUS 100 record as a pandas DataFrame with the columns of FORMATS.md
    (:data:`COLUMNS`): jittered sample times, the seeded manoeuvre of :func:`manoeuvre`, states
    with the hidden effects and measurement noise (``noise``: standard deviations by column,
    default :data:`NOISE`; ``{}`` for none), the logged commands. The vehicle cruises at the
    first commands for ``warmup_secs`` before the log starts. With ``truth=True`` the noise-free
    states, the actuation ``<input>_actual`` and r without the gyro bias come along as
    ``true_<column>`` columns. ``rpm``, ``rudder_deg``, ``stern_deg`` set the manoeuvre's
    ranges; ``reverse_flow`` and ``w_minus_b_on`` the conventions of :class:`Remus100`."""
    import pandas as pd

    hidden = hidden if hidden is not None else Hidden()
    model = Remus100(hidden, reverse_flow=reverse_flow, w_minus_b_on=w_minus_b_on)
    ss = np.random.SeedSequence(seed)
    r_time, r_man, r_noise = (np.random.default_rng(s) for s in ss.spawn(3))
    t = sample_times(r_time, secs, rate_hz, jitter)
    cmd = manoeuvre(r_man, t, rpm=rpm, rudder_deg=rudder_deg, stern_deg=stern_deg)
    x0 = steady_state(cmd[0], model=model, secs=warmup_secs) if warmup_secs > 0 else None
    sim = simulate(t, cmd, model=model, x0=x0, step=step)
    noise = NOISE if noise is None else dict(noise)
    for k in noise:
        if k not in STATES:
            raise ValueError(f"noise: no state column `{k}`")
    cols: Dict[str, np.ndarray] = {"t": t}
    for name in STATES:
        y = sim[name].copy()
        if name == "r":
            y = y + hidden.gyro_bias_radps
        # Noise for every column in a fixed order, so that hidden effects do not change it.
        e = r_noise.normal(0.0, 1.0, len(t))
        y = y + noise.get(name, 0.0) * e
        if name == "psi" and wrap_heading:
            y = -((-y + math.pi) % (2.0 * math.pi) - math.pi)  # (-pi, pi]
        cols[name] = y
    for j, name in enumerate(INPUTS):
        cols[name] = cmd[:, j]
    df = pd.DataFrame(cols, columns=list(COLUMNS))
    if truth:
        for name in STATES:
            df["true_" + name] = sim[name]
        for name in INPUTS:
            df["true_" + name + "_actual"] = sim[name + "_actual"]
    return df


# ---------------------------------------------------------------------------------------------
def _per_input(text: str, flag: str, units: Mapping[str, float]) -> Dict[str, float]:
    out: Dict[str, float] = {}
    for item in text.split(","):
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or name not in INPUTS:
            raise argparse.ArgumentTypeError(
                f"{flag}: `{item}` is not INPUT=VALUE with INPUT one of {', '.join(INPUTS)}"
            )
        try:
            out[name] = float(value) * units.get(name, 1.0)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag}: `{value}` in `{item}` is not a number") from None
    return out


def _range(text: str, flag: str) -> Tuple[float, float]:
    parts = text.split(",")
    try:
        lo, hi = (float(x) for x in parts)
    except ValueError:
        raise ValueError(f"{flag}: `{text}` is not two numbers LO,HI") from None
    if not lo <= hi:
        raise ValueError(f"{flag}: `{text}` has LO > HI")
    return lo, hi


ANGLE_UNITS = {"n": 1.0 / 60.0, "delta_r": math.pi / 180.0, "delta_s": math.pi / 180.0}


def main(argv: Optional[Sequence[str]] = None) -> int:
    """The CLI: writes one record as CSV (exit 2 for bad arguments, 1 for I/O errors)."""
    p = argparse.ArgumentParser(
        prog="remus_truth.py",
        description="REMUS 100 truth records (Fossen's equations, independent of auv-core) as "
        "FORMATS.md CSV. Per-actuator options take INPUT=VALUE[,INPUT=VALUE]: n in rpm, fins in deg.",
    )
    p.add_argument("--seed", type=int, required=True, help="seed of the timing, manoeuvre and noise")
    p.add_argument("--secs", type=float, default=240.0, help="record length, s (default 240)")
    p.add_argument("--rate", type=float, default=2.0, help="mean sample rate, Hz (default 2)")
    p.add_argument("--jitter", type=float, default=0.3, help="sample interval jitter fraction (default 0.3)")
    p.add_argument("--step", type=float, default=0.01, help="RK4 step, s (default 0.01)")
    p.add_argument("--warmup", type=float, default=60.0, help="cruise before the log starts, s (default 60)")
    p.add_argument("--no-noise", action="store_true", help="noise-free states")
    p.add_argument("--truth", action="store_true", help="also write the noise-free true_* columns")
    p.add_argument("--current", metavar="SPEED,TOWARDS_DEG", help="current, m/s and deg (towards, from north)")
    p.add_argument("--current-down", type=float, default=0.0, metavar="MPS", help="current down, m/s")
    p.add_argument("--w-minus-b", type=float, default=0.0, metavar="N", help="net weight W - B, N")
    p.add_argument("--cb-x", type=float, default=0.0, metavar="M", help="CB x offset, m")
    p.add_argument("--bg", type=float, default=R_G[2], metavar="M", help="CG z = BG, m (default 0.02)")
    p.add_argument("--damping-follows-bg", action="store_true", help="roll/pitch damping from the new BG")
    p.add_argument("--offset", default="", metavar="IN=V", help="actuator zero offset (rpm / deg)")
    p.add_argument("--dead-time", default="", metavar="IN=S", help="actuator dead time, s")
    p.add_argument("--limit", default="", metavar="IN=V", help="actuator stop (rpm / deg)")
    p.add_argument("--asymmetry", default="", metavar="IN=K", help="negative-side gain ratio")
    p.add_argument("--lag", default="", metavar="IN=S", help="actuator time constant, s")
    p.add_argument("--gyro-bias", type=float, default=0.0, metavar="DEGPS", help="yaw-rate gyro bias, deg/s")
    p.add_argument("--munk", type=float, default=0.0, metavar="F", help="fraction of the dropped Munk terms")
    p.add_argument("--advance-speed", choices=("ground_speed", "water_speed"), default="ground_speed")
    p.add_argument("--rpm", default="1100,1500", metavar="LO,HI", help="propeller command range, rpm")
    p.add_argument("--rudder", default="4,12", metavar="LO,HI", help="rudder step magnitudes, deg")
    p.add_argument("--stern", default="0.5,3", metavar="LO,HI", help="stern-plane step magnitudes, deg")
    p.add_argument("--reverse-flow", choices=("fossen", "symmetric"), default="fossen",
                   help="angle of attack for u_r < 0: Fossen's atan2 or auv's atan(w_r/|u_r|)")
    p.add_argument("--w-minus-b-on", choices=("buoyancy", "weight"), default="buoyancy",
                   help="W - B by changing B (default) or W (as the vehicle file's weight_n)")
    p.add_argument("-o", "--output", required=True, help="CSV file to write ('-' for stdout)")
    a = p.parse_args(argv)
    try:
        cur = (0.0, 0.0)
        if a.current:
            parts = a.current.split(",")
            if len(parts) != 2:
                raise ValueError(f"--current: `{a.current}` is not SPEED,TOWARDS_DEG")
            try:
                cur = (float(parts[0]), math.radians(float(parts[1])))
            except ValueError:
                raise ValueError(f"--current: `{a.current}` is not two numbers SPEED,TOWARDS_DEG") from None
        per = {}
        for flag, text, units in (
            ("--offset", a.offset, ANGLE_UNITS),
            ("--dead-time", a.dead_time, {}),
            ("--limit", a.limit, ANGLE_UNITS),
            ("--asymmetry", a.asymmetry, {}),
            ("--lag", a.lag, {}),
        ):
            per[flag] = _per_input(text, flag, units) if text else {}
        hidden = Hidden(
            current_mps=cur[0],
            current_towards_rad=cur[1],
            current_down_mps=a.current_down,
            w_minus_b_n=a.w_minus_b,
            cb_x_m=a.cb_x,
            r_g_z_m=a.bg,
            damping_follows_bg=a.damping_follows_bg,
            offset=per["--offset"],
            dead_time_s=per["--dead-time"],
            limit=per["--limit"],
            asymmetry=per["--asymmetry"],
            lag_s=per["--lag"],
            gyro_bias_radps=math.radians(a.gyro_bias),
            munk=a.munk,
            advance_speed=a.advance_speed,
        )
        if not (a.secs > 0 and a.step > 0 and a.warmup >= 0 and a.rate > 0 and 0 <= a.jitter < 1):
            raise ValueError("--secs, --step, --rate must be positive, --warmup >= 0, 0 <= --jitter < 1")
        df = record(
            a.seed,
            a.secs,
            hidden=hidden,
            rate_hz=a.rate,
            jitter=a.jitter,
            noise={} if a.no_noise else None,
            step=a.step,
            warmup_secs=a.warmup,
            truth=a.truth,
            rpm=_range(a.rpm, "--rpm"),
            rudder_deg=_range(a.rudder, "--rudder"),
            stern_deg=_range(a.stern, "--stern"),
            reverse_flow=a.reverse_flow,
            w_minus_b_on=a.w_minus_b_on,
        )
    except (ValueError, argparse.ArgumentTypeError) as e:
        p.error(str(e))  # exit 2
    except FloatingPointError as e:
        print(f"remus_truth.py: error: {e}", file=sys.stderr)
        return 1
    text = df.to_csv(index=False, float_format="%.17g")
    if a.output == "-":
        sys.stdout.write(text)
        return 0
    # Write beside the target and rename, so that a failure leaves nothing half-written.
    target = os.path.abspath(a.output)
    try:
        fd, tmp = tempfile.mkstemp(prefix=".remus_truth.", suffix=".csv", dir=os.path.dirname(target))
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                fh.write(text)
            os.replace(tmp, target)
        except BaseException:
            os.unlink(tmp)
            raise
    except OSError as e:
        print(f"remus_truth.py: error: cannot write {a.output}: {e.strerror or e}", file=sys.stderr)
        return 1
    secs = df["t"].iloc[-1]
    print(f"remus_truth.py: wrote {len(df)} samples over {secs:.1f} s to {a.output}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
