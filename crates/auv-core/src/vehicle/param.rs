//! The vehicle right-hand side with a chosen subset of its parameters as [`Real`] values,
//! so that identification gets `d f / d theta` exactly (with [`crate::Dual`]).
//!
//! [`ParamVehicle::f_with`] evaluates the same equations as [`Dynamics::f`] on [`Vehicle`]
//! without restating them:
//!
//! - **Current** (`current.speed_mps`, `current.direction_rad`, `current.down_mps`, or
//!   the components `current.north_mps`, `current.east_mps`). In
//!   [`Vehicle::body_rates`] every force depends on the velocity only through the relative
//!   velocity `nu_r = nu - [R^T v_c; 0]`, except the advance speed of a thruster using the
//!   speed over ground. So `f` is the still-water model evaluated at `nu_r`, plus the
//!   current's own terms: `p' += v_c` (as `R nu = R nu_r + v_c`), `nu' += [(R^T v_c) x w; 0]`,
//!   and `M^-1 (tau(|nu|) - tau(|nu_r|))` for ground-speed thrusters (their force at the true
//!   speed over ground minus the force the still-water model gave them). This is exact: no
//!   linearisation in `v_c`.
//! - **Every other parameter enters the generalized force linearly**: a damping coefficient
//!   multiplies a fixed function of `nu_r` (`D_ij nu_r_j s(U_r)`, `D_q,i |nu_r_i| nu_r_i`,
//!   `cd_2d` times the strip integral), `W` and `B` enter `g(eta)` linearly, and a thruster's
//!   `T_nn` or a fin's `CL_delta`/`CD_delta2` multiplies the rest of its force. The model
//!   force at value `p` is therefore the nominal force plus `(p - p_0) dF/dp`, with `dF/dp`
//!   the force of the same element with unit coefficient (computed by the element's own
//!   code on a copy whose coefficient is one and whose other coefficients are zero), and
//!   `nu' += M^-1 (p - p_0) dF/dp`. This is exact for every `p`, not only near `p_0`.
//!
//! - **Restoring terms** (`W_minus_B_n`, `x_b_m`, `BG_m`) enter `g(eta)` linearly too, through
//!   the net weight `W - B` and the arm `W r_g - B r_b`.
//! - **The metacentric height** `BG_m` moves the centre of gravity, so it also changes the
//!   rigid-body mass matrix by `dM = M_RB(r_g + dz e_z) - M_RB(r_g)` (the coupling `m z_g`
//!   and the parallel-axis inertia). With the still-water acceleration `a_0 = M^-1 F_0`, the
//!   model `(M + dM) nu' = F_0 + dF - C_dM(nu_r) nu_r` is solved as
//!   `nu' = a_0 + (M + dM)^-1 (dF - C_dM(nu_r) nu_r - dM a_0)` by Gaussian elimination in
//!   [`Real`] arithmetic (a mass matrix is positive definite: no pivoting needed). At the
//!   file's value every correction is an exact zero.
//! - **The Munk moments** (`added_mass.munk_fraction`, `f`): the entries of `C_A(nu_r)` that
//!   a file may drop (`drop_munk_moments`) give the force `-f C_A,Munk(nu_r) nu_r`, linear in
//!   `f` (0 at a file that drops them, 1 at one that keeps them).
//! - **An actuator's time constant** (`fins.<i>.time_constant_s`, `thrusters.<i>.time_constant_s`)
//!   replaces the actuator state's rate `(clamp(c) - a) / T`; it is not a force.
//!
//! Linear damping is addressed by its SNAME derivative whatever the file gives (`damping.
//! linear.N_r = -D_66` also for a vehicle whose file uses `time_constants`), quadratic
//! damping as `damping.quadratic.Y_vv = -D_q,22`.

use nalgebra::SVector;

use super::{Current, Vehicle, idx};
use crate::actuators::{Actuator, AdvanceSpeed, MAX_ACTUATORS, Speeds};
use crate::kinematics::{EulerTrig, cross, mat3_tr_mul_vec};
use crate::real::Real;
use crate::restoring::{Restoring, RestoringTerms};
use crate::rigid_body::coriolis_from_momenta;
use crate::system::Dynamics;

