//! Thrusters, control surfaces and the allocation `tau = T f` (Fossen 2021, ch. 9 and 11).
//!
//! Each actuator has one state (thruster shaft speed `n`, rev/s, or fin deflection `delta`,
//! rad) that follows its command with a first-order lag, saturates at its limit and, when
//! given, moves no faster than its rate limit:
//! `a' = clamp((clamp(c, -max, max) - a) / T, -rate, rate)`; the force uses
//! `clamp(a, -max, max)`.
//!
//! - Thruster at `r` along unit direction `d` (body): thrust
//!   `T = T_nn |n| n + T_nu |n| u_a` with separate forward (`n > 0`) and reverse coefficients,
//!   advance speed `u_a = (1 - w) U_a` (wake fraction `w`; `U_a` per [`AdvanceSpeed`]), and
//!   shaft torque on the hull `Q = Q_nn |n| n + Q_nu |n| u_a` about `d`. Generalized force
//!   `[d T; r x d T + d Q]`.
//! - Fin (control surface) at `r` with hinge axis `h` (body, unit): deflection follows the
//!   SNAME right-hand rule about `h`, lift direction `l = h x e_x` (rudder `h = +z`: `l = +y`;
//!   stern plane `h = +y`: `l = -z`). Force `0.5 rho U_f^2 A (CL_delta delta l - CD_delta2
//!   delta^2 e_x)` with `U_f^2 = |v_r|^2 - (h . v_r)^2` (flow speed in the fin's plane at the
//!   body origin); moment `r x F`.
//! - Wrench axis (a wrench-commanded vehicle, [`WrenchAxis`]): the controller's body force or
//!   moment along one axis (`X Y Z K M N`, N or N m) acts on the vehicle as commanded,
//!   saturated at its limit, directly or through a first-order lag (its state is then the
//!   acting force or moment).

use crate::kinematics::cross;
use crate::real::{Cmp, Real};

/// Capacity of the fixed-size actuator state.
pub const MAX_ACTUATORS: usize = 8;

/// Speeds shared by the actuators of one right-hand side, so each square root is taken once.
/// `ur` and `ug` need only be valid when an actuator uses them
/// ([`AdvanceSpeed::RelativeSpeed`], [`AdvanceSpeed::GroundSpeed`]).
#[derive(Debug, Clone, Copy)]
pub struct Speeds<T> {
    /// `|v_r|^2`, (m/s)^2.
    pub ur2: T,
    /// `|v_r|`, m/s.
    pub ur: T,
    /// `|v|` over ground, m/s.
    pub ug: T,
}

/// Which speed the thrust map's advance term uses (before the wake factor `1 - w`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AdvanceSpeed {
    /// Water speed along the shaft, `d . v_r` (physical default).
    #[default]
    AxialRelative,
    /// Total speed through water `|v_r|`.
    RelativeSpeed,
    /// Total speed over ground `|v|` (Fossen's REMUS 100 uses this, `Va = 0.944 U`).
    GroundSpeed,
}

/// A propeller or thruster.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thruster {
    /// Position of the propeller from the body origin, m.
    pub position_m: [f64; 3],
    /// Unit thrust direction for `n > 0`, body axes.
    pub direction: [f64; 3],
    /// `T_nn` for `n > 0`, N/(rev/s)^2.
    pub t_nn_forward: f64,
    /// `T_nn` for `n <= 0`, N/(rev/s)^2.
    pub t_nn_reverse: f64,
    /// `T_nu` for `n > 0`, N/((rev/s) (m/s)).
    pub t_nu_forward: f64,
    /// `T_nu` for `n <= 0`, N/((rev/s) (m/s)).
    pub t_nu_reverse: f64,
    /// `Q_nn` for `n > 0` (torque on the hull about `d`), N m/(rev/s)^2.
    pub q_nn_forward: f64,
    /// `Q_nn` for `n <= 0`, N m/(rev/s)^2.
    pub q_nn_reverse: f64,
    /// `Q_nu` for `n > 0`, N m/((rev/s) (m/s)).
    pub q_nu_forward: f64,
    /// `Q_nu` for `n <= 0`, N m/((rev/s) (m/s)).
    pub q_nu_reverse: f64,
    /// Wake fraction `w`: `u_a = (1 - w) U_a`, -.
    pub wake_fraction: f64,
    /// Which speed `U_a` is.
    pub advance_speed: AdvanceSpeed,
    /// Shaft speed limit, rev/s.
    pub n_max_rps: f64,
    /// Time constant of the shaft speed lag, s.
    pub time_constant_s: f64,
    /// Shaft acceleration limit, rev/s^2 (`INFINITY`: none).
    pub rate_limit: f64,
}

