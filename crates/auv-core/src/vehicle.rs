//! The full 6-DOF vehicle (Fossen 2021, eq. 8.1 with current, ch. 10):
//!
//! ```text
//! eta'  = J(eta) nu
//! M nu_r' + C(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau(a, nu_r),   nu' = nu_r' + nu_c'
//! a'    = clamp((clamp(c) - a) / T_a, rate limits)            (actuator states)
//! ```
//!
//! with `M = M_RB + M_A`, `C = C_RB + C_A` in the Kirchhoff form of `M` (both on `nu_r`, which
//! is exact for a constant irrotational current since the rigid-body equations take the same
//! form in relative velocity), `nu_r = nu - [R^T v_c; 0]` and `nu_c' = [(R^T v_c) x w; 0]` for
//! a constant NED current `v_c`. The state holds the velocity over ground `nu`.
//!
//! Two state layouts (see [`idx`] and [`idx_quat`]):
//! - Euler (`SVector<f64, 20>`): `[x y z phi theta psi | u v w p q r | a_0..a_7]`,
//!   [`Dynamics<20, 8>`] on [`Vehicle`]; fails at `theta = ±90 deg`.
//! - Quaternion (`SVector<f64, 21>`): `[x y z | qw qx qy qz | u v w p q r | a_0..a_7]`,
//!   [`Dynamics<21, 8>`] on [`VehicleQuat`], whose [`System::project`](crate::system::System::project) renormalises `q`.
//!
//! Input `SVector<f64, 8>`: actuator commands in input order (thrusters then fins as in the
//! vehicle file; rev/s for thrusters, rad for fins), or for a wrench-commanded vehicle the
//! body force and moment components it names (`X Y Z K M N`, N and N m; see
//! [`crate::actuators::WrenchAxis`]). Unused slots are ignored, their states stay zero.
//!
//! Building: [`Vehicle::new`] from a [`VehicleParams`] (a vehicle file), or
//! [`Vehicle::from_parts`] from the physical building blocks (no allocation).
//!
//! Fin sign convention (SNAME): positive deflection is a right-hand rotation about the fin's
//! hinge axis. For a stern rudder (hinge +z) a positive `delta_r` turns the bow to port
//! (`r < 0`); for stern planes (hinge +y) a positive `delta_s` pitches the bow down. Fossen's
//! MSS/Python REMUS 100 uses the opposite rudder sign (`delta_r > 0` turns to starboard) and
//! the same stern-plane sign: `delta_r(ours) = -delta_r(Fossen)`, `delta_s(ours) =
//! delta_s(Fossen)`.

#[cfg(feature = "alloc")]
mod build;
pub mod param;
#[cfg(feature = "alloc")]
pub mod params;
#[cfg(feature = "alloc")]
mod paths;
mod quat;

#[cfg(feature = "alloc")]
pub use params::VehicleParams;
pub use quat::VehicleQuat;

use nalgebra::SVector;

use crate::actuators::{Actuator, ActuatorTerms, AdvanceSpeed, MAX_ACTUATORS, Speeds};
use crate::error::Error;
use crate::hydro::{Damping, munk_terms, munk_terms_p1};
use crate::kinematics::{EulerTrig, Mat3, cross, mat3_mul_vec, mat3_tr_mul_vec};
use crate::real::Real;
use crate::restoring::{Restoring, RestoringTerms};
use crate::rigid_body::{Mat6, MatVec6, coriolis_from_momenta, coriolis_matrix};
use crate::system::Dynamics;

/// State and input indices of the Euler-angle model.
pub mod idx {
    /// North position, m.
    pub const X: usize = 0;
    /// East position, m.
    pub const Y: usize = 1;
    /// Down position (depth), m.
    pub const Z: usize = 2;
    /// Roll, rad.
    pub const PHI: usize = 3;
    /// Pitch, rad.
    pub const THETA: usize = 4;
    /// Yaw, rad.
    pub const PSI: usize = 5;
    /// Surge velocity over ground, m/s.
    pub const U: usize = 6;
    /// Sway velocity over ground, m/s.
    pub const V: usize = 7;
    /// Heave velocity over ground, m/s.
    pub const W: usize = 8;
    /// Roll rate, rad/s.
    pub const P: usize = 9;
    /// Pitch rate, rad/s.
    pub const Q: usize = 10;
    /// Yaw rate, rad/s.
    pub const R: usize = 11;
    /// First actuator state (rev/s or rad); actuator `i` is at `ACT + i`.
    pub const ACT: usize = 12;
    /// Number of states.
    pub const NX: usize = 20;
    /// Number of inputs.
    pub const NU: usize = 8;
}

