#!/usr/bin/env bash
# Creates the project's Python venv (.venv) if missing and installs the given PyPI packages
# into it (default: the MCAP interop readers the recording tests use). Idempotent.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x .venv/bin/python ] || python3 -m venv .venv
packages=("$@")
[ ${#packages[@]} -gt 0 ] || packages=(mcap mcap-ros2-support)
missing=()
for p in "${packages[@]}"; do
  .venv/bin/python -m pip show -q "$p" >/dev/null 2>&1 || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] || .venv/bin/python -m pip install -q "${missing[@]}"