/// A vehicle parameter that [`ParamVehicle::f_with`] can take as a [`Real`] value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VehicleParam {
    /// Linear damping derivative `-D_l[i][j]` (SNAME sign, e.g. `N_r = -D_66`; N s/m, N s,
    /// N m s), scaled by the decay `exp(-k U_r)` when row `i` decays.
    Linear(usize, usize),
    /// Quadratic damping derivative `-D_q[i]` (SNAME `X_uu` meaning `X_{|u|u}`, N s^2/m^2 or
    /// N m s^2).
    Quadratic(usize),
    /// 2-D cross-flow drag coefficient `cd_2d`, -.
    CrossflowCd,
    /// Horizontal current speed, m/s.
    CurrentSpeed,
    /// Direction the current flows towards, rad from north (`beta_c`).
    CurrentDirection,
    /// Vertical current, m/s (positive down).
    CurrentDown,
    /// North component of the current, m/s (replaces `speed cos(beta_c)`; well conditioned
    /// at zero current, where the direction is not identifiable).
    CurrentNorth,
    /// East component of the current, m/s (replaces `speed sin(beta_c)`).
    CurrentEast,
    /// Weight `W`, N (the mass in `M` is not changed).
    Weight,
    /// Buoyancy `B`, N.
    Buoyancy,
    /// Net weight `W - B`, N, changed through the buoyancy (acting at the centre of
    /// buoyancy; `W` and the mass in `M` stay).
    NetWeight,
    /// Longitudinal position `x_b` of the centre of buoyancy, m (a pitch moment `B x_b`).
    CbX,
    /// Metacentric height `BG = z_g - z_b`, m, changed through the centre of gravity's
    /// height `z_g` (the centre of buoyancy stays): in the restoring moment `W r_g`, and in
    /// the rigid-body mass matrix `M_RB(r_g)` with its Coriolis-centripetal terms (the
    /// mass and the inertia about the CG stay).
    Bg,
    /// First-order time constant of the actuator at that index, s (its limits and rate
    /// limit stay).
    TimeConstant(usize),
    /// `T_nn` of the thruster at actuator index `index` for `n > 0` (`reverse = false`) or
    /// `n <= 0`, N/(rev/s)^2.
    ThrusterTnn {
        /// Actuator (input) index.
        index: usize,
        /// The reverse coefficient.
        reverse: bool,
    },
    /// Lift slope `CL_delta` of the fin at actuator index, 1/rad.
    FinCl(usize),
    /// Drag coefficient `CD_delta2` of the fin at actuator index, 1/rad^2.
    FinCd(usize),
    /// The fraction of the Munk entries of `C_A(nu_r)` (the Munk moments and their skew
    /// partners, [`crate::hydro::MUNK_ENTRIES`]) that act, -: 0 for a file that drops them,
    /// 1 for one that keeps them. Their force `-f C_A,Munk(nu_r) nu_r` is linear in `f`.
    MunkFraction,
}

/// SNAME names of the linear damping derivatives with their matrix entries.
pub const LINEAR_NAMES: [(&str, usize, usize); 10] = [
    ("X_u", 0, 0),
    ("Y_v", 1, 1),
    ("Z_w", 2, 2),
    ("K_p", 3, 3),
    ("M_q", 4, 4),
    ("N_r", 5, 5),
    ("Y_r", 1, 5),
    ("N_v", 5, 1),
    ("Z_q", 2, 4),
    ("M_w", 4, 2),
];

/// SNAME names of the quadratic damping derivatives in DOF order.
pub const QUADRATIC_NAMES: [&str; 6] = ["X_uu", "Y_vv", "Z_ww", "K_pp", "M_qq", "N_rr"];

/// A [`Vehicle`] whose right-hand side can be evaluated with parameters replaced by [`Real`]
/// values ([`ParamVehicle::f_with`]). Holds the vehicle and a still-water copy.
#[derive(Debug, Clone)]
pub struct ParamVehicle {
    vehicle: Vehicle,
    still: Vehicle,
}

impl ParamVehicle {
    /// Wraps `vehicle` (its current is the nominal current).
    pub fn new(vehicle: Vehicle) -> Self {
        let still = vehicle.clone().with_current(Current::NONE);
        Self { vehicle, still }
    }

    /// The wrapped vehicle (nominal parameters).
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// The vehicle's value of `p` (SI, SNAME sign), or `None` when the vehicle has no such
    /// element (index out of range, a fin addressed as a thruster, no cross-flow term).
    pub fn nominal(&self, p: VehicleParam) -> Option<f64> {
        nominal_of(&self.vehicle, p)
    }