/// State indices of the quaternion model.
pub mod idx_quat {
    /// North position, m.
    pub const X: usize = 0;
    /// East position, m.
    pub const Y: usize = 1;
    /// Down position, m.
    pub const Z: usize = 2;
    /// Quaternion scalar part.
    pub const QW: usize = 3;
    /// Quaternion x.
    pub const QX: usize = 4;
    /// Quaternion y.
    pub const QY: usize = 5;
    /// Quaternion z.
    pub const QZ: usize = 6;
    /// Surge velocity over ground, m/s.
    pub const U: usize = 7;
    /// Sway velocity, m/s.
    pub const V: usize = 8;
    /// Heave velocity, m/s.
    pub const W: usize = 9;
    /// Roll rate, rad/s.
    pub const P: usize = 10;
    /// Pitch rate, rad/s.
    pub const Q: usize = 11;
    /// Yaw rate, rad/s.
    pub const R: usize = 12;
    /// First actuator state.
    pub const ACT: usize = 13;
    /// Number of states.
    pub const NX: usize = 21;
}

/// A constant, irrotational ocean current in NED: horizontal speed `speed_mps` flowing
/// *towards* `direction_rad` (clockwise from north; Fossen's `beta_c`, so that in body axes at
/// zero roll and pitch `u_c = V cos(beta_c - psi)`, `v_c = V sin(beta_c - psi)`), plus a
/// vertical component `down_mps` (positive down).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Current {
    /// Horizontal speed, m/s.
    pub speed_mps: f64,
    /// Direction the water flows towards, rad from north.
    pub direction_rad: f64,
    /// Vertical speed, m/s (positive down).
    pub down_mps: f64,
}

impl Current {
    /// No current.
    pub const NONE: Current = Current {
        speed_mps: 0.0,
        direction_rad: 0.0,
        down_mps: 0.0,
    };

    /// A horizontal current of `speed_mps` towards `direction_rad`.
    pub fn horizontal(speed_mps: f64, direction_rad: f64) -> Self {
        Self {
            speed_mps,
            direction_rad,
            down_mps: 0.0,
        }
    }

    /// The current velocity in NED, m/s.
    pub fn ned(&self) -> [f64; 3] {
        [
            self.speed_mps * libm::cos(self.direction_rad),
            self.speed_mps * libm::sin(self.direction_rad),
            self.down_mps,
        ]
    }
}

/// The constants in which members simulated together in lanes may differ: `C` is `f64` for
/// one member, one value per lane for [`crate::lanes::Lanes`] (see [`Real::Coef`]). Everything
/// else of the vehicle is shared by the lanes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MemberConsts<C> {
    /// The current in NED, m/s ([`Current::ned`]).
    pub current_ned: [C; 3],
    /// The cross-flow drag factors ([`crate::hydro::Crossflow::factors`]).
    pub crossflow: [C; 3],
}

impl<C: Copy> MemberConsts<C> {
    /// Each constant mapped by `f`.
    #[inline(always)]
    pub fn map<D>(self, f: impl Fn(C) -> D) -> MemberConsts<D> {
        MemberConsts {
            current_ned: self.current_ned.map(&f),
            crossflow: self.crossflow.map(&f),
        }
    }
}

/// The physical building blocks of a vehicle, for [`Vehicle::from_parts`].
#[derive(Debug, Clone)]
pub struct VehicleParts<'a> {
    /// Rigid-body mass matrix about the body origin.
    pub m_rb: Mat6<f64>,
    /// Added-mass matrix (positive-definite form).
    pub m_a: Mat6<f64>,
    /// Remove the Munk moments from `C_A`.
    pub drop_munk_moments: bool,
    /// Damping.
    pub damping: Damping,
    /// Weight and buoyancy.
    pub restoring: Restoring,
    /// Water density, kg/m^3.
    pub rho_kgpm3: f64,
    /// Actuators in input order (at most [`MAX_ACTUATORS`]).
    pub actuators: &'a [Actuator],
}

