#!/usr/bin/env bash
# Creates or refreshes the virtual environment `.venv` at the repository root for the Python
# tests: the test dependencies from PyPI, and the `auv` package installed the way a user installs
# it (`pip install ./crates/auv-py`, which builds the Rust extension with maturin).
#
# Needs python3 (with venv and pip) and cargo; reaches only PyPI and crates.io. Idempotent: when
# neither the requirements nor the sources changed since the last run it does nothing.
#
# Environment: PYTHON (default python3), AUV_VENV (default .venv), AUV_FORCE_REINSTALL=1 to
# rebuild and reinstall the package whatever the stamps say.
set -euo pipefail
cd "$(dirname "$0")/.."
root="$PWD"
python="${PYTHON:-python3}"
venv="${AUV_VENV:-$root/.venv}"

# What the tests need, from PyPI (the package's own dependencies come with it).
requirements=(
  "pip>=23"
  "pytest>=7"
  "numpy>=1.22"
  "pandas>=1.5"
  "mcap==1.6.*"
  "rosbags==0.11.*"
  "dask[distributed]>=2023.1"
  "matplotlib>=3.5"
  "scipy>=1.9"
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
    find crates/auv-core crates/auv-ident crates/auv-log crates/auv-py vehicles \
      -type f \( -name '*.rs' -o -name '*.toml' -o -name '*.py' -o -name '*.pyi' -o -name 'py.typed' \) \
      -not -path '*/target/*' -print0 | sort -z | xargs -0 sha256sum
    sha256sum Cargo.toml Cargo.lock
  } | sha256sum | cut -d' ' -f1
)
if [ "${AUV_FORCE_REINSTALL:-0}" = 1 ] || [ "$(cat "$src_stamp" 2>/dev/null)" != "$src_hash" ] \
  || ! "$vpy" -c 'import auv._auv' 2>/dev/null; then
  echo "python-env: building and installing auv (pip install ./crates/auv-py)"
  # Reuse the workspace's build directory, so that CI compiles the Rust crates once.
  CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target}" \
    "$vpy" -m pip install --quiet --disable-pip-version-check --force-reinstall --no-deps \
    ./crates/auv-py
  echo "$src_hash" > "$src_stamp"
fi
"$vpy" -c 'import auv; print("python-env: auv", auv.__version__, "from", auv.__file__)'
