//! Actuators and their commands in words, for the findings' text ("rudder zero offset
//! +1.50 deg").

use super::effect::fmt_num;

/// The actuator of an input name in words: `delta_r` "rudder", `delta_s` "stern plane",
/// `n` "propeller", `thr3` "thruster 3", `fin2` "fin 2", `tau` "generalised force", the
/// wrench inputs `X`..`N` "surge force X" etc.; any other name as itself.
pub fn actuator_words(input: &str) -> String {
    let numbered = |prefix: &str, what: &str| {
        input
            .strip_prefix(prefix)
            .filter(|k| !k.is_empty() && k.chars().all(|c| c.is_ascii_digit()))
            .map(|k| format!("{what} {k}"))
    };
    match input {
        "delta_r" => "rudder".into(),
        "delta_s" => "stern plane".into(),
        "delta_b" => "bow plane".into(),
        "n" => "propeller".into(),
        "tau" => "generalised force".into(),
        "X" => "surge force X".into(),
        "Y" => "sway force Y".into(),
        "Z" => "heave force Z".into(),
        "K" => "roll moment K".into(),
        "M" => "pitch moment M".into(),
        "N" => "yaw moment N".into(),
        _ => numbered("thr", "thruster")
            .or_else(|| numbered("fin", "fin"))
            .unwrap_or_else(|| format!("actuator `{input}`")),
    }
}

/// True for a deflection (rad) input.
pub fn is_angle_input(input: &str) -> bool {
    input.starts_with("delta") || input.starts_with("fin")
}

/// A command value of `input` with its unit: degrees for deflections, rpm beside rev/s for
/// a propeller or thruster speed, the input's own unit otherwise; signed.
pub fn command_value(input: &str, v: f64) -> String {
    if is_angle_input(input) {
        format!("{:+.2} deg", v.to_degrees())
    } else if input == "n" || input.starts_with("thr") {
        format!("{} rev/s ({:+.0} rpm)", signed(v), 60.0 * v)
    } else {
        signed(v)
    }
}

/// A magnitude of `input` (a limit) with its unit.
pub fn command_magnitude(input: &str, v: f64) -> String {
    command_value(input, v).trim_start_matches('+').to_string()
}

fn signed(v: f64) -> String {
    let s = fmt_num(v);
    if v > 0.0 { format!("+{s}") } else { s }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_units() {
        assert_eq!(actuator_words("delta_r"), "rudder");
        assert_eq!(actuator_words("thr3"), "thruster 3");
        assert_eq!(actuator_words("thrust"), "actuator `thrust`");
        assert_eq!(command_value("delta_r", 1.5f64.to_radians()), "+1.50 deg");
        assert_eq!(command_value("n", -0.5), "-0.5000 rev/s (-30 rpm)");
        assert_eq!(command_magnitude("delta_s", 0.1), "5.73 deg");
    }
}