/// The full 6-DOF vehicle model. `M^{-1}` is computed once at construction.
#[derive(Debug, Clone)]
pub struct Vehicle {
    m_rb: Mat6<f64>,
    m_a: Mat6<f64>,
    m: Mat6<f64>,
    m_inv: Mat6<f64>,
    /// `M` and `M^{-1}` for products, in block form for xz-plane symmetry.
    m_mul: MatVec6,
    m_inv_mul: MatVec6,
    drop_munk: bool,
    /// `M_A` has no off-diagonal entries in its first three rows (fast Munk path).
    m_a_diagonal: bool,
    damping: Damping,
    restoring: Restoring,
    /// `W - B` and `W r_g - B r_b` of `restoring`.
    restoring_terms: RestoringTerms,
    rho: f64,
    actuators: [Actuator; MAX_ACTUATORS],
    n_act: usize,
    /// `actuators` as the right-hand side evaluates them.
    act_terms: ActuatorTerms,
    current: Current,
    current_ned: [f64; 3],
    has_current: bool,
    /// Some term needs `|v_r|` (damping decay, relative-speed thrust map).
    needs_ur: bool,
    /// Some thruster needs `|v|` over ground.
    needs_ug: bool,
    /// Per actuator: state limit, 1 / time constant, rate limit (cached from `actuators`).
    act_lim: [f64; MAX_ACTUATORS],
    act_inv_tc: [f64; MAX_ACTUATORS],
    act_rate: [f64; MAX_ACTUATORS],
    any_rate_limit: bool,
    #[cfg(feature = "alloc")]
    names: alloc::vec::Vec<alloc::string::String>,
}

fn placeholder_actuator() -> Actuator {
    Actuator::Fin(crate::actuators::Fin {
        position_m: [0.0; 3],
        hinge_axis: [0.0, 0.0, 1.0],
        lift_direction: [0.0, 1.0, 0.0],
        area_m2: 0.0,
        cl_delta: 0.0,
        cd_delta2: 0.0,
        delta_max_rad: 1.0,
        time_constant_s: 1.0,
        rate_limit: f64::INFINITY,
    })
}

