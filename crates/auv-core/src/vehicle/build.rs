//! [`Vehicle::new`]: vehicle file parameters to the model, with checks that name the field.

use alloc::string::String;
use alloc::vec::Vec;

use super::params::{Dof, VehicleParams};
use super::{Vehicle, VehicleParts};
use crate::actuators::{Actuator, Fin, MAX_ACTUATORS, Thruster, WrenchAxis};
use crate::error::Error;
use crate::hydro::{Crossflow, Damping, HullLiftDrag, lamb_k_factors};
use crate::restoring::Restoring;
use crate::rigid_body::{Mat6, rigid_body_mass_matrix, spheroid_mass_inertia};

fn finite(field: &'static str, v: f64) -> Result<f64, Error> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(Error::NotFinite { field })
    }
}

fn positive(field: &'static str, v: f64) -> Result<f64, Error> {
    finite(field, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(Error::InvalidParameter {
            field,
            value: v,
            expected: "> 0",
        })
    }
}

/// A SNAME damping derivative: must be `<= 0`; returns the drag coefficient `-v >= 0`.
fn derivative(field: &'static str, v: f64) -> Result<f64, Error> {
    finite(field, v)?;
    if v <= 0.0 {
        Ok(-v)
    } else {
        Err(Error::NotDissipative {
            field,
            expected: "SNAME damping derivative <= 0",
        })
    }
}

fn finite3(field: &'static str, v: &[f64; 3]) -> Result<[f64; 3], Error> {
    for x in v {
        finite(field, *x)?;
    }
    Ok(*v)
}

struct Act {
    group: &'static str,
    index: usize,
}

impl Act {
    fn check(
        &self,
        field: &'static str,
        v: f64,
        ok: bool,
        expected: &'static str,
    ) -> Result<f64, Error> {
        if v.is_finite() && ok {
            Ok(v)
        } else {
            Err(Error::InvalidActuatorParameter {
                group: self.group,
                index: self.index,
                field,
                value: v,
                expected: if v.is_finite() {
                    expected
                } else {
                    "a finite number"
                },
            })
        }
    }
    fn finite(&self, field: &'static str, v: f64) -> Result<f64, Error> {
        self.check(field, v, true, "a finite number")
    }
    fn positive(&self, field: &'static str, v: f64) -> Result<f64, Error> {
        self.check(field, v, v > 0.0, "> 0")
    }
    fn unit(&self, field: &'static str, v: &[f64; 3]) -> Result<[f64; 3], Error> {
        for x in v {
            self.finite(field, *x)?;
        }
        let n = libm::sqrt(v.iter().map(|x| x * x).sum());
        self.check(field, n, n > 0.0, "a non-zero vector")?;
        Ok(v.map(|x| x / n))
    }
    fn vec3(&self, field: &'static str, v: &[f64; 3]) -> Result<[f64; 3], Error> {
        for x in v {
            self.finite(field, *x)?;
        }
        Ok(*v)
    }
}

fn dof_index(d: Dof) -> usize {
    match d {
        Dof::Surge => 0,
        Dof::Sway => 1,
        Dof::Heave => 2,
        Dof::Roll => 3,
        Dof::Pitch => 4,
        Dof::Yaw => 5,
    }
}

/// Smallest eigenvalue of the symmetric part of `d` (`D + D^T` is PSD iff it is >= 0); NaN
/// when `D + D^T` overflows or its eigen-iteration does not converge in 10,800 sweeps
/// (nalgebra's `SymmetricEigen::new` iterates forever on a non-finite matrix).
fn min_sym_eigenvalue(d: &Mat6<f64>) -> f64 {
    let s = nalgebra::Matrix6::from_fn(|i, j| d[i][j] + d[j][i]);
    if s.iter().any(|v| !v.is_finite()) {
        return f64::NAN;
    }
    nalgebra::linalg::SymmetricEigen::try_new(s, f64::EPSILON, 300 * 36).map_or(f64::NAN, |e| {
        e.eigenvalues.iter().fold(f64::INFINITY, |a, v| a.min(*v))
    })
}