/// A control surface (rudder, stern plane, fin).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fin {
    /// Centre of pressure from the body origin, m.
    pub position_m: [f64; 3],
    /// Unit hinge axis, body axes (positive deflection: right-hand rotation about it).
    pub hinge_axis: [f64; 3],
    /// Lift direction for positive deflection, `hinge_axis x e_x`.
    pub lift_direction: [f64; 3],
    /// Planform area `A`, m^2.
    pub area_m2: f64,
    /// Lift slope `CL_delta`, 1/rad.
    pub cl_delta: f64,
    /// Drag `CD_delta2 delta^2` along `-e_x`, 1/rad^2.
    pub cd_delta2: f64,
    /// Deflection limit, rad.
    pub delta_max_rad: f64,
    /// Time constant of the deflection lag, s.
    pub time_constant_s: f64,
    /// Deflection rate limit, rad/s (`INFINITY`: none).
    pub rate_limit: f64,
}

impl Fin {
    /// `hinge x e_x`: the lift direction of a positive deflection in forward flow.
    pub fn lift_direction_of(hinge: &[f64; 3]) -> [f64; 3] {
        cross(hinge, &[1.0, 0.0, 0.0])
    }
}

/// The body wrench axis names, in the order of the generalized force `[X Y Z K M N]`.
pub const WRENCH_AXES: [&str; 6] = ["X", "Y", "Z", "K", "M", "N"];

/// One axis of the commanded body wrench of a wrench-commanded vehicle (an ROV or a
/// RoboSub-class vehicle whose controller logs the wrench it asks for, not its thruster
/// commands): generalized force `e_axis clamp(a, -limit, limit)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WrenchAxis {
    /// The axis, an index into `[X Y Z K M N]` (0..6).
    pub axis: usize,
    /// Time constant of the first-order lag from command to acting force, s; `None`: the
    /// command acts at once (the actuator state is then unused and stays at rest).
    pub time_constant_s: Option<f64>,
    /// Saturation of the command and the acting force, N or N m (`INFINITY`: none).
    pub limit: f64,
}

impl WrenchAxis {
    /// The axis name (`X` ... `N`).
    pub fn name(&self) -> &'static str {
        WRENCH_AXES[self.axis]
    }
}

/// One actuator of a vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Actuator {
    /// A propeller/thruster; its state is the shaft speed, rev/s.
    Thruster(Thruster),
    /// A control surface; its state is the deflection, rad.
    Fin(Fin),
    /// One axis of a commanded body wrench; its state is the acting force or moment (N or
    /// N m) when it lags, else unused.
    Wrench(WrenchAxis),
}

impl Actuator {
    /// The saturation limit of the state (rev/s, rad, or N / N m).
    pub fn limit(&self) -> f64 {
        match self {
            Actuator::Thruster(t) => t.n_max_rps,
            Actuator::Fin(f) => f.delta_max_rad,
            Actuator::Wrench(w) => w.limit,
        }
    }

    /// The first-order time constant of the state, s (zero for a direct wrench axis).
    pub fn time_constant_s(&self) -> f64 {
        match self {
            Actuator::Thruster(t) => t.time_constant_s,
            Actuator::Fin(f) => f.time_constant_s,
            Actuator::Wrench(w) => w.time_constant_s.unwrap_or(0.0),
        }
    }

    /// [`Actuator::state_rate`] with the time constant `tc_s` (s) in place of the
    /// actuator's own: `a' = (clamp(c) - a) / tc`, rate-limited.
    #[inline(always)]
    pub fn state_rate_with<T: Real>(&self, a: T, c: T, tc_s: T) -> T {
        let (lim, rl) = match self {
            Actuator::Thruster(t) => (t.n_max_rps, t.rate_limit),
            Actuator::Fin(f) => (f.delta_max_rad, f.rate_limit),
            Actuator::Wrench(w) if w.time_constant_s.is_some() => (w.limit, f64::INFINITY),
            // A direct axis has no state to move.
            Actuator::Wrench(_) => return T::zero(),
        };
        let rate = (c.clamp_re(-lim, lim) - a) / tc_s;
        if rl.is_finite() {
            rate.clamp_re(-rl, rl)
        } else {
            rate
        }
    }

