//! Fuzzing of `auv`'s readers on stable Rust (no cargo-fuzz, no nightly).
//!
//! A *target* is one function from bytes to a [`Verdict`] (see [`targets`]): it feeds the
//! bytes to a reader of the `auv` command exactly as the command would (the same
//! diagnostics, rendered), and says whether the outcome is acceptable: the input was used,
//! or refused with an input error (exit code 2). Anything else is a finding: a panic, an
//! error with another exit code, an abort (memory allocation failure, stack overflow), or a
//! case that runs past the time bound.
//!
//! Inputs come from three sources, mixed: byte mutations of a committed seed corpus
//! (`tests/fuzz/corpus/<target>/`), `arbitrary`-driven structured generators of the
//! target's format ([`generate`]), and mutations of generated inputs ([`mutate`]). Each case runs
//! in a worker process ([`driver`]) under an address-space limit, watched by the parent, so
//! aborts and hangs are caught and the input that caused them is kept.
//!
//! Adding a target is one function and one line in [`targets::TARGETS`].

pub mod driver;
pub mod generate;
pub mod log_gen;
pub mod log_targets;
pub mod mutate;
pub mod targets;

use std::path::PathBuf;

/// What a target made of one input.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Verdict {
    /// The input was read (and used).
    Accepted,
    /// The input was refused with an input error (exit code 2): acceptable.
    Rejected,
    /// A finding: what went wrong.
    Finding(String),
}

/// A fuzz target.
pub struct Target {
    /// Its name (`scenario`, `data_csv`, ...), also the corpus directory's name.
    pub name: &'static str,
    /// What it reads.
    pub about: &'static str,
    /// Runs one input.
    pub run: fn(&[u8]) -> Verdict,
    /// Generates one structured input from random bytes.
    pub generate: fn(&mut arbitrary::Unstructured<'_>) -> Vec<u8>,
    /// Tokens the mutator inserts (key names, separators, extreme numbers).
    pub dictionary: &'static [&'static str],
}

/// The workspace root (the corpus and regression cases live under `tests/fuzz/`).
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The seed corpus of `target`: `tests/fuzz/corpus/<target>/*`.
pub fn corpus_dir(target: &str) -> PathBuf {
    workspace_root().join("tests/fuzz/corpus").join(target)
}

/// The committed regression cases of `target`: `tests/fuzz/regressions/<target>/*`, each an
/// input that once crashed (or hung) and must now give an acceptable verdict.
pub fn regressions_dir(target: &str) -> PathBuf {
    workspace_root().join("tests/fuzz/regressions").join(target)
}

/// The files of a directory, sorted by name (none when it does not exist).
pub fn read_dir_files(dir: &std::path::Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut v: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|p| p.is_file())
                .filter_map(|p| std::fs::read(&p).ok().map(|b| (p, b)))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// A small, fast, seeded random number generator (xorshift64*).
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// Seeded (any seed, 0 included).
    pub fn new(seed: u64) -> Self {
        Self(auv_core::scenario::rng::mix64(seed ^ 0x9E37_79B9_7F4A_7C15) | 1)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in `0..n` (`n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }

    /// True with probability `1 / n`.
    pub fn one_in(&mut self, n: usize) -> bool {
        self.below(n) == 0
    }

    /// `n` random bytes.
    pub fn bytes(&mut self, n: usize) -> Vec<u8> {
        (0..n).map(|_| self.next_u64() as u8).collect()
    }
}