    /// `x' = f(x, u)` of [`Dynamics::f`] with parameter `params[k]` at `values[k]` (the
    /// others at the vehicle's values; list each parameter at most once).
    /// Parameters the vehicle lacks ([`ParamVehicle::nominal`] is `None`) are ignored.
    pub fn f_with<T: Real>(
        &self,
        x: &SVector<T, 20>,
        u: &SVector<T, 8>,
        params: &[VehicleParam],
        values: &[T],
    ) -> SVector<T, 20> {
        let v = &self.vehicle;
        let c = v.current();
        let (mut sp, mut dir, mut down) = (
            T::from_f64(c.speed_mps),
            T::from_f64(c.direction_rad),
            T::from_f64(c.down_mps),
        );
        let (mut north, mut east) = (None, None);
        for (p, val) in params.iter().zip(values) {
            match p {
                VehicleParam::CurrentSpeed => sp = *val,
                VehicleParam::CurrentDirection => dir = *val,
                VehicleParam::CurrentDown => down = *val,
                VehicleParam::CurrentNorth => north = Some(*val),
                VehicleParam::CurrentEast => east = Some(*val),
                _ => {}
            }
        }
        let tr = EulerTrig::new(x[idx::PHI], x[idx::THETA], x[idx::PSI]);
        let r = tr.ned_from_body();
        let vc_n = [
            north.unwrap_or_else(|| sp * dir.cos()),
            east.unwrap_or_else(|| sp * dir.sin()),
            down,
        ];
        let vc = mat3_tr_mul_vec(&r, &vc_n);
        let nu: [T; 6] = core::array::from_fn(|i| x[idx::U + i]);
        let mut nu_r = nu;
        for i in 0..3 {
            nu_r[i] -= vc[i];
        }
        let mut xr = *x;
        for i in 0..3 {
            xr[idx::U + i] = nu_r[i];
        }
        // The still-water model at the relative velocity.
        let mut dx = self.still.f(&xr, u);
        let a0: [T; 6] = core::array::from_fn(|i| dx[idx::U + i]);
        let mut dz_g = None;
        for i in 0..3 {
            dx[i] += vc_n[i];
        }
        let nu_c_dot = cross(&vc, &[nu[3], nu[4], nu[5]]);
        for i in 0..3 {
            dx[idx::U + i] += nu_c_dot[i];
        }

        // Generalized-force corrections, summed then mapped by M^-1.
        let mut df = [T::zero(); 6];
        let a: [T; MAX_ACTUATORS] = core::array::from_fn(|i| x[idx::ACT + i]);
        let ur2 = nu_r[0] * nu_r[0] + nu_r[1] * nu_r[1] + nu_r[2] * nu_r[2];
        let ur = ur2.sqrt();
        let s_r = Speeds { ur2, ur, ug: ur };
        if v.needs_ug {
            let ug = (nu[0] * nu[0] + nu[1] * nu[1] + nu[2] * nu[2]).sqrt();
            let s_g = Speeds { ur2, ur, ug };
            for (i, act) in v.actuators().iter().enumerate() {
                if let Actuator::Thruster(t) = act
                    && t.advance_speed == AdvanceSpeed::GroundSpeed
                {
                    let fg = act.force_at(a[i], &nu_r, &s_g, v.rho());
                    let fr = act.force_at(a[i], &nu_r, &s_r, v.rho());
                    for k in 0..6 {
                        df[k] += fg[k] - fr[k];
                    }
                }
            }
        }
        let d = v.damping();
        let down_b = [r[2][0], r[2][1], r[2][2]];
        for (p, val) in params.iter().zip(values) {
            let Some(p0) = self.nominal(*p) else {
                continue;
            };
            let dp = *val - p0;
            let unit: [T; 6] = match *p {
                VehicleParam::Linear(i, j) => {
                    let mut e = [T::zero(); 6];
                    e[i] = if d.decay_rate_spm() != 0.0 && d.decay_dofs()[i] {
                        nu_r[j] * (ur * (-d.decay_rate_spm())).exp()
                    } else {
                        nu_r[j]
                    };
                    e
                }
                VehicleParam::Quadratic(i) => {
                    let mut e = [T::zero(); 6];
                    e[i] = nu_r[i].sq_signed();
                    e
                }
                VehicleParam::CrossflowCd => match d.crossflow() {
                    Some(cf) => {
                        let mut one = *cf;
                        one.cd_2d = 1.0;
                        one.force(&nu_r, v.rho())
                    }
                    None => continue,
                },
                VehicleParam::NetWeight | VehicleParam::CbX | VehicleParam::Bg => {
                    let rs = v.restoring();
                    // d(W - B) and d(W r_g - B r_b) per unit change of the parameter.
                    let unit = match *p {
                        VehicleParam::NetWeight => RestoringTerms::from_parts(1.0, rs.r_b),
                        VehicleParam::CbX => {
                            RestoringTerms::from_parts(0.0, [-rs.buoyancy_n, 0.0, 0.0])
                        }
                        _ => {
                            dz_g = Some(dp);
                            RestoringTerms::from_parts(0.0, [0.0, 0.0, rs.weight_n])
                        }
                    };
                    unit.g(&down_b).map(|g| -g)
                }
                VehicleParam::TimeConstant(i) => {
                    if let Some(act) = v.actuators().get(i) {
                        dx[idx::ACT + i] = act.state_rate_with(a[i], u[i], *val);
                    }
                    continue;
                }
                VehicleParam::Weight | VehicleParam::Buoyancy => {
                    let rs = v.restoring();
                    let w = matches!(p, VehicleParam::Weight);
                    let one = Restoring {
                        weight_n: if w { 1.0 } else { 0.0 },
                        buoyancy_n: if w { 0.0 } else { 1.0 },
                        r_g: rs.r_g,
                        r_b: rs.r_b,
                    };
                    // The force is -g.
                    one.g(&down_b).map(|g| -g)
                }
                VehicleParam::ThrusterTnn { index, reverse } => {
                    let Actuator::Thruster(t) = v.actuators()[index] else {
                        continue;
                    };
                    let mut one = t;
                    one.t_nn_forward = if reverse { 0.0 } else { 1.0 };
                    one.t_nn_reverse = if reverse { 1.0 } else { 0.0 };
                    one.t_nu_forward = 0.0;
                    one.t_nu_reverse = 0.0;
                    one.q_nn_forward = 0.0;
                    one.q_nn_reverse = 0.0;
                    one.q_nu_forward = 0.0;
                    one.q_nu_reverse = 0.0;
                    Actuator::Thruster(one).force_at(a[index], &nu_r, &s_r, v.rho())
                }
                VehicleParam::FinCl(i) | VehicleParam::FinCd(i) => {
                    let Actuator::Fin(f) = v.actuators()[i] else {
                        continue;
                    };
                    let lift = matches!(p, VehicleParam::FinCl(_));
                    let mut one = f;
                    one.cl_delta = if lift { 1.0 } else { 0.0 };
                    one.cd_delta2 = if lift { 0.0 } else { 1.0 };
                    Actuator::Fin(one).force_at(a[i], &nu_r, &s_r, v.rho())
                }
                VehicleParam::MunkFraction => {
                    crate::hydro::munk_terms(v.added_mass_matrix(), &nu_r).map(|m| -m)
                }
                VehicleParam::CurrentSpeed
                | VehicleParam::CurrentDirection
                | VehicleParam::CurrentDown
                | VehicleParam::CurrentNorth
                | VehicleParam::CurrentEast => continue,
            };
            for k in 0..6 {
                df[k] += unit[k] * dp;
            }
        }
        let corr = match dz_g {
            Some(dz) => moved_cg_correction(v, dz, &nu_r, &a0, &df),
            None => {
                let m_inv = v.mass_matrix_inverse();
                core::array::from_fn(|i| {
                    let mut acc = T::zero();
                    for j in 0..6 {
                        acc += df[j] * m_inv[i][j];
                    }
                    acc
                })
            }
        };
        for i in 0..6 {
            dx[idx::U + i] += corr[i];
        }
        dx
    }
}

