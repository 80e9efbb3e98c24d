//! Structured generators: from random bytes (`arbitrary::Unstructured`) to inputs that are
//! mostly well-formed — known keys and column names, values from the extremes of their range
//! — so that the fuzzer gets past the parsers into the checks and computations behind them.

use crate::mutate::NUMBERS;
use arbitrary::Unstructured;
use std::fmt::Write as _;

/// A number as TOML or CSV text: an extreme one, a small integer, or any double.
pub fn number(u: &mut Unstructured<'_>) -> String {
    match u.int_in_range(0..=5u8).unwrap_or(0) {
        0 | 1 => {
            let i = u.choose_index(NUMBERS.len()).unwrap_or(0);
            NUMBERS[i].to_string()
        }
        2 => u.int_in_range(-3..=100i64).unwrap_or(1).to_string(),
        3 => format!("{:?}", f64::from_bits(u.arbitrary::<u64>().unwrap_or(0))),
        4 => format!("{:?}", u.arbitrary::<f32>().unwrap_or(0.0) as f64),
        _ => format!(
            "{:e}",
            u.int_in_range(-400..=400i32).map_or(1.0, |e| 10f64.powi(e))
        ),
    }
}

/// A TOML value: mostly a number, else a string, boolean, array, inline table.
fn toml_value(u: &mut Unstructured<'_>, keys: &[&str], depth: u32) -> String {
    match u.int_in_range(0..=11u8).unwrap_or(0) {
        0..=6 => {
            let n = number(u);
            // TOML spells the non-finite numbers nan / inf / -inf.
            match n.as_str() {
                "NaN" => "nan".into(),
                "infinity" | "+inf" => "inf".into(),
                _ => n,
            }
        }
        7 => format!("{:?}", pick(u, keys)),
        8 => u.arbitrary::<bool>().unwrap_or(false).to_string(),
        9 if depth < 3 => {
            let n = u.int_in_range(0..=4usize).unwrap_or(0);
            let items: Vec<String> = (0..n).map(|_| toml_value(u, keys, depth + 1)).collect();
            format!("[{}]", items.join(", "))
        }
        10 if depth < 3 => {
            let n = u.int_in_range(0..=3usize).unwrap_or(0);
            let items: Vec<String> = (0..n)
                .map(|_| format!("{} = {}", pick(u, keys), toml_value(u, keys, depth + 1)))
                .collect();
            format!("{{ {} }}", items.join(", "))
        }
        _ => format!(
            "[[{}, {}], [{}, {}]]",
            number(u),
            number(u),
            number(u),
            number(u)
        ),
    }
}

fn pick<'a>(u: &mut Unstructured<'_>, items: &[&'a str]) -> &'a str {
    items[u.choose_index(items.len()).unwrap_or(0)]
}

/// A TOML document over `tables` (`""` for the top level; `[[name]]` for arrays of tables),
/// each table with keys drawn from `keys`, and the top-level `fixed` lines first.
pub fn toml_doc(
    u: &mut Unstructured<'_>,
    fixed: &[&str],
    tables: &[&str],
    keys: &[&str],
) -> Vec<u8> {
    let mut s = String::new();
    for f in fixed {
        if chance(u, 7, 8, true) {
            s.push_str(f);
            s.push('\n');
        }
    }
    let n_tables = u.int_in_range(0..=6usize).unwrap_or(0);
    for _ in 0..n_tables {
        let t = pick(u, tables);
        if !t.is_empty() {
            let _ = writeln!(s, "{t}");
        }
        let n = u.int_in_range(0..=5usize).unwrap_or(0);
        for _ in 0..n {
            let _ = writeln!(s, "{} = {}", pick(u, keys), toml_value(u, keys, 0));
        }
    }
    s.into_bytes()
}

/// A CSV file: a header from `names` (`t` mostly first), rows of numbers and missing cells,
/// times mostly increasing.
pub fn csv_doc(u: &mut Unstructured<'_>, names: &[&str], time: &str) -> Vec<u8> {
    let ncol = u.int_in_range(1..=6usize).unwrap_or(2);
    let mut header: Vec<&str> = (0..ncol).map(|_| pick(u, names)).collect();
    if chance(u, 5, 6, true) {
        header[0] = time;
    }
    let mut s = header.join(",");
    s.push('\n');
    let rows = u.int_in_range(0..=40usize).unwrap_or(3);
    let mut t = 0.0f64;
    for _ in 0..rows {
        let cells: Vec<String> = header
            .iter()
            .map(|&h| {
                if h == time && chance(u, 9, 10, true) {
                    t += 0.1 * f64::from(u.int_in_range(0..=20u8).unwrap_or(1));
                    format!("{t}")
                } else if chance(u, 1, 8, false) {
                    String::new()
                } else {
                    number(u)
                }
            })
            .collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    s.into_bytes()
}

/// True with probability `num / den`; `otherwise` once the input is used up. (`ratio`
/// itself says true on an empty input: `int_in_range` gives its lower bound, 1, when out of
/// bytes, so every "1 in 12" lie was told once the 600 bytes of a case ran out, and most
/// generated bags declared chunks of 4 GiB.)
pub(crate) fn chance(u: &mut Unstructured<'_>, num: u8, den: u8, otherwise: bool) -> bool {
    if u.is_empty() {
        return otherwise;
    }
    u.ratio(num, den).unwrap_or(otherwise)
}
