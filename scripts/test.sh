#!/usr/bin/env bash
# The test command: formatting, lints (warnings are errors) of the default and the MPI build,
# then every test in release mode, and the MPI build's tests.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --release -- -D warnings
cargo clippy --workspace --all-targets --release --features mpi -- -D warnings
cargo test --workspace --release
# The MPI build's own tests: one scene on 1, 2 and 3 ranks (tests/mpi.rs).
cargo test --release --features mpi --test mpi
