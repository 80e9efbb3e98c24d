//! The vehicle file schema ([`VehicleParams`]), deserialised from TOML by the CLI.
//!
//! Units are SI and in the key names where they are not SNAME symbols. Hydrodynamic
//! derivatives are SNAME-signed: added mass `X_udot <= 0`, linear damping `X_u <= 0`,
//! quadratic damping `X_uu` (meaning `X_{|u|u}`) `<= 0`; the generalized force of a derivative
//! is e.g. `X = X_u u + X_uu |u| u`. Fin deflections follow the SNAME right-hand rule about the
//! fin's hinge axis (see [`crate::actuators`]).

use alloc::string::String;
use alloc::vec::Vec;
use serde::{Deserialize, Serialize};

use crate::actuators::AdvanceSpeed;

fn default_rho() -> f64 {
    1026.0
}
fn default_g() -> f64 {
    9.81
}
fn default_oswald() -> f64 {
    0.7
}
fn default_strips() -> usize {
    20
}

/// A full 6-DOF vehicle: rigid body, hydrostatics, added mass, damping, actuators.
///
/// Mass and inertia come from `mass_kg` / `inertia_kgm2`, or default to those of a solid
/// neutrally buoyant prolate `spheroid`. Weight defaults to `m g`; buoyancy to
/// `rho g displaced_volume_m3`, else `rho g` times the spheroid volume, else the weight.
/// The input vector is the thrusters in file order, then the fins in file order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleParams {
    /// Short name (the file stem, e.g. `remus100`).
    pub name: String,
    /// One-line description.
    #[serde(default)]
    pub description: String,
    /// Where the numbers come from.
    #[serde(default)]
    pub source: String,
    /// Water density, kg/m^3.
    #[serde(default = "default_rho")]
    pub rho_kgpm3: f64,
    /// Acceleration of gravity, m/s^2.
    #[serde(default = "default_g")]
    pub g_mps2: f64,
    /// Rigid-body mass, kg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_kg: Option<f64>,
    /// Prolate spheroid hull geometry (mass, inertia and Lamb added mass from it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spheroid: Option<Spheroid>,
    /// Inertia about the CG, body axes, kg m^2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia_kgm2: Option<Inertia>,
    /// Centre of gravity from the body origin, m.
    #[serde(default)]
    pub r_g_m: [f64; 3],
    /// Centre of buoyancy from the body origin, m.
    #[serde(default)]
    pub r_b_m: [f64; 3],
    /// Weight, N.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weight_n: Option<f64>,
    /// Buoyancy, N.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub buoyancy_n: Option<f64>,
    /// Displaced volume, m^3 (buoyancy `rho g V` unless `buoyancy_n` is given).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub displaced_volume_m3: Option<f64>,
    /// Added mass.
    #[serde(default)]
    pub added_mass: AddedMassParams,
    /// Damping.
    #[serde(default)]
    pub damping: DampingParams,
    /// Propellers and thrusters (inputs in rev/s).
    #[serde(default)]
    pub thrusters: Vec<ThrusterParams>,
    /// Control surfaces (inputs in rad).
    #[serde(default)]
    pub fins: Vec<FinParams>,
    /// What the inputs are: actuator commands (default), or the controller's body wrench.
    #[serde(default, skip_serializing_if = "InputsParams::is_default")]
    pub inputs: InputsParams,
}

/// `[inputs]`: what drives the vehicle.
///
/// ```toml
/// [inputs]
/// kind = "wrench"               # the controller's body wrench, in place of thruster commands
/// axes = ["X", "Y", "Z", "N"]   # optional: the commanded axes (default all six)
/// time_constant_s = 0.15        # optional first-order lag, s: one number, or per axis
/// limit = { X = 40.0, N = 6.0 } # optional saturation, N or N m: one number, or per axis
/// ```
///
/// With `kind = "wrench"` the inputs are the axes' names, `X Y Z` (body force, N) and `K M N`
/// (body moment, N m), in the body frame (FRD) at the body origin, and the file has no
/// thrusters or fins. An axis without a time constant acts at once.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputsParams {
    /// `actuators` (thrusters and fins, the default) or `wrench`.
    #[serde(default)]
    pub kind: InputKind,
    /// The commanded wrench axes, in input order (default `X Y Z K M N`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axes: Option<Vec<WrenchAxisName>>,
    /// Lag from the commanded to the acting wrench, s (none when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_constant_s: Option<PerAxis>,
    /// Saturation of the commanded wrench, N or N m (none when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limit: Option<PerAxis>,
}

