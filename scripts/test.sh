#!/usr/bin/env bash
# The test command: formatting, lints (warnings are errors), then every test in release mode.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --release -- -D warnings
cargo test --workspace --release
