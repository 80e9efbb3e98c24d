//! Helpers shared by the CLI end-to-end tests (the modules of `tests/cli/main.rs`).
#![allow(dead_code)]

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `auv` binary under test.
pub fn auv() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_auv"));
    c.env_remove("AUV_VEHICLES");
    c
}

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

/// A shipped scenario.
pub fn scenario(name: &str) -> PathBuf {
    root().join("scenarios").join(name)
}

/// Runs `auv` with `args` in `dir`.
pub fn run_in(dir: &Path, args: &[&str]) -> Output {
    auv()
        .current_dir(dir)
        .args(args)
        .output()
        .expect("auv runs")
}

/// Standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A numeric CSV file as named columns (empty cells are NaN).
pub struct Table {
    pub names: Vec<String>,
    pub cols: HashMap<String, Vec<f64>>,
    pub rows: usize,
}

impl Table {
    pub fn read(path: &Path) -> Table {
        let text =
            std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut lines = text.lines();
        let names: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
        let mut cols: HashMap<String, Vec<f64>> =
            names.iter().map(|n| (n.clone(), Vec::new())).collect();
        let mut rows = 0;
        for l in lines {
            let cells: Vec<&str> = l.split(',').collect();
            assert_eq!(cells.len(), names.len(), "ragged row {l}");
            for (n, c) in names.iter().zip(cells) {
                let v = if c.is_empty() {
                    f64::NAN
                } else {
                    c.parse().unwrap_or(f64::NAN)
                };
                cols.get_mut(n).unwrap().push(v);
            }
            rows += 1;
        }
        Table { names, cols, rows }
    }

    pub fn col(&self, name: &str) -> &[f64] {
        self.cols
            .get(name)
            .unwrap_or_else(|| panic!("no column {name}; have {:?}", self.names))
    }

    pub fn last(&self, name: &str) -> f64 {
        *self.col(name).last().unwrap()
    }

    /// Value of `name` at the sample with time `t`.
    pub fn at(&self, name: &str, t: f64) -> f64 {
        let i = self
            .col("t")
            .iter()
            .position(|&x| (x - t).abs() < 1e-9)
            .unwrap_or_else(|| panic!("no sample at t = {t}"));
        self.col(name)[i]
    }
}

/// Files in `dir` (names).
pub fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}