impl InputsParams {
    fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// The commanded axes, in input order, when the vehicle is wrench-commanded.
    pub fn wrench_axes(&self) -> Option<Vec<WrenchAxisName>> {
        (self.kind == InputKind::Wrench).then(|| {
            self.axes
                .clone()
                .unwrap_or_else(|| WrenchAxisName::ALL.to_vec())
        })
    }
}

/// What drives a vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InputKind {
    /// Thruster and fin commands (rev/s, rad).
    #[default]
    Actuators,
    /// The body wrench `X Y Z K M N` (N, N m).
    Wrench,
}

/// A body wrench axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum WrenchAxisName {
    /// Surge force, N.
    X,
    /// Sway force, N.
    Y,
    /// Heave force (down), N.
    Z,
    /// Roll moment, N m.
    K,
    /// Pitch moment, N m.
    M,
    /// Yaw moment, N m.
    N,
}

impl WrenchAxisName {
    /// All axes, in the order of the generalized force.
    pub const ALL: [WrenchAxisName; 6] = [Self::X, Self::Y, Self::Z, Self::K, Self::M, Self::N];

    /// Index into `[X Y Z K M N]`.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The name (`X` ... `N`).
    pub fn name(self) -> &'static str {
        crate::actuators::WRENCH_AXES[self.index()]
    }
}

/// A value for every wrench axis (one number) or per axis (a table `{ X = .., N = .. }`,
/// axes left out have none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PerAxis {
    /// The same value on every axis.
    All(f64),
    /// Per axis, in the order `X Y Z K M N`.
    Axes([Option<f64>; 6]),
}