/// `nu' - a_0` with the centre of gravity `dz` lower (see the module documentation):
/// `(M + dM)^-1 (df - C_dM(nu_r) nu_r - dM a_0)`.
fn moved_cg_correction<T: Real>(
    v: &Vehicle,
    dz: T,
    nu_r: &[T; 6],
    a0: &[T; 6],
    df: &[T; 6],
) -> [T; 6] {
    let m_rb = v.rigid_body_mass_matrix();
    let m = m_rb[0][0];
    let r0 = v.restoring().r_g;
    let r1 = [
        T::from_f64(r0[0]),
        T::from_f64(r0[1]),
        T::from_f64(r0[2]) + dz,
    ];
    // dM = m [[0, -S(dz e_z)], [S(dz e_z), -(S(r1)^2 - S(r0)^2)]], S(a)^2 = a a^T - |a|^2 I.
    let n0 = r0[0] * r0[0] + r0[1] * r0[1] + r0[2] * r0[2];
    let n1 = r1[0] * r1[0] + r1[1] * r1[1] + r1[2] * r1[2];
    let mut dm = [[T::zero(); 6]; 6];
    let mdz = dz * m;
    dm[0][4] = mdz;
    dm[1][3] = -mdz;
    dm[3][1] = -mdz;
    dm[4][0] = mdz;
    for i in 0..3 {
        for j in 0..3 {
            let mut d = r1[i] * r1[j] - T::from_f64(r0[i] * r0[j]);
            if i == j {
                d -= n1 - T::from_f64(n0);
            }
            dm[3 + i][3 + j] = -(d * m);
        }
    }
    let mul = |a: &[T; 6]| -> [T; 6] {
        core::array::from_fn(|i| {
            let mut acc = T::zero();
            for j in 0..6 {
                acc += dm[i][j] * a[j];
            }
            acc
        })
    };
    let p = mul(nu_r);
    let c = coriolis_from_momenta(&[p[0], p[1], p[2]], &[p[3], p[4], p[5]], nu_r);
    let da = mul(a0);
    let mut b: [T; 6] = core::array::from_fn(|i| df[i] - c[i] - da[i]);
    let mm = v.mass_matrix();
    let mut a: [[T; 6]; 6] =
        core::array::from_fn(|i| core::array::from_fn(|j| dm[i][j] + T::from_f64(mm[i][j])));
    // Gaussian elimination without pivoting (positive definite), then back substitution.
    for k in 0..6 {
        for i in k + 1..6 {
            let f = a[i][k] / a[k][k];
            for j in k..6 {
                let akj = a[k][j];
                a[i][j] -= f * akj;
            }
            let bk = b[k];
            b[i] -= f * bk;
        }
    }
    let mut x = [T::zero(); 6];
    for i in (0..6).rev() {
        let mut acc = b[i];
        for j in i + 1..6 {
            acc -= a[i][j] * x[j];
        }
        x[i] = acc / a[i][i];
    }
    x
}

