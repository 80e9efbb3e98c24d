//! Frames: ROS REP 103 (world ENU: x east, y north, z up; body FLU: x forward, y left, z up)
//! to SNAME (world NED: x north, y east, z down; body FRD: x forward, y right, z down).
//!
//! `ned_from_enu = [[0,1,0],[1,0,0],[0,0,-1]]` and `flu_from_frd = diag(1,-1,-1)`, so a body
//! orientation `enu_from_flu` (what a ROS quaternion holds) becomes
//! `ned_from_frd = ned_from_enu * enu_from_flu * flu_from_frd`, whose ZYX Euler angles are
//! `phi theta psi`.

/// A world vector in ENU as NED.
pub fn ned_from_enu(v: [f64; 3]) -> [f64; 3] {
    [v[1], v[0], -v[2]]
}

/// A body vector in FLU as FRD.
pub fn frd_from_flu(v: [f64; 3]) -> [f64; 3] {
    [v[0], -v[1], -v[2]]
}

/// The rotation matrix of a unit quaternion `(x, y, z, w)` (normalised here); NaN when the
/// quaternion is zero or not finite.
pub fn matrix_of_quaternion(q: [f64; 4]) -> [[f64; 3]; 3] {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if !(n > 0.0 && n.is_finite()) {
        return [[f64::NAN; 3]; 3];
    }
    let [x, y, z, w] = q.map(|c| c / n);
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - z * w),
            2.0 * (x * z + y * w),
        ],
        [
            2.0 * (x * y + z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - x * w),
        ],
        [
            2.0 * (x * z - y * w),
            2.0 * (y * z + x * w),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

/// `Rz(yaw) Ry(pitch) Rx(roll)`: the rotation of ZYX Euler angles about a frame's own axes.
pub fn matrix_of_euler(roll: f64, pitch: f64, yaw: f64) -> [[f64; 3]; 3] {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

/// ZYX Euler angles `(phi, theta, psi)` of a rotation matrix `ned_from_body`; `psi` in
/// `(-pi, pi]` (unwrap the series), `theta` in `[-pi/2, pi/2]`.
pub fn euler_of_matrix(r: &[[f64; 3]; 3]) -> [f64; 3] {
    let phi = r[2][1].atan2(r[2][2]);
    let theta = -(r[2][0].clamp(-1.0, 1.0)).asin();
    let psi = r[1][0].atan2(r[0][0]);
    [phi, theta, psi]
}

/// `ned_from_frd` from `enu_from_flu`.
pub fn ned_frd_from_enu_flu(r: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    // Rows: NED x = ENU y, NED y = ENU x, NED z = -ENU z; columns: FRD y = -FLU y, z = -z.
    let rows = [r[1], r[0], r[2].map(|v| -v)];
    rows.map(|row| [row[0], -row[1], -row[2]])
}

/// A world (NED) vector in the body frame of ZYX Euler angles: `ned_from_body^T v`.
pub fn body_from_ned(euler: [f64; 3], v: [f64; 3]) -> [f64; 3] {
    let r = matrix_of_euler(euler[0], euler[1], euler[2]);
    [
        r[0][0] * v[0] + r[1][0] * v[1] + r[2][0] * v[2],
        r[0][1] * v[0] + r[1][1] * v[1] + r[2][1] * v[2],
        r[0][2] * v[0] + r[1][2] * v[1] + r[2][2] * v[2],
    ]
}

/// A REP 103 scalar along a SNAME axis as SNAME: `z` and body `v w q r Y Z M N` and pitch
/// change sign, an ENU yaw (counter-clockwise from east) becomes the heading from north.
pub fn scalar_from_rep103(column: &str, v: f64) -> f64 {
    match column {
        "z" | "theta" | "v" | "w" | "q" | "r" | "Y" | "Z" | "M" | "N" => -v,
        "psi" => std::f64::consts::FRAC_PI_2 - v,
        _ => v,
    }
}

/// Unwraps an angle series in place: each step between valid samples is taken in
/// `(-pi, pi]`; NaN stays NaN. The whole turns are counted in one division, not a loop of
/// `2 pi` steps, so a garbage angle (1e308 rad) costs as little as a good one; a step or
/// offset too large to represent in `f64` is not applied (the sample keeps its value).
pub fn unwrap(values: &mut [f64]) {
    use std::f64::consts::{PI, TAU};
    let mut prev: Option<f64> = None;
    let mut offset = 0.0;
    for v in values.iter_mut() {
        if !v.is_finite() {
            continue;
        }
        let raw = *v;
        if let Some(p) = prev {
            let d = raw + offset - p;
            if d.is_finite() && !(d > -PI && d <= PI) {
                // The turns k with d - k 2pi in (-pi, pi].
                let turns = ((d - PI) / TAU).ceil();
                let shifted = offset - turns * TAU;
                if shifted.is_finite() {
                    offset = shifted;
                }
            }
        }
        if !(raw + offset).is_finite() {
            offset = 0.0;
        }
        *v = raw + offset;
        prev = Some(*v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
    }

    #[test]
    fn rep103_identity_is_heading_east_level() {
        // A ROS vehicle with its FLU axes along ENU faces east: psi = 90 deg, level.
        let r = ned_frd_from_enu_flu(&matrix_of_quaternion([0.0, 0.0, 0.0, 1.0]));
        assert!(close(euler_of_matrix(&r), [0.0, 0.0, FRAC_PI_2]));
    }

    #[test]
    fn enu_euler_maps_to_sname_signs() {
        // ROS roll, pitch, yaw (about FLU/ENU axes) -> phi = roll, theta = -pitch,
        // psi = 90 deg - yaw: checked on an arbitrary attitude against the matrix route.
        let (roll, pitch, yaw) = (0.3, -0.2, 1.1);
        let r = ned_frd_from_enu_flu(&matrix_of_euler(roll, pitch, yaw));
        assert!(close(euler_of_matrix(&r), [roll, -pitch, FRAC_PI_2 - yaw]));
    }

    #[test]
    fn world_vectors_rotate_into_the_body() {
        // Heading east (psi = 90 deg), moving east at 2 m/s: surge 2, no sway.
        let b = body_from_ned([0.0, 0.0, FRAC_PI_2], [0.0, 2.0, 0.0]);
        assert!(close(b, [2.0, 0.0, 0.0]));
        // Pitched nose up 30 deg, moving forward along the body: the world velocity climbs.
        let th = 30f64.to_radians();
        let b = body_from_ned([0.0, th, 0.0], [th.cos(), 0.0, -th.sin()]);
        assert!(close(b, [1.0, 0.0, 0.0]));
    }

    #[test]
    fn unwrap_keeps_steps_within_pi() {
        let mut v = [3.0, -3.0, -2.9, f64::NAN, 3.1, 2.0];
        unwrap(&mut v);
        let tau = std::f64::consts::TAU;
        assert!((v[1] - (-3.0 + tau)).abs() < 1e-15);
        assert!((v[2] - (-2.9 + tau)).abs() < 1e-15);
        assert!(v[3].is_nan());
        assert!((v[4] - 3.1).abs() < 1e-15 && (v[5] - 2.0).abs() < 1e-15);
    }

    #[test]
    fn unwrap_counts_many_turns_at_once() {
        // Steps of 10.25 turns and -7 turns + 0.1 rad come back to their remainders (pi/2,
        // 0.1 rad), to the rounding of numbers of ~70 rad (1e-14 rad).
        let (tau, quarter) = (std::f64::consts::TAU, std::f64::consts::FRAC_PI_2);
        let mut v = [0.2, 0.2 + 10.25 * tau, 0.2 + 3.25 * tau + 0.1];
        unwrap(&mut v);
        assert!((v[1] - (0.2 + quarter)).abs() < 1e-12, "{v:?}");
        assert!((v[2] - (0.2 + quarter + 0.1)).abs() < 1e-12, "{v:?}");
    }

    #[test]
    fn unwrap_of_garbage_angles_ends_and_stays_finite() {
        // A fuzzed log's psi (tests/fuzz/regressions/log_mcap/psi_1e308_unwrap.mcap): the
        // loop of 2 pi steps never ended on 1e308 (1e308 - 2 pi == 1e308).
        let mut v = [1e308, -1.3e22, -4.9e35, 4.3e9, -1e308, f64::MAX];
        unwrap(&mut v);
        assert!(v.iter().all(|x| x.is_finite()), "{v:?}");
    }
}