impl Vehicle {
    /// Builds the model from vehicle-file parameters. Checks (each error names the field):
    /// all numbers finite; mass and inertia given (or a spheroid); `M = M_RB + M_A` symmetric
    /// positive definite (Cholesky); damping dissipative (SNAME derivatives `<= 0`,
    /// `D_l + D_l^T` positive semi-definite, drag coefficients `>= 0`); at most
    /// [`MAX_ACTUATORS`] actuators; limits and time constants positive.
    pub fn new(p: &VehicleParams) -> Result<Vehicle, Error> {
        let rho = positive("rho_kgpm3", p.rho_kgpm3)?;
        let g = positive("g_mps2", p.g_mps2)?;
        let sph = match &p.spheroid {
            Some(s) => {
                let l = positive("spheroid.length_m", s.length_m)?;
                let d = positive("spheroid.diameter_m", s.diameter_m)?;
                if d >= l {
                    return Err(Error::InvalidParameter {
                        field: "spheroid.diameter_m",
                        value: d,
                        expected: "< spheroid.length_m (prolate spheroid)",
                    });
                }
                Some((l, d, spheroid_mass_inertia(l, d, rho)))
            }
            None => None,
        };
        let m = match (p.mass_kg, &sph) {
            (Some(m), _) => positive("mass_kg", m)?,
            (None, Some((_, _, (m, _)))) => *m,
            (None, None) => return Err(Error::MissingParameter { field: "mass_kg" }),
        };
        let inertia = match (&p.inertia_kgm2, &sph) {
            (Some(i), _) => {
                for (f, v) in [
                    ("inertia_kgm2.Ixx", i.Ixx),
                    ("inertia_kgm2.Iyy", i.Iyy),
                    ("inertia_kgm2.Izz", i.Izz),
                    ("inertia_kgm2.Ixy", i.Ixy),
                    ("inertia_kgm2.Ixz", i.Ixz),
                    ("inertia_kgm2.Iyz", i.Iyz),
                ] {
                    finite(f, v)?;
                }
                [
                    [i.Ixx, -i.Ixy, -i.Ixz],
                    [-i.Ixy, i.Iyy, -i.Iyz],
                    [-i.Ixz, -i.Iyz, i.Izz],
                ]
            }
            (None, Some((_, _, (ms, i)))) => {
                // The spheroid's inertia scaled to the rigid-body mass.
                let k = m / ms;
                [
                    [i[0] * k, 0.0, 0.0],
                    [0.0, i[1] * k, 0.0],
                    [0.0, 0.0, i[2] * k],
                ]
            }
            (None, None) => {
                return Err(Error::MissingParameter {
                    field: "inertia_kgm2",
                });
            }
        };
        let r_g = finite3("r_g_m", &p.r_g_m)?;
        let r_b = finite3("r_b_m", &p.r_b_m)?;
        let weight = match p.weight_n {
            Some(w) => positive("weight_n", w)?,
            None => m * g,
        };
        let buoyancy = match (p.buoyancy_n, p.displaced_volume_m3, &sph) {
            (Some(b), Some(_), _) => {
                finite("buoyancy_n", b)?;
                return Err(Error::ConflictingParameters {
                    first: "buoyancy_n",
                    second: "displaced_volume_m3",
                });
            }
            (Some(b), None, _) => positive("buoyancy_n", b)?,
            (None, Some(v), _) => rho * g * positive("displaced_volume_m3", v)?,
            (None, None, Some((_, _, (ms, _)))) => ms * g,
            (None, None, None) => weight,
        };
        let m_rb = rigid_body_mass_matrix(m, &r_g, &inertia);

        // Added mass.
        let am = &p.added_mass;
        let diag = [
            ("added_mass.X_udot", am.X_udot),
            ("added_mass.Y_vdot", am.Y_vdot),
            ("added_mass.Z_wdot", am.Z_wdot),
            ("added_mass.K_pdot", am.K_pdot),
            ("added_mass.M_qdot", am.M_qdot),
            ("added_mass.N_rdot", am.N_rdot),
        ];
        let mut m_a = [[0.0; 6]; 6];
        for (i, (f, v)) in diag.iter().enumerate() {
            finite(f, *v)?;
            if *v > 0.0 {
                return Err(Error::InvalidParameter {
                    field: f,
                    value: *v,
                    expected: "<= 0 (SNAME added mass)",
                });
            }
            m_a[i][i] = -v;
        }
        let any_diag = diag.iter().any(|(_, v)| *v != 0.0);
        if let Some(lamb) = &am.lamb_spheroid {
            let Some((l, d, (ms, is))) = &sph else {
                return Err(Error::MissingParameter { field: "spheroid" });
            };
            if any_diag {
                return Err(Error::ConflictingParameters {
                    first: "added_mass.lamb_spheroid",
                    second: "added_mass.X_udot",
                });
            }
            if am.matrix.is_some() {
                return Err(Error::ConflictingParameters {
                    first: "added_mass.lamb_spheroid",
                    second: "added_mass.matrix",
                });
            }
            let r44 = finite("added_mass.lamb_spheroid.r44", lamb.r44)?;
            if r44 < 0.0 {
                return Err(Error::InvalidParameter {
                    field: "added_mass.lamb_spheroid.r44",
                    value: r44,
                    expected: ">= 0",
                });
            }
            let (k1, k2, kp) = lamb_k_factors(*l, *d);
            let dd = [
                k1 * ms,
                k2 * ms,
                k2 * ms,
                r44 * is[0],
                kp * is[1],
                kp * is[1],
            ];
            for i in 0..6 {
                m_a[i][i] = dd[i];
            }
        }
        if let Some(mat) = &am.matrix {
            if any_diag {
                return Err(Error::ConflictingParameters {
                    first: "added_mass.matrix",
                    second: "added_mass.X_udot",
                });
            }
            for row in mat {
                for v in row {
                    finite("added_mass.matrix", *v)?;
                }
            }
            m_a = *mat;
            for i in 0..6 {
                for j in (i + 1)..6 {
                    let s = mat[i][j].abs().max(mat[j][i].abs()).max(1e-300);
                    if (mat[i][j] - mat[j][i]).abs() > 1e-9 * s {
                        return Err(Error::NotSymmetric {
                            matrix: "added_mass.matrix",
                            row: i,
                            col: j,
                        });
                    }
                }
            }
        }

        // M (needed by the time-constant damping); its checks are repeated in from_parts.
        let m_tot: Mat6<f64> =
            core::array::from_fn(|i| core::array::from_fn(|j| m_rb[i][j] + m_a[i][j]));
        if nalgebra::linalg::Cholesky::new(nalgebra::Matrix6::from_fn(|i, j| m_tot[i][j])).is_none()
        {
            return Err(Error::NotPositiveDefinite { matrix: "M" });
        }

        // Damping.
        let dp = &p.damping;
        let mut lin = [[0.0; 6]; 6];
        match (&dp.linear, &dp.time_constants) {
            (Some(_), Some(_)) => {
                return Err(Error::ConflictingParameters {
                    first: "damping.linear",
                    second: "damping.time_constants",
                });
            }
            (Some(l), None) => {
                let d = &mut lin;
                d[0][0] = derivative("damping.linear.X_u", l.X_u)?;
                d[1][1] = derivative("damping.linear.Y_v", l.Y_v)?;
                d[2][2] = derivative("damping.linear.Z_w", l.Z_w)?;
                d[3][3] = derivative("damping.linear.K_p", l.K_p)?;
                d[4][4] = derivative("damping.linear.M_q", l.M_q)?;
                d[5][5] = derivative("damping.linear.N_r", l.N_r)?;
                d[1][5] = -finite("damping.linear.Y_r", l.Y_r)?;
                d[5][1] = -finite("damping.linear.N_v", l.N_v)?;
                d[2][4] = -finite("damping.linear.Z_q", l.Z_q)?;
                d[4][2] = -finite("damping.linear.M_w", l.M_w)?;
            }
            (None, Some(t)) => {
                let bg = weight * (r_g[2] - r_b[2]);
                let omega = |mii: f64, field: &'static str| -> Result<f64, Error> {
                    if bg > 0.0 {
                        Ok(libm::sqrt(bg / mii))
                    } else {
                        Err(Error::InvalidParameter {
                            field,
                            value: r_g[2] - r_b[2],
                            expected: "z_g - z_b > 0 (metacentric restoring) for a damping ratio",
                        })
                    }
                };
                let d = &mut lin;
                d[0][0] = m_tot[0][0] / positive("damping.time_constants.T_surge", t.T_surge)?;
                d[1][1] = m_tot[1][1] / positive("damping.time_constants.T_sway", t.T_sway)?;
                d[2][2] = m_tot[2][2] / positive("damping.time_constants.T_heave", t.T_heave)?;
                let ratio = |field: &'static str, z: f64| -> Result<f64, Error> {
                    if finite(field, z)? >= 0.0 {
                        Ok(z)
                    } else {
                        Err(Error::NotDissipative {
                            field,
                            expected: "damping ratio >= 0",
                        })
                    }
                };
                let zr = ratio("damping.time_constants.zeta_roll", t.zeta_roll)?;
                let zp = ratio("damping.time_constants.zeta_pitch", t.zeta_pitch)?;
                if zr > 0.0 {
                    d[3][3] = 2.0
                        * zr
                        * omega(m_tot[3][3], "damping.time_constants.zeta_roll")?
                        * m_tot[3][3];
                }
                if zp > 0.0 {
                    d[4][4] = 2.0
                        * zp
                        * omega(m_tot[4][4], "damping.time_constants.zeta_pitch")?
                        * m_tot[4][4];
                }
                d[5][5] = m_tot[5][5] / positive("damping.time_constants.T_yaw", t.T_yaw)?;
            }
            (None, None) => {}
        }
        let scale = (0..6).fold(0.0_f64, |a, i| a.max(lin[i][i]));
        if !(min_sym_eigenvalue(&lin) >= -1e-12 * scale.max(1e-300)) {
            return Err(Error::NotDissipative {
                field: "damping.linear",
                expected: "D + D^T positive semi-definite",
            });
        }
        let rate = finite("damping.decay_rate_spm", dp.decay_rate_spm)?;
        if rate < 0.0 {
            return Err(Error::InvalidParameter {
                field: "damping.decay_rate_spm",
                value: rate,
                expected: ">= 0",
            });
        }
        let mut decay_dofs = [false; 6];
        for d in &dp.decay_dofs {
            decay_dofs[dof_index(*d)] = true;
        }
        let q = &dp.quadratic;
        let quadratic = [
            derivative("damping.quadratic.X_uu", q.X_uu)?,
            derivative("damping.quadratic.Y_vv", q.Y_vv)?,
            derivative("damping.quadratic.Z_ww", q.Z_ww)?,
            derivative("damping.quadratic.K_pp", q.K_pp)?,
            derivative("damping.quadratic.M_qq", q.M_qq)?,
            derivative("damping.quadratic.N_rr", q.N_rr)?,
        ];
        let mut crossflow = None;
        if let Some(c) = &dp.crossflow {
            let height = positive("damping.crossflow.height_m", c.height_m)?;
            let cd = finite("damping.crossflow.cd_2d", c.cd_2d)?;
            if cd < 0.0 {
                return Err(Error::NotDissipative {
                    field: "damping.crossflow.cd_2d",
                    expected: "cd_2d >= 0",
                });
            }
            if c.strips == 0 {
                return Err(Error::InvalidParameter {
                    field: "damping.crossflow.strips",
                    value: 0.0,
                    expected: ">= 1",
                });
            }
            crossflow = Some(Crossflow {
                length_m: positive("damping.crossflow.length_m", c.length_m)?,
                height_m: height,
                width_m: positive("damping.crossflow.width_m", c.width_m.unwrap_or(height))?,
                cd_2d: cd,
                strips: c.strips,
                vertical: c.vertical,
            });
        }
        let mut hull = None;
        if let Some(h) = &dp.hull_lift_drag {
            let cd0 = finite("damping.hull_lift_drag.CD_0", h.CD_0)?;
            if cd0 < 0.0 {
                return Err(Error::NotDissipative {
                    field: "damping.hull_lift_drag.CD_0",
                    expected: "CD_0 >= 0",
                });
            }
            let hl = HullLiftDrag {
                area_m2: positive("damping.hull_lift_drag.area_m2", h.area_m2)?,
                span_m: positive("damping.hull_lift_drag.span_m", h.span_m)?,
                cd_0: cd0,
                oswald: positive("damping.hull_lift_drag.oswald", h.oswald)?,
            };
            hull = Some(hl);
        }
        let damping = Damping::new(lin, rate, decay_dofs, quadratic, crossflow, hull);

        // Actuators.
        let acts = match p.inputs.wrench_axes() {
            Some(axes) => wrench_actuators(p, &axes)?,
            None => actuators(p)?,
        };

        let mut v = Vehicle::from_parts(VehicleParts {
            m_rb,
            m_a,
            drop_munk_moments: am.drop_munk_moments,
            damping,
            restoring: Restoring {
                weight_n: weight,
                buoyancy_n: buoyancy,
                r_g,
                r_b,
            },
            rho_kgpm3: rho,
            actuators: &acts,
        })?;
        v.names = p.input_names().into_iter().map(String::from).collect();
        Ok(v)
    }
}