fn nominal_of(v: &Vehicle, p: VehicleParam) -> Option<f64> {
    let d = v.damping();
    let act = |i: usize| v.actuators().get(i);
    match p {
        VehicleParam::Linear(i, j) if i < 6 && j < 6 => Some(-d.linear()[i][j]),
        VehicleParam::Quadratic(i) if i < 6 => Some(-d.quadratic()[i]),
        VehicleParam::CrossflowCd => d.crossflow().map(|c| c.cd_2d),
        VehicleParam::CurrentSpeed => Some(v.current().speed_mps),
        VehicleParam::CurrentDirection => Some(v.current().direction_rad),
        VehicleParam::CurrentDown => Some(v.current().down_mps),
        VehicleParam::CurrentNorth => Some(v.current().ned()[0]),
        VehicleParam::CurrentEast => Some(v.current().ned()[1]),
        VehicleParam::Weight => Some(v.restoring().weight_n),
        VehicleParam::Buoyancy => Some(v.restoring().buoyancy_n),
        VehicleParam::NetWeight => Some(v.restoring().weight_n - v.restoring().buoyancy_n),
        VehicleParam::CbX => Some(v.restoring().r_b[0]),
        VehicleParam::Bg => Some(v.restoring().r_g[2] - v.restoring().r_b[2]),
        VehicleParam::MunkFraction => Some(if v.drops_munk_moments() { 0.0 } else { 1.0 }),
        VehicleParam::TimeConstant(i) => act(i).map(Actuator::time_constant_s),
        VehicleParam::ThrusterTnn { index, reverse } => match act(index)? {
            Actuator::Thruster(t) => Some(if reverse {
                t.t_nn_reverse
            } else {
                t.t_nn_forward
            }),
            _ => None,
        },
        VehicleParam::FinCl(i) => match act(i)? {
            Actuator::Fin(f) => Some(f.cl_delta),
            _ => None,
        },
        VehicleParam::FinCd(i) => match act(i)? {
            Actuator::Fin(f) => Some(f.cd_delta2),
            _ => None,
        },
        _ => None,
    }
}