    /// True when the command acts at once, without a state (a wrench axis without lag).
    pub fn is_direct(&self) -> bool {
        matches!(self, Actuator::Wrench(w) if w.time_constant_s.is_none())
    }

    /// The actuator's acting value for state `a` and command `c` (the `<input>_actual`
    /// output column): the command saturated at the limit for a [direct](Actuator::is_direct)
    /// actuator, else the state.
    pub fn acting(&self, a: f64, c: f64) -> f64 {
        if self.is_direct() {
            let lim = self.limit();
            c.clamp(-lim, lim)
        } else {
            a
        }
    }

    /// The allocation column: generalized force per unit thrust (N) or lift (N), or the unit
    /// vector of a wrench axis.
    pub fn allocation_column(&self) -> [f64; 6] {
        let (r, d) = match self {
            Actuator::Thruster(t) => (t.position_m, t.direction),
            Actuator::Fin(f) => (f.position_m, f.lift_direction),
            Actuator::Wrench(w) => {
                let mut e = [0.0; 6];
                e[w.axis] = 1.0;
                return e;
            }
        };
        let m = cross(&r, &d);
        [d[0], d[1], d[2], m[0], m[1], m[2]]
    }

    /// `a'` for state `a` and command `c` (rev/s, rad, or N / N m; zero for a direct
    /// actuator, whose state is unused).
    #[inline(always)]
    pub fn state_rate<T: Real>(&self, a: T, c: T) -> T {
        let (lim, tc, rl) = match self {
            Actuator::Thruster(t) => (t.n_max_rps, t.time_constant_s, t.rate_limit),
            Actuator::Fin(f) => (f.delta_max_rad, f.time_constant_s, f.rate_limit),
            Actuator::Wrench(w) => match w.time_constant_s {
                Some(tc) => (w.limit, tc, f64::INFINITY),
                None => return T::zero(),
            },
        };
        let rate = (c.clamp_re(-lim, lim) - a) / tc;
        if rl.is_finite() {
            rate.clamp_re(-rl, rl)
        } else {
            rate
        }
    }

    /// The generalized force of the actuator in state `a`, with relative velocity `nu_r` and
    /// velocity over ground `nu` (body axes), water density `rho`. For a
    /// [direct](Actuator::is_direct) actuator `a` is the command ([`Actuator::acting`]).
    pub fn force<T: Real>(&self, a: T, nu_r: &[T; 6], nu: &[T; 6], rho: f64) -> [T; 6] {
        let ur2 = nu_r[0] * nu_r[0] + nu_r[1] * nu_r[1] + nu_r[2] * nu_r[2];
        let ug2 = nu[0] * nu[0] + nu[1] * nu[1] + nu[2] * nu[2];
        let s = Speeds {
            ur2,
            ur: ur2.sqrt(),
            ug: ug2.sqrt(),
        };
        self.force_at(a, nu_r, &s, rho)
    }