impl Vehicle {
    /// Builds the model from its parts: checks `M = M_RB + M_A` symmetric positive definite
    /// (Cholesky), the actuator count, and inverts `M`.
    pub fn from_parts(parts: VehicleParts<'_>) -> Result<Self, Error> {
        if parts.actuators.len() > MAX_ACTUATORS {
            return Err(Error::TooManyActuators {
                count: parts.actuators.len(),
                max: MAX_ACTUATORS,
            });
        }
        check_symmetric(&parts.m_rb, "M_RB")?;
        check_symmetric(&parts.m_a, "M_A")?;
        let mut m = [[0.0; 6]; 6];
        for i in 0..6 {
            for j in 0..6 {
                m[i][j] = parts.m_rb[i][j] + parts.m_a[i][j];
            }
        }
        // Exactly symmetric, so that C(nu) is exactly skew.
        let sym = |a: &Mat6<f64>| -> Mat6<f64> {
            core::array::from_fn(|i| core::array::from_fn(|j| 0.5 * (a[i][j] + a[j][i])))
        };
        let m = sym(&m);
        let mm = nalgebra::Matrix6::from_fn(|i, j| m[i][j]);
        if !mm.iter().all(|v| v.is_finite()) {
            return Err(Error::NotFinite { field: "M" });
        }
        let chol = nalgebra::linalg::Cholesky::new(mm)
            .ok_or(Error::NotPositiveDefinite { matrix: "M" })?;
        let inv = chol.inverse();
        let m_inv: Mat6<f64> = core::array::from_fn(|i| core::array::from_fn(|j| inv[(i, j)]));
        let mut actuators = [placeholder_actuator(); MAX_ACTUATORS];
        actuators[..parts.actuators.len()].copy_from_slice(parts.actuators);
        let mut act_lim = [1.0; MAX_ACTUATORS];
        let mut act_inv_tc = [1.0; MAX_ACTUATORS];
        let mut act_rate = [f64::INFINITY; MAX_ACTUATORS];
        for (i, a) in parts.actuators.iter().enumerate() {
            let (lim, inv_tc, rate) = match a {
                Actuator::Thruster(t) => (t.n_max_rps, 1.0 / t.time_constant_s, t.rate_limit),
                Actuator::Fin(f) => (f.delta_max_rad, 1.0 / f.time_constant_s, f.rate_limit),
                // Without a lag the state is unused: it stays at rest (rate zero).
                Actuator::Wrench(w) => (
                    w.limit,
                    w.time_constant_s.map_or(0.0, |tc| 1.0 / tc),
                    f64::INFINITY,
                ),
            };
            act_lim[i] = lim;
            act_inv_tc[i] = inv_tc;
            act_rate[i] = rate;
        }
        Ok(Self {
            m_rb: parts.m_rb,
            m_a: sym(&parts.m_a),
            m,
            m_inv,
            m_mul: MatVec6::new(&m),
            m_inv_mul: MatVec6::new(&m_inv),
            drop_munk: parts.drop_munk_moments,
            m_a_diagonal: (0..3).all(|i| (0..6).all(|j| i == j || parts.m_a[i][j] == 0.0)),
            damping: parts.damping,
            restoring: parts.restoring,
            restoring_terms: RestoringTerms::new(&parts.restoring),
            rho: parts.rho_kgpm3,
            actuators,
            n_act: parts.actuators.len(),
            act_terms: ActuatorTerms::new(parts.actuators, parts.rho_kgpm3),
            current: Current::NONE,
            current_ned: [0.0; 3],
            has_current: false,
            needs_ur: parts.damping.decay_rate_spm() != 0.0
                || parts.actuators.iter().any(|a| {
                    matches!(a, Actuator::Thruster(t) if t.advance_speed == AdvanceSpeed::RelativeSpeed)
                }),
            needs_ug: parts.actuators.iter().any(|a| {
                matches!(a, Actuator::Thruster(t) if t.advance_speed == AdvanceSpeed::GroundSpeed)
            }),
            act_lim,
            act_inv_tc,
            act_rate,
            any_rate_limit: act_rate.iter().any(|r| r.is_finite()),
            #[cfg(feature = "alloc")]
            names: (0..parts.actuators.len())
                .map(|i| alloc::format!("a{i}"))
                .collect(),
        })
    }

    /// Sets the ocean current (scenarios do; vehicle files do not hold it).
    pub fn set_current(&mut self, current: Current) {
        self.current = current;
        self.current_ned = current.ned();
        self.has_current = self.current_ned.iter().any(|v| *v != 0.0);
    }

    /// The model with `current`.
    pub fn with_current(mut self, current: Current) -> Self {
        self.set_current(current);
        self
    }

    /// The ocean current.
    pub fn current(&self) -> Current {
        self.current
    }

    /// `M = M_RB + M_A`.
    pub fn mass_matrix(&self) -> &Mat6<f64> {
        &self.m
    }
    /// `M^{-1}`.
    pub fn mass_matrix_inverse(&self) -> &Mat6<f64> {
        &self.m_inv
    }
    /// `M_RB` about the body origin.
    pub fn rigid_body_mass_matrix(&self) -> &Mat6<f64> {
        &self.m_rb
    }
    /// `M_A`.
    pub fn added_mass_matrix(&self) -> &Mat6<f64> {
        &self.m_a
    }
    /// Whether `C_A` goes without its Munk entries (the file's `drop_munk_moments`).
    pub fn drops_munk_moments(&self) -> bool {
        self.drop_munk
    }
    /// Damping model.
    pub fn damping(&self) -> &Damping {
        &self.damping
    }
    /// Weight and buoyancy.
    pub fn restoring(&self) -> &Restoring {
        &self.restoring
    }
    /// Water density, kg/m^3.
    pub fn rho(&self) -> f64 {
        self.rho
    }
    /// The actuators in input order.
    pub fn actuators(&self) -> &[Actuator] {
        &self.actuators[..self.n_act]
    }
    /// The allocation matrix `T` of the actuators (per N of thrust or lift).
    pub fn allocation_matrix(&self) -> [[f64; MAX_ACTUATORS]; 6] {
        crate::actuators::allocation_matrix(self.actuators())
    }