#[cfg(feature = "alloc")]
impl VehicleParam {
    /// The parameter at the dotted `path` of the vehicle file schema (`damping.linear.N_r`,
    /// `damping.quadratic.Y_vv`, `damping.crossflow.cd_2d`, `weight_n`, `buoyancy_n`,
    /// `W_minus_B_n`, `x_b_m` (centre of buoyancy), `BG_m` (metacentric height),
    /// `added_mass.munk_fraction` (the share of the Munk moments that acts),
    /// `thrusters.<i|name>.time_constant_s`, `fins.<i|name>.time_constant_s`,
    /// `thrusters.<i|name>.T_nn_forward` / `T_nn_reverse`, `fins.<i|name>.CL_delta` /
    /// `CD_delta2`) or of the current (`current.speed_mps`, `current.direction_rad`,
    /// `current.down_mps`, or the components `current.north_mps`, `current.east_mps`,
    /// which take precedence over speed and direction), checked against `vehicle` (the element must exist).
    pub fn parse(path: &str, vehicle: &Vehicle) -> Result<Self, crate::error::Error> {
        let unknown = || crate::error::Error::UnknownParameter {
            path: alloc::string::ToString::to_string(path),
        };
        let parts: alloc::vec::Vec<&str> = path.split('.').collect();
        // Actuator `which` (index among thrusters or fins, or input name) of kind `thr`.
        let actuator = |which: &str, thr: bool| -> Option<usize> {
            let of_kind: alloc::vec::Vec<usize> = vehicle
                .actuators()
                .iter()
                .enumerate()
                .filter(|(_, a)| matches!(a, Actuator::Thruster(_)) == thr)
                .map(|(i, _)| i)
                .collect();
            match which.parse::<usize>() {
                Ok(k) => of_kind.get(k).copied(),
                Err(_) => vehicle.input_index(which).filter(|i| of_kind.contains(i)),
            }
        };
        let p = match parts.as_slice() {
            ["damping", "linear", n] => LINEAR_NAMES
                .iter()
                .find(|(s, _, _)| s == n)
                .map(|&(_, i, j)| VehicleParam::Linear(i, j)),
            ["damping", "quadratic", n] => QUADRATIC_NAMES
                .iter()
                .position(|s| s == n)
                .map(VehicleParam::Quadratic),
            ["damping", "crossflow", "cd_2d"] => Some(VehicleParam::CrossflowCd),
            ["current", "speed_mps"] => Some(VehicleParam::CurrentSpeed),
            ["current", "direction_rad"] => Some(VehicleParam::CurrentDirection),
            ["current", "down_mps"] => Some(VehicleParam::CurrentDown),
            ["current", "north_mps"] => Some(VehicleParam::CurrentNorth),
            ["current", "east_mps"] => Some(VehicleParam::CurrentEast),
            ["weight_n"] => Some(VehicleParam::Weight),
            ["buoyancy_n"] => Some(VehicleParam::Buoyancy),
            ["W_minus_B_n"] => Some(VehicleParam::NetWeight),
            ["x_b_m"] => Some(VehicleParam::CbX),
            ["BG_m"] => Some(VehicleParam::Bg),
            ["added_mass", "munk_fraction"] => Some(VehicleParam::MunkFraction),
            ["thrusters", w, "time_constant_s"] => {
                actuator(w, true).map(VehicleParam::TimeConstant)
            }
            ["fins", w, "time_constant_s"] => actuator(w, false).map(VehicleParam::TimeConstant),
            ["thrusters", w, f @ ("T_nn_forward" | "T_nn_reverse")] => {
                actuator(w, true).map(|index| VehicleParam::ThrusterTnn {
                    index,
                    reverse: *f == "T_nn_reverse",
                })
            }
            ["fins", w, "CL_delta"] => actuator(w, false).map(VehicleParam::FinCl),
            ["fins", w, "CD_delta2"] => actuator(w, false).map(VehicleParam::FinCd),
            _ => None,
        }
        .ok_or_else(unknown)?;
        nominal_of(vehicle, p).map(|_| p).ok_or_else(unknown)
    }
}