    /// [`Actuator::force`] with the speeds precomputed.
    #[inline(always)]
    pub fn force_at<T: Real>(&self, a: T, nu_r: &[T; 6], s: &Speeds<T>, rho: f64) -> [T; 6] {
        match self {
            Actuator::Thruster(t) => {
                let n = a.clamp_re(-t.n_max_rps, t.n_max_rps);
                let d = t.direction;
                let ua = match t.advance_speed {
                    AdvanceSpeed::AxialRelative => nu_r[0] * d[0] + nu_r[1] * d[1] + nu_r[2] * d[2],
                    AdvanceSpeed::RelativeSpeed => s.ur,
                    AdvanceSpeed::GroundSpeed => s.ug,
                } * (1.0 - t.wake_fraction);
                let nn = n.sq_signed();
                let nu_a = n.abs() * ua;
                let [thrust, torque] = n.select(
                    Cmp::Gt,
                    0.0,
                    || {
                        [
                            nn * t.t_nn_forward + nu_a * t.t_nu_forward,
                            nn * t.q_nn_forward + nu_a * t.q_nu_forward,
                        ]
                    },
                    || {
                        [
                            nn * t.t_nn_reverse + nu_a * t.t_nu_reverse,
                            nn * t.q_nn_reverse + nu_a * t.q_nu_reverse,
                        ]
                    },
                );
                let f = [thrust * d[0], thrust * d[1], thrust * d[2]];
                let r = t.position_m;
                let m = [
                    f[2] * r[1] - f[1] * r[2],
                    f[0] * r[2] - f[2] * r[0],
                    f[1] * r[0] - f[0] * r[1],
                ];
                [
                    f[0],
                    f[1],
                    f[2],
                    m[0] + torque * d[0],
                    m[1] + torque * d[1],
                    m[2] + torque * d[2],
                ]
            }
            Actuator::Fin(fin) => {
                let delta = a.clamp_re(-fin.delta_max_rad, fin.delta_max_rad);
                let h = fin.hinge_axis;
                let (u, v, w) = (nu_r[0], nu_r[1], nu_r[2]);
                // Flow speed squared in the fin's plane.
                let along = u * h[0] + v * h[1] + w * h[2];
                let uf2 = s.ur2 - along * along;
                let q = uf2 * (0.5 * rho * fin.area_m2);
                let lift = q * delta * fin.cl_delta;
                let drag = q * delta * delta * fin.cd_delta2;
                let l = fin.lift_direction;
                let f = [lift * l[0] - drag, lift * l[1], lift * l[2]];
                let r = fin.position_m;
                let m = [
                    f[2] * r[1] - f[1] * r[2],
                    f[0] * r[2] - f[2] * r[0],
                    f[1] * r[0] - f[0] * r[1],
                ];
                [f[0], f[1], f[2], m[0], m[1], m[2]]
            }
            Actuator::Wrench(w) => {
                let mut tau = [T::zero(); 6];
                tau[w.axis] = a.clamp_re(-w.limit, w.limit);
                tau
            }
        }
    }
}

/// The actuators of a vehicle in the form its right-hand side evaluates them, built once with
/// the vehicle: one homogeneous list per kind (no per-slot `match`), every constant that does
/// not depend on the state folded in (wake factor, `0.5 rho A`, lift direction and moment arm
/// as a generalized-force column), the advance speed's choice made once per list.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ActuatorTerms {
    thrusters: [ThrusterTerm; MAX_ACTUATORS],
    n_thrusters: usize,
    /// All thrusters of the list use the same advance speed (`Some`), so it is chosen once.
    advance: Option<AdvanceSpeed>,
    /// Some thruster's line of action misses the origin (`r x d != 0`); without, the moment
    /// arm products are skipped.
    thrust_arms: bool,
    fins: [FinTerm; MAX_ACTUATORS],
    n_fins: usize,
    /// Some fin has a surge lift component or a drag moment (`r x e_x != 0`); without, a fin's
    /// lift acts on entries 1..6 only and its drag on surge only.
    fin_full_columns: bool,
    wrench: [WrenchTerm; MAX_ACTUATORS],
    n_wrench: usize,
}

/// A wrench axis: `tau[axis] += clamp(a or u, -limit, limit)`.
#[derive(Debug, Clone, Copy)]
struct WrenchTerm {
    state: usize,
    axis: usize,
    limit: f64,
    /// No lag: the command acts.
    direct: bool,
}

const NO_WRENCH: WrenchTerm = WrenchTerm {
    state: 0,
    axis: 0,
    limit: 0.0,
    direct: false,
};

/// A thruster: `tau += T [d; r x d] + Q [0; d]`.
#[derive(Debug, Clone, Copy)]
struct ThrusterTerm {
    /// Index of its state (input order).
    state: usize,
    n_max: f64,
    /// `[T_nn, (1 - w) T_nu, Q_nn, (1 - w) Q_nu]`, for `n > 0` then `n <= 0`.
    coef: [[f64; 4]; 2],
    advance: AdvanceSpeed,
    /// Unit direction `d`.
    dir: [f64; 3],
    /// `r x d`.
    arm: [f64; 3],
}

/// A fin: with `U_f^2 delta = s`, `tau += s L + s delta D`.
#[derive(Debug, Clone, Copy)]
struct FinTerm {
    state: usize,
    delta_max: f64,
    /// Hinge axis `h`.
    hinge: [f64; 3],
    /// `0.5 rho A CL_delta [l; r x l]`.
    lift: [f64; 6],
    /// `0.5 rho A CD_delta2 [-e_x; -(r x e_x)]`.
    drag: [f64; 6],
}

