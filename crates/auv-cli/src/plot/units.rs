//! The unit a channel is shown in: data are SI (FORMATS.md), angles and angular rates are
//! shown in degrees, which is how people read them.

/// How a channel is drawn: the factor from its SI value and the unit label.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shown {
    /// Multiplies the SI value.
    pub scale: f64,
    /// The unit of the shown value, e.g. `deg/s`.
    pub unit: &'static str,
}

const DEG: f64 = 180.0 / std::f64::consts::PI;

/// The shown unit of a FORMATS.md channel name (states, inputs, the vehicle files' actuator
/// names `thr*`, `fin*`). Unknown names are shown as logged, labelled `as logged`.
pub fn shown(name: &str) -> Shown {
    let (scale, unit) = match name {
        "u" | "v" | "w" => (1.0, "m/s"),
        "p" | "q" | "r" => (DEG, "deg/s"),
        "phi" | "theta" | "psi" => (DEG, "deg"),
        "x" | "y" | "z" => (1.0, "m"),
        "n" => (1.0, "rev/s"),
        "delta_r" | "delta_s" => (DEG, "deg"),
        _ if name.starts_with("fin") || name.starts_with("delta") => (DEG, "deg"),
        _ if name.starts_with("thr") => (1.0, "rev/s"),
        _ => (1.0, "as logged"),
    };
    Shown { scale, unit }
}

/// The axis label `name [unit]`.
pub fn label(name: &str) -> String {
    format!("{name} [{}]", shown(name).unit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sname_channels_have_their_units() {
        assert_eq!(shown("u").unit, "m/s");
        assert_eq!(shown("z").unit, "m");
        // 1 rad/s is 57.2958 deg/s.
        assert!((shown("r").scale - 57.295_779_513).abs() < 1e-8);
        assert_eq!(shown("psi").unit, "deg");
        assert_eq!(shown("fin3").unit, "deg");
        assert_eq!(shown("thr2").unit, "rev/s");
        assert_eq!(label("q"), "q [deg/s]");
        assert_eq!(shown("rpm_raw").scale, 1.0);
    }
}
