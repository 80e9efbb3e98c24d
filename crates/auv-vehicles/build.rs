//! Embeds the shipped vehicle files (`vehicles/*.toml` at the workspace root) so that an
//! installed `auv` binary or Python wheel still lists and loads them: writes
//! `$OUT_DIR/shipped_vehicles.rs` with one `include_str!` per file, sorted by name.
use std::fmt::Write as _;
use std::path::Path;

fn main() {
    // The manifest directory when the script runs (not `env!`, which is fixed when the
    // script is compiled: a build directory copied to another checkout would read the old
    // one's files).
    let manifest = std::env::var("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR set by cargo");
    let dir = Path::new(&manifest).join("../../vehicles");
    if !dir.is_dir() {
        println!(
            "cargo:warning=no vehicles/ directory at {}: no shipped vehicles embedded",
            dir.display()
        );
    }
    println!("cargo:rerun-if-changed={}", dir.display());
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    let mut out = String::from(
        "/// The shipped vehicle files: (name, TOML text), sorted by name.\npub const SHIPPED: &[(&str, &str)] = &[\n",
    );
    for f in &files {
        println!("cargo:rerun-if-changed={}", f.display());
        let stem = f.file_stem().unwrap().to_string_lossy();
        let abs = f.canonicalize().unwrap();
        let _ = writeln!(
            out,
            "    ({stem:?}, include_str!({:?})),",
            abs.display().to_string()
        );
    }
    out.push_str("];\n");
    let dest = Path::new(&std::env::var("OUT_DIR").unwrap()).join("shipped_vehicles.rs");
    std::fs::write(dest, out).unwrap();
}