const NO_THRUSTER: ThrusterTerm = ThrusterTerm {
    state: 0,
    n_max: 0.0,
    coef: [[0.0; 4]; 2],
    advance: AdvanceSpeed::AxialRelative,
    dir: [0.0; 3],
    arm: [0.0; 3],
};

const NO_FIN: FinTerm = FinTerm {
    state: 0,
    delta_max: 0.0,
    hinge: [0.0; 3],
    lift: [0.0; 6],
    drag: [0.0; 6],
};

impl ActuatorTerms {
    /// The terms of `actuators` (at most [`MAX_ACTUATORS`]) in water of density `rho`.
    pub(crate) fn new(actuators: &[Actuator], rho: f64) -> Self {
        let mut me = Self {
            thrusters: [NO_THRUSTER; MAX_ACTUATORS],
            n_thrusters: 0,
            advance: None,
            thrust_arms: false,
            fins: [NO_FIN; MAX_ACTUATORS],
            n_fins: 0,
            fin_full_columns: false,
            wrench: [NO_WRENCH; MAX_ACTUATORS],
            n_wrench: 0,
        };
        for (state, a) in actuators.iter().take(MAX_ACTUATORS).enumerate() {
            match a {
                Actuator::Thruster(t) => {
                    let k = 1.0 - t.wake_fraction;
                    me.thrusters[me.n_thrusters] = ThrusterTerm {
                        state,
                        n_max: t.n_max_rps,
                        coef: [
                            [
                                t.t_nn_forward,
                                k * t.t_nu_forward,
                                t.q_nn_forward,
                                k * t.q_nu_forward,
                            ],
                            [
                                t.t_nn_reverse,
                                k * t.t_nu_reverse,
                                t.q_nn_reverse,
                                k * t.q_nu_reverse,
                            ],
                        ],
                        advance: t.advance_speed,
                        dir: t.direction,
                        arm: cross(&t.position_m, &t.direction),
                    };
                    me.n_thrusters += 1;
                }
                Actuator::Fin(f) => {
                    let q = 0.5 * rho * f.area_m2;
                    let l = f.lift_direction;
                    let rl = cross(&f.position_m, &l);
                    let rx = cross(&f.position_m, &[1.0, 0.0, 0.0]);
                    let (kl, kd) = (q * f.cl_delta, q * f.cd_delta2);
                    me.fins[me.n_fins] = FinTerm {
                        state,
                        delta_max: f.delta_max_rad,
                        hinge: f.hinge_axis,
                        lift: [
                            kl * l[0],
                            kl * l[1],
                            kl * l[2],
                            kl * rl[0],
                            kl * rl[1],
                            kl * rl[2],
                        ],
                        drag: [-kd, 0.0, 0.0, -kd * rx[0], -kd * rx[1], -kd * rx[2]],
                    };
                    me.n_fins += 1;
                }
                Actuator::Wrench(w) => {
                    me.wrench[me.n_wrench] = WrenchTerm {
                        state,
                        axis: w.axis,
                        limit: w.limit,
                        direct: w.time_constant_s.is_none(),
                    };
                    me.n_wrench += 1;
                }
            }
        }
        let first = me.thrusters[0].advance;
        if me.thrusters[..me.n_thrusters]
            .iter()
            .all(|t| t.advance == first)
        {
            me.advance = Some(first);
        }
        me.thrust_arms = me.thrusters[..me.n_thrusters]
            .iter()
            .any(|t| t.arm.iter().any(|v| *v != 0.0));
        me.fin_full_columns = me.fins[..me.n_fins]
            .iter()
            .any(|f| f.lift[0] != 0.0 || f.drag[1..].iter().any(|v| *v != 0.0));
        me
    }