/// Field paths of the per-axis wrench settings, in axis order (errors name them).
const WRENCH_TC_FIELDS: [&str; 6] = [
    "inputs.time_constant_s.X",
    "inputs.time_constant_s.Y",
    "inputs.time_constant_s.Z",
    "inputs.time_constant_s.K",
    "inputs.time_constant_s.M",
    "inputs.time_constant_s.N",
];
const WRENCH_LIMIT_FIELDS: [&str; 6] = [
    "inputs.limit.X",
    "inputs.limit.Y",
    "inputs.limit.Z",
    "inputs.limit.K",
    "inputs.limit.M",
    "inputs.limit.N",
];

/// The wrench axes of a wrench-commanded vehicle (`[inputs] kind = "wrench"`): each axis
/// once, time constants and limits positive, per-axis settings only for commanded axes, no
/// thrusters or fins.
fn wrench_actuators(
    p: &VehicleParams,
    axes: &[super::params::WrenchAxisName],
) -> Result<Vec<Actuator>, Error> {
    use super::params::PerAxis;
    if !p.thrusters.is_empty() || !p.fins.is_empty() {
        return Err(Error::InvalidSetting {
            field: "inputs.kind",
            problem: "a wrench-commanded vehicle (kind = \"wrench\") has no thrusters or fins: \
                      remove its [[thrusters]] and [[fins]], or the [inputs] table",
        });
    }
    if axes.is_empty() {
        return Err(Error::InvalidSetting {
            field: "inputs.axes",
            problem: "lists no axis (give some of X, Y, Z, K, M, N, or leave it out for all six)",
        });
    }
    for (k, a) in axes.iter().enumerate() {
        if axes[..k].contains(a) {
            return Err(Error::InvalidSetting {
                field: "inputs.axes",
                problem: "lists an axis twice",
            });
        }
    }
    // A per-axis setting for an axis that is not commanded is a mistake in the file.
    for (set, fields) in [
        (&p.inputs.time_constant_s, &WRENCH_TC_FIELDS),
        (&p.inputs.limit, &WRENCH_LIMIT_FIELDS),
    ] {
        if let Some(PerAxis::Axes(v)) = set {
            for (i, x) in v.iter().enumerate() {
                if x.is_some() && !axes.iter().any(|a| a.index() == i) {
                    return Err(Error::InvalidSetting {
                        field: fields[i],
                        problem: "sets an axis that inputs.axes does not list",
                    });
                }
            }
        }
    }
    let one =
        |set: &Option<PerAxis>, a: super::params::WrenchAxisName, field: &'static str| match set
            .as_ref()
            .and_then(|s| s.get(a))
        {
            Some(v) => positive(field, v).map(Some),
            None => Ok(None),
        };
    axes.iter()
        .map(|&a| {
            let i = a.index();
            Ok(Actuator::Wrench(WrenchAxis {
                axis: i,
                time_constant_s: one(&p.inputs.time_constant_s, a, WRENCH_TC_FIELDS[i])?,
                limit: one(&p.inputs.limit, a, WRENCH_LIMIT_FIELDS[i])?.unwrap_or(f64::INFINITY),
            }))
        })
        .collect()
}

