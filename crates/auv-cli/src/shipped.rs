//! Vehicle files shipped with `auv`, embedded at build time, and where to find them on disk.

use std::path::{Path, PathBuf};

pub use auv_vehicles::SHIPPED;

/// A vehicle file found by name.
pub struct Found {
    /// Where it came from (a path on disk, or `<shipped>/name.toml`).
    pub path: PathBuf,
    /// Its text.
    pub text: String,
}

/// Directories searched for `<name>.toml`, in order: `$AUV_VEHICLES`, then the `vehicles/`
/// directory of the workspace the binary was built in (found by walking up from the binary).
pub fn search_dirs() -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    if let Some(d) = std::env::var_os("AUV_VEHICLES") {
        dirs.push(PathBuf::from(d));
    }
    if let Ok(exe) = std::env::current_exe() {
        let mut p: Option<&Path> = exe.parent();
        while let Some(dir) = p {
            let cand = dir.join("vehicles");
            if cand.is_dir() && dir.join("Cargo.toml").is_file() {
                dirs.push(cand);
                break;
            }
            p = dir.parent();
        }
    }
    dirs
}

/// Looks up a vehicle by name: on disk first (so edits to `vehicles/` take effect), then the
/// embedded copy.
pub fn find(name: &str) -> Option<Found> {
    for d in search_dirs() {
        let p = d.join(format!("{name}.toml"));
        if let Ok(text) = std::fs::read_to_string(&p) {
            return Some(Found { path: p, text });
        }
    }
    auv_vehicles::get(name).map(|t| Found {
        path: PathBuf::from(format!("<shipped>/{name}.toml")),
        text: t.to_string(),
    })
}

/// Names of all known vehicles: the embedded ones and any extra files on the search path.
pub fn names() -> Vec<String> {
    let mut v: Vec<String> = SHIPPED.iter().map(|(n, _)| n.to_string()).collect();
    for d in search_dirs() {
        if let Ok(rd) = std::fs::read_dir(d) {
            for e in rd.flatten() {
                let p = e.path();
                if p.extension().is_some_and(|x| x == "toml")
                    && let Some(s) = p.file_stem()
                {
                    v.push(s.to_string_lossy().into_owned());
                }
            }
        }
    }
    v.sort();
    v.dedup();
    v
}