    /// Kinetic energy `0.5 nu^T M nu` (J) at velocity `nu` (relative to water).
    pub fn kinetic_energy(&self, nu: &[f64; 6]) -> f64 {
        let mut e = 0.0;
        for i in 0..6 {
            for j in 0..6 {
                e += nu[i] * self.m[i][j] * nu[j];
            }
        }
        0.5 * e
    }

    /// `C_RB(nu)`.
    pub fn coriolis_rb<T: Real>(&self, nu: &[T; 6]) -> Mat6<T> {
        coriolis_matrix(&self.m_rb, nu)
    }

    /// `C_A(nu)`, without the Munk entries when the vehicle drops them.
    pub fn coriolis_a<T: Real>(&self, nu: &[T; 6]) -> Mat6<T> {
        let mut c = coriolis_matrix(&self.m_a, nu);
        if self.drop_munk {
            for (i, j) in crate::hydro::MUNK_ENTRIES {
                c[i][j] = T::zero();
            }
        }
        c
    }

    /// The generalized damping force `-D(nu_r) nu_r` (incl. cross-flow and hull lift/drag).
    pub fn damping_force<T: Real>(&self, nu_r: &[T; 6]) -> [T; 6] {
        self.damping.force(nu_r, self.rho)
    }

    /// The generalized force of all actuators in states `a` (for a wrench axis without lag,
    /// `a` holds its command: [`Actuator::acting`]).
    pub fn actuator_force<T: Real>(
        &self,
        a: &[T; MAX_ACTUATORS],
        nu_r: &[T; 6],
        nu: &[T; 6],
    ) -> [T; 6] {
        let ur2 = nu_r[0] * nu_r[0] + nu_r[1] * nu_r[1] + nu_r[2] * nu_r[2];
        let ug2 = nu[0] * nu[0] + nu[1] * nu[1] + nu[2] * nu[2];
        let s = Speeds {
            ur2,
            ur: ur2.sqrt(),
            ug: ug2.sqrt(),
        };
        self.actuator_force_at(a, a, nu_r, &s)
    }

    /// The actuators' generalized force with states `a` and commands `u` (the commands
    /// act on the wrench axes without lag).
    #[inline(always)]
    fn actuator_force_at<T: Real>(
        &self,
        a: &[T; MAX_ACTUATORS],
        u: &[T; MAX_ACTUATORS],
        nu_r: &[T; 6],
        s: &Speeds<T>,
    ) -> [T; 6] {
        let mut tau = self.act_terms.force(a, nu_r, s);
        // One predictable branch for the vehicles with thrusters and fins.
        if self.act_terms.has_wrench() {
            self.act_terms.add_wrench(&mut tau, a, u);
        }
        tau
    }

    /// True when the vehicle's inputs are a commanded body wrench (`X Y Z K M N`, a vehicle
    /// file with `[inputs] kind = "wrench"`).
    pub fn is_wrench_commanded(&self) -> bool {
        self.act_terms.has_wrench()
    }

    /// Body-frame accelerations `nu'` and actuator rates `a'` for attitude `ned_from_body`,
    /// velocity over ground `nu`, actuator states `a` and commands `u`. Shared by the Euler
    /// and quaternion models.
    #[inline(always)]
    pub fn body_rates<T: Real>(
        &self,
        ned_from_body: &Mat3<T>,
        nu: &[T; 6],
        a: &[T; MAX_ACTUATORS],
        u: &[T; MAX_ACTUATORS],
    ) -> ([T; 6], [T; MAX_ACTUATORS]) {
        let mc = self.member_consts().map(T::coef);
        self.body_rates_with(ned_from_body, nu, a, u, &mc)
    }