    /// The generalized force of all actuators in states `a` (indexed as the input), with
    /// relative velocity `nu_r` and the shared speeds `s`.
    #[inline(always)]
    pub(crate) fn force<T: Real>(
        &self,
        a: &[T; MAX_ACTUATORS],
        nu_r: &[T; 6],
        s: &Speeds<T>,
    ) -> [T; 6] {
        let mut tau = [T::zero(); 6];
        if self.thrust_arms {
            self.add_thrusters::<T, true>(&mut tau, a, nu_r, s);
        } else {
            self.add_thrusters::<T, false>(&mut tau, a, nu_r, s);
        }
        let (u, v, w) = (nu_r[0], nu_r[1], nu_r[2]);
        for f in &self.fins[..self.n_fins] {
            let delta = a[f.state].clamp_re(-f.delta_max, f.delta_max);
            // Flow speed squared in the fin's plane.
            let along = u * f.hinge[0] + v * f.hinge[1] + w * f.hinge[2];
            let sl = (s.ur2 - along * along) * delta;
            let sd = sl * delta;
            if self.fin_full_columns {
                for k in 0..6 {
                    tau[k] += sl * f.lift[k] + sd * f.drag[k];
                }
            } else {
                tau[0] += sd * f.drag[0];
                for k in 1..6 {
                    tau[k] += sl * f.lift[k];
                }
            }
        }
        tau
    }

    /// True when the vehicle takes a commanded wrench ([`ActuatorTerms::add_wrench`]).
    #[inline(always)]
    pub(crate) fn has_wrench(&self) -> bool {
        self.n_wrench > 0
    }

    /// Adds the commanded wrench: the command `u` on the axes without lag, the lagged
    /// state `a` on the others, each saturated at its limit.
    #[inline(always)]
    pub(crate) fn add_wrench<T: Real>(
        &self,
        tau: &mut [T; 6],
        a: &[T; MAX_ACTUATORS],
        u: &[T; MAX_ACTUATORS],
    ) {
        for w in &self.wrench[..self.n_wrench] {
            let v = if w.direct { u[w.state] } else { a[w.state] };
            tau[w.axis] += v.clamp_re(-w.limit, w.limit);
        }
    }

    /// Adds the thrusters' forces; `ARMS`: with the moment arm products.
    #[inline(always)]
    fn add_thrusters<T: Real, const ARMS: bool>(
        &self,
        tau: &mut [T; 6],
        a: &[T; MAX_ACTUATORS],
        nu_r: &[T; 6],
        s: &Speeds<T>,
    ) {
        match self.advance {
            Some(AdvanceSpeed::GroundSpeed) => self.add_thrusters_with::<T, ARMS>(tau, a, |_| s.ug),
            Some(AdvanceSpeed::RelativeSpeed) => {
                self.add_thrusters_with::<T, ARMS>(tau, a, |_| s.ur)
            }
            Some(AdvanceSpeed::AxialRelative) => self.add_thrusters_with::<T, ARMS>(tau, a, |d| {
                nu_r[0] * d[0] + nu_r[1] * d[1] + nu_r[2] * d[2]
            }),
            None => {
                for t in &self.thrusters[..self.n_thrusters] {
                    let ua = match t.advance {
                        AdvanceSpeed::AxialRelative => {
                            nu_r[0] * t.dir[0] + nu_r[1] * t.dir[1] + nu_r[2] * t.dir[2]
                        }
                        AdvanceSpeed::RelativeSpeed => s.ur,
                        AdvanceSpeed::GroundSpeed => s.ug,
                    };
                    t.add::<T, ARMS>(tau, a[t.state], ua);
                }
            }
        }
    }

    #[inline(always)]
    fn add_thrusters_with<T: Real, const ARMS: bool>(
        &self,
        tau: &mut [T; 6],
        a: &[T; MAX_ACTUATORS],
        ua: impl Fn(&[f64; 3]) -> T,
    ) {
        for t in &self.thrusters[..self.n_thrusters] {
            t.add::<T, ARMS>(tau, a[t.state], ua(&t.dir));
        }
    }
}

impl ThrusterTerm {
    /// Adds the force of state `a` with advance speed `ua` (before the wake factor); `ARMS`:
    /// with the moment of the thrust about the origin (without, it is zero).
    #[inline(always)]
    fn add<T: Real, const ARMS: bool>(&self, tau: &mut [T; 6], a: T, ua: T) {
        let n = a.clamp_re(-self.n_max, self.n_max);
        let nn = n.sq_signed();
        let nu_a = n.abs() * ua;
        // `coef[1]` (reverse) when `n <= 0`, else `coef[0]`: the same choice as indexing by
        // `n <= 0`, lane by lane for lanes.
        let c = n.select_coef(Cmp::Le, 0.0, &self.coef[1], &self.coef[0]);
        let thrust = nn.mul_coef(c[0]) + nu_a.mul_coef(c[1]);
        let torque = nn.mul_coef(c[2]) + nu_a.mul_coef(c[3]);
        for k in 0..3 {
            tau[k] += thrust * self.dir[k];
            if ARMS {
                tau[3 + k] += thrust * self.arm[k] + torque * self.dir[k];
            } else {
                tau[3 + k] += torque * self.dir[k];
            }
        }
    }
}

