#!/usr/bin/env bash
# The plant's speed beside MuJoCo's on the A1 standing, in one run on this machine.
set -euo pipefail
cd "$(dirname "$0")/../.."
./scripts/setup-python.sh mujoco
cargo bench -p sim_plant --bench stand
cargo bench -p robot_model --bench dynamics
scene="robots/reference/unitree_a1/scene.xml"
.venv/bin/python scripts/bench/mujoco_stand.py "$scene"
