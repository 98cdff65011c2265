#!/usr/bin/env bash
# Every test of the workspace. The integration tests launch the real binaries, so those are
# built first (cargo test alone does not build other packages' binaries).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --workspace --bins --examples
cargo test --workspace
