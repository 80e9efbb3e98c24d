//! Byte-level mutation: bit flips, interesting bytes, inserted and deleted ranges, repeated
//! ranges, splices of another input, dictionary tokens, and numbers replaced by extreme
//! ones (the inputs are text formats, where a number is the most interesting thing to
//! change).

use crate::Rng;

/// Extreme numbers, as text.
pub const NUMBERS: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "0.0",
    "1e308",
    "-1e308",
    "1.8e308",
    "1e-308",
    "4.9e-324",
    "1e-320",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "+inf",
    "infinity",
    "1e12",
    "1e9",
    "1e19",
    "1e300",
    "18446744073709551616",
    "9223372036854775807",
    "-9223372036854775808",
    "4294967296",
    "2147483648",
    "65536",
    "1e-10",
    "0.5",
    "3.0e-7",
    "99999999999999999999999999999",
    "0x10",
    "1_000",
    "1.",
    ".5",
    "1e",
    "--1",
];

/// Applies 1 to 8 random mutations to `data` (kept under `max_len` bytes); `other` is
/// another input to splice from, `dict` the target's tokens.
pub fn mutate(rng: &mut Rng, data: &mut Vec<u8>, other: &[u8], dict: &[&str], max_len: usize) {
    let n = 1 + rng.below(8);
    for _ in 0..n {
        mutate_once(rng, data, other, dict);
        if data.len() > max_len {
            data.truncate(max_len);
        }
    }
}

fn mutate_once(rng: &mut Rng, data: &mut Vec<u8>, other: &[u8], dict: &[&str]) {
    let len = data.len();
    match rng.below(11) {
        0 if len > 0 => {
            let i = rng.below(len);
            data[i] ^= 1 << rng.below(8);
        }
        1 if len > 0 => {
            const BYTES: &[u8] = b"\0\n\r\t ,.=[]{}\"'#-+eE0123456789\xff\xc3\x80";
            let i = rng.below(len);
            data[i] = BYTES[rng.below(BYTES.len())];
        }
        2 => {
            let i = rng.below(len + 1);
            let n = 1 + rng.below(8);
            let b = rng.bytes(n);
            data.splice(i..i, b);
        }
        3 if len > 0 => {
            let i = rng.below(len);
            let k = 1 + rng.below((len - i).min(64));
            data.drain(i..i + k);
        }
        4 if len > 0 => {
            // Repeat a range (long lines, many rows, deep nesting).
            let i = rng.below(len);
            let k = 1 + rng.below((len - i).min(256));
            let piece = data[i..i + k].to_vec();
            let most = if rng.one_in(16) { 2000 } else { 8 };
            let times = 1 + rng.below(most);
            let at = rng.below(len + 1);
            let rep: Vec<u8> = piece.iter().copied().cycle().take(k * times).collect();
            data.splice(at..at, rep);
        }
        5 if !other.is_empty() => {
            let i = rng.below(other.len());
            let k = 1 + rng.below((other.len() - i).min(512));
            let at = rng.below(len + 1);
            let end = if rng.one_in(2) { len } else { at };
            let end = end.max(at);
            data.splice(at..end.min(len).max(at), other[i..i + k].iter().copied());
        }
        6 | 7 if !dict.is_empty() => {
            let tok = dict[rng.below(dict.len())].as_bytes();
            let at = rng.below(len + 1);
            data.splice(at..at, tok.iter().copied());
        }
        8 | 9 => replace_number(rng, data),
        _ => {
            let tok = NUMBERS[rng.below(NUMBERS.len())].as_bytes();
            let at = rng.below(len + 1);
            data.splice(at..at, tok.iter().copied());
        }
    }
}

/// Replaces one number of the text (a run of digits, `.`, `e`, signs) by an extreme one.
fn replace_number(rng: &mut Rng, data: &mut Vec<u8>) {
    let starts: Vec<usize> = (0..data.len())
        .filter(|&i| data[i].is_ascii_digit() && (i == 0 || !data[i - 1].is_ascii_alphanumeric()))
        .collect();
    if starts.is_empty() {
        return;
    }
    let s = starts[rng.below(starts.len())];
    let mut e = s;
    while e < data.len() && (data[e].is_ascii_digit() || b".eE+-_".contains(&data[e])) {
        e += 1;
    }
    let tok = NUMBERS[rng.below(NUMBERS.len())].as_bytes();
    data.splice(s..e, tok.iter().copied());
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mutations_change_inputs_and_respect_the_length_bound() {
        let mut rng = Rng::new(7);
        let seed = b"duration_secs = 60.0\n[output]\nrate_hz = 10\n".to_vec();
        let mut changed = 0;
        for _ in 0..1000 {
            let mut d = seed.clone();
            mutate(&mut rng, &mut d, b"other = 1", &["rate_hz"], 4096);
            assert!(d.len() <= 4096);
            changed += usize::from(d != seed);
        }
        // Some mutations can cancel out (a bit flipped twice); nearly all change the input.
        assert!(changed > 950, "{changed} of 1000 changed");
    }
}