    /// This vehicle's own [`MemberConsts`].
    #[inline(always)]
    pub fn member_consts(&self) -> MemberConsts<f64> {
        MemberConsts {
            current_ned: self.current_ned,
            crossflow: self.damping.crossflow_factors(self.rho),
        }
    }

    /// True when the vehicle has a current (its right-hand side takes the current's terms).
    pub fn has_current(&self) -> bool {
        self.has_current
    }

    /// [`Vehicle::body_rates`] with the member constants `mc` given (for members in lanes:
    /// each lane's own current and cross-flow factors). The current's terms are taken when
    /// this vehicle has a current ([`Vehicle::has_current`]).
    #[inline(always)]
    pub fn body_rates_with<T: Real>(
        &self,
        ned_from_body: &Mat3<T>,
        nu: &[T; 6],
        a: &[T; MAX_ACTUATORS],
        u: &[T; MAX_ACTUATORS],
        mc: &MemberConsts<T::Coef>,
    ) -> ([T; 6], [T; MAX_ACTUATORS]) {
        let r = ned_from_body;
        let down = [r[2][0], r[2][1], r[2][2]];
        let mut nu_r = *nu;
        let mut nu_c_dot = [T::zero(); 3];
        if self.has_current {
            let vc_n = mc.current_ned.map(T::from_coef);
            let vc = mat3_tr_mul_vec(r, &vc_n);
            for i in 0..3 {
                nu_r[i] -= vc[i];
            }
            // d/dt (R^T v_c) = -w x (R^T v_c) = (R^T v_c) x w.
            nu_c_dot = cross(&vc, &[nu[3], nu[4], nu[5]]);
        }
        // Speeds shared by damping and actuators; square roots taken once, when needed.
        let ur2 = nu_r[0] * nu_r[0] + nu_r[1] * nu_r[1] + nu_r[2] * nu_r[2];
        let ur = if self.needs_ur { ur2.sqrt() } else { T::zero() };
        let ug = if !self.needs_ug {
            T::zero()
        } else if self.has_current {
            (nu[0] * nu[0] + nu[1] * nu[1] + nu[2] * nu[2]).sqrt()
        } else if self.needs_ur {
            ur
        } else {
            ur2.sqrt()
        };
        let speeds = Speeds { ur2, ur, ug };
        let mut rhs = self
            .damping
            .force_at_k(&nu_r, ur2, ur, self.rho, &mc.crossflow);
        let p = self.m_mul.mul_vec(&nu_r);
        let c = coriolis_from_momenta(&[p[0], p[1], p[2]], &[p[3], p[4], p[5]], &nu_r);
        let g = self.restoring_terms.g(&down);
        let tau = self.actuator_force_at(a, u, &nu_r, &speeds);
        for i in 0..6 {
            rhs[i] += tau[i] - c[i] - g[i];
        }
        if self.drop_munk {
            let mk = if self.m_a_diagonal {
                let p1 = [
                    nu_r[0] * self.m_a[0][0],
                    nu_r[1] * self.m_a[1][1],
                    nu_r[2] * self.m_a[2][2],
                ];
                munk_terms_p1(&p1, &nu_r)
            } else {
                munk_terms(&self.m_a, &nu_r)
            };
            for i in 0..6 {
                rhs[i] += mk[i];
            }
        }
        let mut nu_dot = self.m_inv_mul.mul_vec(&rhs);
        for i in 0..3 {
            nu_dot[i] += nu_c_dot[i];
        }
        // Actuator lags (as `Actuator::state_rate`, with cached constants).
        let mut a_dot = [T::zero(); MAX_ACTUATORS];
        for i in 0..self.n_act {
            let lim = self.act_lim[i];
            a_dot[i] = (u[i].clamp_re(-lim, lim) - a[i]) * self.act_inv_tc[i];
            if self.any_rate_limit {
                a_dot[i] = a_dot[i].clamp_re(-self.act_rate[i], self.act_rate[i]);
            }
        }
        (nu_dot, a_dot)
    }

    /// An Euler-model state from `eta = [x y z phi theta psi]` and `nu` (actuators at rest).
    pub fn state_euler(eta: [f64; 6], nu: [f64; 6]) -> SVector<f64, 20> {
        let mut x = SVector::<f64, 20>::zeros();
        for i in 0..6 {
            x[i] = eta[i];
            x[idx::U + i] = nu[i];
        }
        x
    }

