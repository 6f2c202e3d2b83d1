#!/usr/bin/env bash
# The whole test suite: the Rust crate's tests (with the mpi feature), then the Python package's.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release --features mpi
scripts/test-python.sh
