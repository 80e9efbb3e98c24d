#!/usr/bin/env bash
# Creates or refreshes the virtual environment `.venv` at the repository root for the Python
# tests: the test dependencies from PyPI, and the `auv` package installed the way a notebook user
# installs it: `maturin build --release` makes the manylinux abi3 wheel (target/wheels/), and
# `pip install <wheel>` installs that file with cargo and rustc off the PATH, binary packages only,
# which proves that installing the wheel needs no Rust toolchain.
#
# Needs python3 (with venv and pip) and cargo; reaches only PyPI and crates.io. Idempotent: when
# neither the requirements nor the sources changed since the last run it does nothing.
#
# Environment: PYTHON (default python3), AUV_VENV (default .venv), AUV_FORCE_REINSTALL=1 to
# rebuild and reinstall the package whatever the stamps say. Writes the PATH without cargo to
# `$AUV_VENV/.auv-path-without-rust` (scripts/test-all.sh runs pytest on it).
set -euo pipefail
cd "$(dirname "$0")/.."
root="$PWD"
python="${PYTHON:-python3}"
venv="${AUV_VENV:-$root/.venv}"

# What the tests need, from PyPI (the package's own dependencies come with it).
requirements=(
  "pip>=23"
  "maturin>=1.16,<2"
  "pytest>=7"
  "numpy>=1.22"
  "pandas>=1.5"
  "mcap==1.6.*"
  "rosbags==0.11.*"
  "dask[distributed]>=2023.1"
  "matplotlib>=3.5"
  "scipy>=1.9"
  "nbclient>=0.10"
  "nbformat>=5.9"
  "ipykernel>=6.29"
)

if [ ! -x "$venv/bin/python" ]; then
  echo "python-env: creating $venv"
  "$python" -m venv "$venv"
fi
vpy="$venv/bin/python"

req_stamp="$venv/.auv-requirements"
req_hash=$(printf '%s\n' "${requirements[@]}" | sha256sum | cut -d' ' -f1)
if [ "$(cat "$req_stamp" 2>/dev/null)" != "$req_hash" ]; then
  echo "python-env: installing test requirements"
  "$vpy" -m pip install --quiet --disable-pip-version-check "${requirements[@]}"
  echo "$req_hash" > "$req_stamp"
fi

# The package: rebuild when any input of the wheel changed (Rust sources of the crates it links,
# the lock file, the Python sources, the build configuration).
src_stamp="$venv/.auv-sources"
src_hash=$(
  {
    find crates/auv-core crates/auv-ident crates/auv-log crates/auv-vehicles crates/auv-py vehicles \
      -type f \( -name '*.rs' -o -name '*.toml' -o -name '*.py' -o -name '*.pyi' -o -name 'py.typed' \) \
      -not -path '*/target/*' -print0 | sort -z | xargs -0 sha256sum
    sha256sum Cargo.toml Cargo.lock
  } | sha256sum | cut -d' ' -f1
)
# PATH without any directory that holds cargo or rustc (the venv's bin first).
no_rust_path="$venv/bin"
IFS=: read -r -a path_dirs <<< "$PATH"
for d in "${path_dirs[@]}"; do
  [ -n "$d" ] || continue
  if [ -e "$d/cargo" ] || [ -e "$d/rustc" ] || [ -e "$d/rustup" ]; then continue; fi
  no_rust_path="$no_rust_path:$d"
done
without_rust() { env -u CARGO_HOME -u RUSTUP_HOME -u CARGO_TARGET_DIR PATH="$no_rust_path" "$@"; }

wheel_dir="$root/target/wheels"
if [ "${AUV_FORCE_REINSTALL:-0}" = 1 ] || [ "$(cat "$src_stamp" 2>/dev/null)" != "$src_hash" ] \
  || ! without_rust "$vpy" -c 'import auv._auv' 2>/dev/null; then
  echo "python-env: building the wheel (maturin build --release)"
  rm -rf "$wheel_dir"
  # Reuse the workspace's build directory, so that CI compiles the Rust crates once.
  CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target}" \
    "$venv/bin/maturin" build --release --quiet --manifest-path crates/auv-py/Cargo.toml \
    --interpreter "$vpy" --out "$wheel_dir"
  wheels=("$wheel_dir"/auv-*.whl)
  if [ "${#wheels[@]}" -ne 1 ] || [ ! -f "${wheels[0]}" ]; then
    echo "python-env: expected one wheel in $wheel_dir, found: ${wheels[*]}" >&2
    exit 1
  fi
  wheel="${wheels[0]}"
  # One wheel for every CPython >= 3.9 (abi3) that installs on any manylinux system of its
  # glibc or newer.
  case "$(basename "$wheel")" in
    *-abi3-manylinux*.whl) ;;
    *)
      echo "python-env: $(basename "$wheel") is not a manylinux abi3 wheel" >&2
      exit 1
      ;;
  esac
  echo "python-env: installing $(basename "$wheel") without cargo on the PATH"
  if without_rust sh -c 'command -v cargo || command -v rustc'; then
    echo "python-env: cargo or rustc is still reachable; the install would not prove anything" >&2
    exit 1
  fi
  without_rust "$vpy" -m pip install --quiet --disable-pip-version-check --force-reinstall \
    --no-deps --only-binary=:all: "$wheel"
  echo "$src_hash" > "$src_stamp"
fi
without_rust "$vpy" -c 'import auv; print("python-env: auv", auv.__version__, "from", auv.__file__)'
echo "$no_rust_path" > "$venv/.auv-path-without-rust"