impl PerAxis {
    /// The value for `axis`.
    pub fn get(&self, axis: WrenchAxisName) -> Option<f64> {
        match self {
            PerAxis::All(v) => Some(*v),
            PerAxis::Axes(a) => a[axis.index()],
        }
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct AxisTable {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    X: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    Y: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    Z: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    K: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    M: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    N: Option<f64>,
}

impl Serialize for PerAxis {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            PerAxis::All(v) => s.serialize_f64(*v),
            PerAxis::Axes([x, y, z, k, m, n]) => AxisTable {
                X: *x,
                Y: *y,
                Z: *z,
                K: *k,
                M: *m,
                N: *n,
            }
            .serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for PerAxis {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = PerAxis;
            fn expecting(&self, f: &mut core::fmt::Formatter) -> core::fmt::Result {
                f.write_str("a number, or a table of the axes X, Y, Z, K, M, N")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<PerAxis, E> {
                Ok(PerAxis::All(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<PerAxis, E> {
                Ok(PerAxis::All(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<PerAxis, E> {
                Ok(PerAxis::All(v as f64))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<PerAxis, A::Error> {
                let t = AxisTable::deserialize(serde::de::value::MapAccessDeserializer::new(map))?;
                Ok(PerAxis::Axes([t.X, t.Y, t.Z, t.K, t.M, t.N]))
            }
        }
        d.deserialize_any(V)
    }
}

/// Prolate spheroid hull.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spheroid {
    /// Length `L = 2a`, m.
    pub length_m: f64,
    /// Diameter `D = 2b`, m.
    pub diameter_m: f64,
}

/// Inertia about the CG in body axes, kg m^2: `I = [[Ixx, -Ixy, -Ixz], [-Ixy, Iyy, -Iyz],
/// [-Ixz, -Iyz, Izz]]` (products of inertia `Ixy = ∫ x y dm`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct Inertia {
    /// Roll moment of inertia.
    pub Ixx: f64,
    /// Pitch moment of inertia.
    pub Iyy: f64,
    /// Yaw moment of inertia.
    pub Izz: f64,
    /// Product of inertia.
    #[serde(default)]
    pub Ixy: f64,
    /// Product of inertia.
    #[serde(default)]
    pub Ixz: f64,
    /// Product of inertia.
    #[serde(default)]
    pub Iyz: f64,
}

/// Added mass: SNAME diagonal derivatives, or Lamb's spheroid method, or a full matrix.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct AddedMassParams {
    /// Surge added mass, kg (<= 0).
    #[serde(default)]
    pub X_udot: f64,
    /// Sway added mass, kg (<= 0).
    #[serde(default)]
    pub Y_vdot: f64,
    /// Heave added mass, kg (<= 0).
    #[serde(default)]
    pub Z_wdot: f64,
    /// Roll added inertia, kg m^2 (<= 0).
    #[serde(default)]
    pub K_pdot: f64,
    /// Pitch added inertia, kg m^2 (<= 0).
    #[serde(default)]
    pub M_qdot: f64,
    /// Yaw added inertia, kg m^2 (<= 0).
    #[serde(default)]
    pub N_rdot: f64,
    /// Lamb's k-factors of the `spheroid` (Fossen 2021, sec. 8.4.2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lamb_spheroid: Option<LambSpheroid>,
    /// The full added-mass matrix `M_A` (positive-definite form, kg, kg m, kg m^2), symmetric.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub matrix: Option<[[f64; 6]; 6]>,
    /// Remove the Munk moments from `C_A` (see [`crate::hydro::MUNK_ENTRIES`]).
    #[serde(default)]
    pub drop_munk_moments: bool,
}

/// Lamb's method: `M_A = diag(k1 m, k2 m, k2 m, r44 Ixx, k' Iyy, k' Iyy)` of the displaced
/// spheroid of water.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LambSpheroid {
    /// Roll added inertia as a fraction of `Ixx`, -.
    pub r44: f64,
}

/// A degree of freedom, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Dof {
    /// x, u.
    Surge,
    /// y, v.
    Sway,
    /// z, w.
    Heave,
    /// phi, p.
    Roll,
    /// theta, q.
    Pitch,
    /// psi, r.
    Yaw,
}

/// Damping. The linear part is given as derivatives (`linear`) or as Fossen's time constants
/// and damping ratios (`time_constants`), not both.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DampingParams {
    /// Linear damping derivatives.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub linear: Option<LinearDamping>,
    /// Linear damping from time constants (Fossen's `Dmtrx`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_constants: Option<TimeConstants>,
    /// Linear damping of `decay_dofs` scales with `exp(-decay_rate_spm U_r)`, s/m.
    #[serde(default)]
    pub decay_rate_spm: f64,
    /// Degrees of freedom whose linear damping decays with speed.
    #[serde(default)]
    pub decay_dofs: Vec<Dof>,
    /// Quadratic damping derivatives.
    #[serde(default)]
    pub quadratic: QuadraticDamping,
    /// Cross-flow drag integral (slender bodies).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crossflow: Option<CrossflowParams>,
    /// Hull lift and drag as a wing (Fossen's REMUS 100).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hull_lift_drag: Option<HullLiftDragParams>,
}

/// Linear damping derivatives (SNAME, <= 0 on the diagonal), N s/m, N s, N m s.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct LinearDamping {
    /// Surge.
    #[serde(default)]
    pub X_u: f64,
    /// Sway.
    #[serde(default)]
    pub Y_v: f64,
    /// Heave.
    #[serde(default)]
    pub Z_w: f64,
    /// Roll.
    #[serde(default)]
    pub K_p: f64,
    /// Pitch.
    #[serde(default)]
    pub M_q: f64,
    /// Yaw.
    #[serde(default)]
    pub N_r: f64,
    /// Sway force from yaw rate.
    #[serde(default)]
    pub Y_r: f64,
    /// Yaw moment from sway.
    #[serde(default)]
    pub N_v: f64,
    /// Heave force from pitch rate.
    #[serde(default)]
    pub Z_q: f64,
    /// Pitch moment from heave.
    #[serde(default)]
    pub M_w: f64,
}

/// Linear damping from time constants: `D = diag(M11/T_surge, M22/T_sway, M33/T_heave,
/// 2 zeta_roll w_roll M44, 2 zeta_pitch w_pitch M55, M66/T_yaw)` with `M = M_RB + M_A` and
/// `w = sqrt(W (z_g - z_b) / M_ii)` (Fossen's REMUS 100).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct TimeConstants {
    /// Surge time constant, s.
    pub T_surge: f64,
    /// Sway time constant, s.
    pub T_sway: f64,
    /// Heave time constant, s.
    pub T_heave: f64,
    /// Roll damping ratio, -.
    pub zeta_roll: f64,
    /// Pitch damping ratio, -.
    pub zeta_pitch: f64,
    /// Yaw time constant, s.
    pub T_yaw: f64,
}

/// Quadratic damping derivatives `X_{|u|u}` ... (SNAME, <= 0), N s^2/m^2, N m s^2.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct QuadraticDamping {
    /// `X_{|u|u}`.
    #[serde(default)]
    pub X_uu: f64,
    /// `Y_{|v|v}`.
    #[serde(default)]
    pub Y_vv: f64,
    /// `Z_{|w|w}`.
    #[serde(default)]
    pub Z_ww: f64,
    /// `K_{|p|p}`.
    #[serde(default)]
    pub K_pp: f64,
    /// `M_{|q|q}`.
    #[serde(default)]
    pub M_qq: f64,
    /// `N_{|r|r}`.
    #[serde(default)]
    pub N_rr: f64,
}