    /// Input names in input order (`a0`, `a1`, ... for a vehicle built from parts).
    #[cfg(feature = "alloc")]
    pub fn input_names(&self) -> &[alloc::string::String] {
        &self.names
    }

    /// Position of input `name` in the input vector.
    #[cfg(feature = "alloc")]
    pub fn input_index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The input vector from `(name, value)` pairs (rev/s, rad); unnamed inputs are zero.
    #[cfg(feature = "alloc")]
    pub fn input(&self, named: &[(&str, f64)]) -> Result<SVector<f64, 8>, Error> {
        let mut u = SVector::<f64, 8>::zeros();
        for (name, v) in named {
            let i = self.input_index(name).ok_or_else(|| Error::UnknownInput {
                name: alloc::string::ToString::to_string(name),
            })?;
            u[i] = *v;
        }
        Ok(u)
    }
}

fn check_symmetric(m: &Mat6<f64>, name: &'static str) -> Result<(), Error> {
    let scale = m
        .iter()
        .flatten()
        .fold(0.0_f64, |a, v| a.max(v.abs()))
        .max(1e-300);
    for i in 0..6 {
        for j in (i + 1)..6 {
            if !((m[i][j] - m[j][i]).abs() <= 1e-9 * scale) {
                if !(m[i][j].is_finite() && m[j][i].is_finite()) {
                    return Err(Error::NotFinite { field: name });
                }
                return Err(Error::NotSymmetric {
                    matrix: name,
                    row: i,
                    col: j,
                });
            }
        }
    }
    Ok(())
}

/// The first `N` elements of `s` as an array reference.
#[inline(always)]
pub(crate) fn fixed<T, const N: usize>(s: &[T]) -> &[T; N] {
    s[..N].try_into().expect("slice of length N")
}

impl Dynamics<20, 8> for Vehicle {
    // Always inlined: the RK4 path then forms each stage's derivative in place, as a
    // hand-written RK4 does (four copies in an RK4 step; see `benches/dynamics.rs`).
    #[inline(always)]
    fn f<T: Real>(&self, x: &SVector<T, 20>, u: &SVector<T, 8>) -> SVector<T, 20> {
        let mc = self.member_consts().map(T::coef);
        self.f_with(x, u, &mc)
    }
}

impl Vehicle {
    /// The Euler model's right-hand side ([`Dynamics::f`]) with the member constants `mc`
    /// given ([`Vehicle::body_rates_with`]).
    #[inline(always)]
    pub fn f_with<T: Real>(
        &self,
        x: &SVector<T, 20>,
        u: &SVector<T, 8>,
        mc: &MemberConsts<T::Coef>,
    ) -> SVector<T, 20> {
        let tr = EulerTrig::new(x[idx::PHI], x[idx::THETA], x[idx::PSI]);
        let r = tr.ned_from_body();
        let nu: [T; 6] = core::array::from_fn(|i| x[idx::U + i]);
        // The actuator states and commands in place (fixed lengths: no copies, no checks).
        let a = fixed::<T, MAX_ACTUATORS>(&x.as_slice()[idx::ACT..]);
        let uu = fixed::<T, MAX_ACTUATORS>(u.as_slice());
        let (nu_dot, a_dot) = self.body_rates_with(&r, &nu, a, uu, mc);
        let p_dot = mat3_mul_vec(&r, &[nu[0], nu[1], nu[2]]);
        let e_dot = tr.euler_rates(&[nu[3], nu[4], nu[5]]);
        let mut dx = SVector::<T, 20>::zeros();
        for i in 0..3 {
            dx[i] = p_dot[i];
            dx[3 + i] = e_dot[i];
        }
        for i in 0..6 {
            dx[idx::U + i] = nu_dot[i];
        }
        for i in 0..MAX_ACTUATORS {
            dx[idx::ACT + i] = a_dot[i];
        }
        dx
    }
}

crate::impl_system_for_dynamics!(Vehicle, 20, 8);
