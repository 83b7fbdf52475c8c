#!/usr/bin/env bash
# The newest releases the pins allow, without constraints.txt, as a user who installs by name gets them: a fresh
# venv, the unit tests, the Warp parity tests on Warp's CPU device and 3 training iterations on the warp backend.
# Run it whenever a dependency or a pin changes (about 15 minutes on 2 cores).
set -euo pipefail
cd "$(dirname "$0")/.."
work=$(mktemp -d)
python3 -m venv "$work/venv" && "$work/venv/bin/pip" install -q -e ".[dev,gpu]"
"$work/venv/bin/pip" freeze | grep -iE "^(mujoco|mujoco.warp|warp.lang|torch|rsl.rl.lib)==" || true
"$work/venv/bin/python" -m pytest -q -m "not slow and not integration"
"$work/venv/bin/python" -m pytest -q -m "" tests/envs/test_warp_backend.py
"$work/venv/bin/hacl" train --preset cpu --env.backend warp --env.warp-device cpu --env.num-envs 16 \
    --iterations 3 --log-dir "$work/runs"
echo "newest allowed dependencies: fine"