/// Cross-flow drag (see [`crate::hydro::Crossflow`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrossflowParams {
    /// Hull length, m.
    pub length_m: f64,
    /// Sectional height (sway flow), m.
    pub height_m: f64,
    /// Sectional width (heave flow), m; defaults to `height_m`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width_m: Option<f64>,
    /// 2-D drag coefficient, -.
    pub cd_2d: f64,
    /// Number of strips.
    #[serde(default = "default_strips")]
    pub strips: usize,
    /// Also in the vertical plane (heave/pitch).
    #[serde(default)]
    pub vertical: bool,
}

/// Hull lift and drag (see [`crate::hydro::HullLiftDrag`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct HullLiftDragParams {
    /// Planform area, m^2.
    pub area_m2: f64,
    /// Span (hull diameter), m.
    pub span_m: f64,
    /// Zero-lift drag coefficient on `area_m2`, -.
    pub CD_0: f64,
    /// Oswald efficiency, -.
    #[serde(default = "default_oswald")]
    pub oswald: f64,
}

/// A propeller or thruster (see [`crate::actuators::Thruster`]). Reverse coefficients
/// default to the forward ones.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct ThrusterParams {
    /// Input column name (e.g. `n`, `thr1`).
    pub name: String,
    /// Position from the body origin, m.
    #[serde(default)]
    pub position_m: [f64; 3],
    /// Thrust direction for positive shaft speed (normalised on load).
    pub direction: [f64; 3],
    /// `T_nn` forward, N/(rev/s)^2.
    pub T_nn_forward: f64,
    /// `T_nn` reverse, N/(rev/s)^2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub T_nn_reverse: Option<f64>,
    /// `T_nu` forward, N/((rev/s)(m/s)).
    #[serde(default)]
    pub T_nu_forward: f64,
    /// `T_nu` reverse, N/((rev/s)(m/s)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub T_nu_reverse: Option<f64>,
    /// `Q_nn` forward (torque on the hull about the direction), N m/(rev/s)^2.
    #[serde(default)]
    pub Q_nn_forward: f64,
    /// `Q_nn` reverse.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub Q_nn_reverse: Option<f64>,
    /// `Q_nu` forward, N m/((rev/s)(m/s)).
    #[serde(default)]
    pub Q_nu_forward: f64,
    /// `Q_nu` reverse.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub Q_nu_reverse: Option<f64>,
    /// Wake fraction `w`, -.
    #[serde(default)]
    pub wake_fraction: f64,
    /// Speed of the advance term.
    #[serde(default)]
    pub advance_speed: AdvanceSpeed,
    /// Shaft speed limit, rev/s.
    pub n_max_rps: f64,
    /// Lag time constant, s.
    pub time_constant_s: f64,
    /// Shaft acceleration limit, rev/s^2 (none if absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_limit_rps2: Option<f64>,
}

/// A control surface (see [`crate::actuators::Fin`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct FinParams {
    /// Input column name (e.g. `delta_r`, `delta_s`, `fin1`).
    pub name: String,
    /// Centre of pressure from the body origin, m.
    pub position_m: [f64; 3],
    /// Hinge axis (normalised on load); positive deflection is a right-hand rotation about it.
    pub hinge_axis: [f64; 3],
    /// Area, m^2.
    pub area_m2: f64,
    /// Lift slope, 1/rad.
    pub CL_delta: f64,
    /// Deflection drag `CD_delta2 delta^2`, 1/rad^2.
    #[serde(default)]
    pub CD_delta2: f64,
    /// Deflection limit, rad.
    pub delta_max_rad: f64,
    /// Lag time constant, s.
    pub time_constant_s: f64,
    /// Rate limit, rad/s (none if absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_limit_radps: Option<f64>,
}

impl VehicleParams {
    /// Input names in input-vector order: thrusters, then fins; or the wrench axes of a
    /// wrench-commanded vehicle (`X Y Z K M N`, [`InputsParams`]).
    pub fn input_names(&self) -> Vec<&str> {
        if let Some(axes) = self.inputs.wrench_axes() {
            return axes.iter().map(|a| a.name()).collect();
        }
        self.thrusters
            .iter()
            .map(|t| t.name.as_str())
            .chain(self.fins.iter().map(|f| f.name.as_str()))
            .collect()
    }

    /// Position of the input `name` in the input vector.
    pub fn input_index(&self, name: &str) -> Option<usize> {
        self.input_names().iter().position(|n| *n == name)
    }
}