/// The thrusters and fins of a vehicle file, checked (each error names the actuator).
fn actuators(p: &VehicleParams) -> Result<Vec<Actuator>, Error> {
    {
        if p.inputs != Default::default() {
            let field = if p.inputs.axes.is_some() {
                "inputs.axes"
            } else if p.inputs.time_constant_s.is_some() {
                "inputs.time_constant_s"
            } else {
                "inputs.limit"
            };
            return Err(Error::InvalidSetting {
                field,
                problem: "is a setting of a wrench-commanded vehicle: add kind = \"wrench\" to \
                          [inputs] (the inputs are then X Y Z K M N in place of thrusters and fins)",
            });
        }
        let count = p.thrusters.len() + p.fins.len();
        if count > MAX_ACTUATORS {
            return Err(Error::TooManyActuators {
                count,
                max: MAX_ACTUATORS,
            });
        }
        let mut acts: Vec<Actuator> = Vec::with_capacity(count);
        for (index, t) in p.thrusters.iter().enumerate() {
            let c = Act {
                group: "thrusters",
                index,
            };
            let fwd = |v: Option<f64>, d: f64| v.unwrap_or(d);
            acts.push(Actuator::Thruster(Thruster {
                position_m: c.vec3("position_m", &t.position_m)?,
                direction: c.unit("direction", &t.direction)?,
                t_nn_forward: c.finite("T_nn_forward", t.T_nn_forward)?,
                t_nn_reverse: c.finite("T_nn_reverse", fwd(t.T_nn_reverse, t.T_nn_forward))?,
                t_nu_forward: c.finite("T_nu_forward", t.T_nu_forward)?,
                t_nu_reverse: c.finite("T_nu_reverse", fwd(t.T_nu_reverse, t.T_nu_forward))?,
                q_nn_forward: c.finite("Q_nn_forward", t.Q_nn_forward)?,
                q_nn_reverse: c.finite("Q_nn_reverse", fwd(t.Q_nn_reverse, t.Q_nn_forward))?,
                q_nu_forward: c.finite("Q_nu_forward", t.Q_nu_forward)?,
                q_nu_reverse: c.finite("Q_nu_reverse", fwd(t.Q_nu_reverse, t.Q_nu_forward))?,
                wake_fraction: c.check(
                    "wake_fraction",
                    t.wake_fraction,
                    t.wake_fraction < 1.0,
                    "< 1",
                )?,
                advance_speed: t.advance_speed,
                n_max_rps: c.positive("n_max_rps", t.n_max_rps)?,
                time_constant_s: c.positive("time_constant_s", t.time_constant_s)?,
                rate_limit: match t.rate_limit_rps2 {
                    Some(r) => c.positive("rate_limit_rps2", r)?,
                    None => f64::INFINITY,
                },
            }));
        }
        for (index, f) in p.fins.iter().enumerate() {
            let c = Act {
                group: "fins",
                index,
            };
            let hinge = c.unit("hinge_axis", &f.hinge_axis)?;
            acts.push(Actuator::Fin(Fin {
                position_m: c.vec3("position_m", &f.position_m)?,
                hinge_axis: hinge,
                lift_direction: Fin::lift_direction_of(&hinge),
                area_m2: c.check("area_m2", f.area_m2, f.area_m2 >= 0.0, ">= 0")?,
                cl_delta: c.finite("CL_delta", f.CL_delta)?,
                cd_delta2: c.check("CD_delta2", f.CD_delta2, f.CD_delta2 >= 0.0, ">= 0 (drag)")?,
                delta_max_rad: c.positive("delta_max_rad", f.delta_max_rad)?,
                time_constant_s: c.positive("time_constant_s", f.time_constant_s)?,
                rate_limit: match f.rate_limit_radps {
                    Some(r) => c.positive("rate_limit_radps", r)?,
                    None => f64::INFINITY,
                },
            }));
        }
        Ok(acts)
    }
}
