#!/usr/bin/env bash
# The whole test suite: every Rust test of the workspace (unit, integration, CLI end-to-end, doc
# tests) and the Python tests against the installed wheel. Run from anywhere.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TERM_COLOR="${CARGO_TERM_COLOR:-never}"

# Benchmarks are not tests: their short CI variants run from .ci/run.
# `--tests`: every target with `test = true` (the libraries and the integration-test binaries
# tests/suite.rs, tests/diagnosis.rs and tests/cli/main.rs); targets without tests set
# `test = false` and are not linked as test harnesses.
cargo test --workspace --release --tests --examples
cargo test --workspace --release --doc

# Python: a virtual environment with the wheel installed the way a notebook user installs it
# (built by maturin, installed by pip without cargo on the PATH), and the tests run on that
# PATH too: the package needs no Rust toolchain.
if [ -d crates/auv-py/python ] && [ -f crates/auv-py/pyproject.toml ]; then
  scripts/python-env.sh
  AUV_BIN="$PWD/target/release/auv" PATH="$(cat .venv/.auv-path-without-rust)" \
    .venv/bin/python -m pytest -q tests/python
fi