/// The allocation matrix `T` (6 x [`MAX_ACTUATORS`], unused columns zero) of a set of
/// actuators: `tau = T f` with `f` the thrusts and lifts (N).
pub fn allocation_matrix(actuators: &[Actuator]) -> [[f64; MAX_ACTUATORS]; 6] {
    let mut t = [[0.0; MAX_ACTUATORS]; 6];
    for (j, a) in actuators.iter().take(MAX_ACTUATORS).enumerate() {
        let c = a.allocation_column();
        for i in 0..6 {
            t[i][j] = c[i];
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fin(hinge: [f64; 3]) -> Fin {
        Fin {
            position_m: [-0.8, 0.0, 0.0],
            hinge_axis: hinge,
            lift_direction: Fin::lift_direction_of(&hinge),
            area_m2: 0.01,
            cl_delta: 0.5,
            cd_delta2: 0.5,
            delta_max_rad: 0.3,
            time_constant_s: 0.1,
            rate_limit: f64::INFINITY,
        }
    }

    /// SNAME signs: a positive rudder (hinge +z) pushes the stern to starboard and yaws the
    /// bow to port (Y > 0, N < 0); a positive stern plane (hinge +y) lifts the stern and
    /// pitches the bow down (Z < 0, M < 0). Both lose speed to fin drag (X < 0).
    #[test]
    fn fin_signs_follow_sname() {
        let nu = [2.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let rud = Actuator::Fin(fin([0.0, 0.0, 1.0])).force(0.1, &nu, &nu, 1026.0);
        assert!(rud[1] > 0.0 && rud[5] < 0.0 && rud[0] < 0.0);
        // Magnitude: 0.5 rho U^2 A CL delta = 0.5 * 1026 * 4 * 0.01 * 0.5 * 0.1.
        assert!((rud[1] - 1.026).abs() < 1e-12);
        assert!((rud[5] + 0.8 * 1.026).abs() < 1e-12);
        let st = Actuator::Fin(fin([0.0, 1.0, 0.0])).force(0.1, &nu, &nu, 1026.0);
        assert!(st[2] < 0.0 && st[4] < 0.0);
    }

    fn thruster(position: [f64; 3], direction: [f64; 3], advance: AdvanceSpeed) -> Thruster {
        Thruster {
            position_m: position,
            direction,
            t_nn_forward: 0.01,
            t_nn_reverse: 0.008,
            t_nu_forward: -0.02,
            t_nu_reverse: -0.015,
            q_nn_forward: 0.001,
            q_nn_reverse: 0.0008,
            q_nu_forward: -0.002,
            q_nu_reverse: -0.0015,
            wake_fraction: 0.1,
            advance_speed: advance,
            n_max_rps: 30.0,
            time_constant_s: 0.1,
            rate_limit: f64::INFINITY,
        }
    }

    fn wrench(axis: usize, time_constant_s: Option<f64>, limit: f64) -> Actuator {
        Actuator::Wrench(WrenchAxis {
            axis,
            time_constant_s,
            limit,
        })
    }

    /// The per-kind terms the vehicle evaluates give the sum of [`Actuator::force`] over the
    /// actuators: with and without moment arms and full fin columns, mixed advance speeds,
    /// fins before thrusters in the input order, forward and reverse shaft speeds; wrench axes
    /// lagged, direct and saturated (the command passed as the state, as
    /// [`Actuator::force`] takes it).
    #[test]
    fn terms_match_per_actuator_forces() {
        let s2 = 0.5_f64.sqrt();
        let mut off_axis = fin([0.0, s2, s2]);
        off_axis.position_m = [-0.7, 0.1, -0.05];
        let sets: [&[Actuator]; 5] = [
            // On-axis propeller and fins on the x axis (the compact paths).
            &[
                Actuator::Thruster(thruster(
                    [0.0; 3],
                    [1.0, 0.0, 0.0],
                    AdvanceSpeed::GroundSpeed,
                )),
                Actuator::Fin(fin([0.0, 0.0, 1.0])),
                Actuator::Fin(fin([0.0, 1.0, 0.0])),
            ],
            // Off-axis thrusters with mixed advance speeds, an off-axis fin first.
            &[
                Actuator::Fin(off_axis),
                Actuator::Thruster(thruster(
                    [0.3, -0.2, 0.1],
                    [1.0, 0.0, 0.0],
                    AdvanceSpeed::AxialRelative,
                )),
                Actuator::Thruster(thruster(
                    [0.0, 0.2, 0.0],
                    [0.0, s2, s2],
                    AdvanceSpeed::RelativeSpeed,
                )),
            ],
            &[Actuator::Thruster(thruster(
                [0.1, 0.0, 0.2],
                [0.0, 0.0, 1.0],
                AdvanceSpeed::AxialRelative,
            ))],
            &[],
            &[
                wrench(0, Some(0.1), f64::INFINITY),
                wrench(5, None, 2.0),
                wrench(2, None, f64::INFINITY),
            ],
        ];
        let nu_r = [1.5, -0.2, 0.1, 0.05, -0.03, 0.08];
        let nu = [1.6, -0.1, 0.1, 0.05, -0.03, 0.08];
        let rho = 1025.0;
        for acts in sets {
            let terms = ActuatorTerms::new(acts, rho);
            for sign in [1.0, -1.0] {
                let mut a = [0.0; MAX_ACTUATORS];
                for (i, act) in acts.iter().enumerate() {
                    a[i] = match act {
                        Actuator::Thruster(_) => sign * (20.0 + i as f64),
                        Actuator::Fin(_) => sign * 0.1 * (1.0 + i as f64),
                        Actuator::Wrench(_) => sign * 3.0 * (1.0 + i as f64),
                    };
                }
                let ur2 = nu_r[0] * nu_r[0] + nu_r[1] * nu_r[1] + nu_r[2] * nu_r[2];
                let ug2 = nu[0] * nu[0] + nu[1] * nu[1] + nu[2] * nu[2];
                let sp = Speeds {
                    ur2,
                    ur: ur2.sqrt(),
                    ug: ug2.sqrt(),
                };
                let mut got = terms.force(&a, &nu_r, &sp);
                let any_wrench = acts.iter().any(|a| matches!(a, Actuator::Wrench(_)));
                assert_eq!(terms.has_wrench(), any_wrench);
                terms.add_wrench(&mut got, &a, &a);
                let mut want = [0.0; 6];
                for (i, act) in acts.iter().enumerate() {
                    let f = act.force(a[i], &nu_r, &nu, rho);
                    for k in 0..6 {
                        want[k] += f[k];
                    }
                }
                for k in 0..6 {
                    assert!(
                        (got[k] - want[k]).abs() <= 1e-12 * (1.0 + want[k].abs()),
                        "entry {k}: {} vs {}",
                        got[k],
                        want[k]
                    );
                }
            }
        }
    }

    /// A wrench axis: lagged to its saturated command, or direct with a state that stays; its
    /// allocation column is the unit vector of its axis; the acting value of a direct axis is
    /// its saturated command.
    #[test]
    fn wrench_axis_state_and_column() {
        let lagged = wrench(1, Some(0.5), 4.0);
        assert_eq!(lagged.state_rate(1.0, 10.0), (4.0 - 1.0) / 0.5);
        assert_eq!(lagged.acting(1.0, 10.0), 1.0);
        assert_eq!(lagged.allocation_column(), [0.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
        let direct = wrench(4, None, 4.0);
        assert!(direct.is_direct() && !lagged.is_direct());
        assert_eq!(direct.state_rate(1.0, 10.0), 0.0);
        assert_eq!(direct.acting(1.0, -10.0), -4.0);
        let f = direct.force(-10.0, &[0.0; 6], &[0.0; 6], 1000.0);
        assert_eq!(f, [0.0, 0.0, 0.0, 0.0, -4.0, 0.0]);
    }

    /// Lag, saturation and rate limit of the state equation.
    #[test]
    fn state_rate_limits() {
        let mut f = fin([0.0, 0.0, 1.0]);
        let a = Actuator::Fin(f);
        // Command 1 rad saturates at 0.3: rate (0.3 - 0) / 0.1.
        assert!((a.state_rate(0.0, 1.0) - 3.0).abs() < 1e-12);
        f.rate_limit = 0.5;
        assert!((Actuator::Fin(f).state_rate(0.0, 1.0) - 0.5).abs() < 1e-12);
    }
}
