#!/usr/bin/env bash
# Set everything up (idempotent) and run the main job: the Gaussian-pulse benchmark
# (FMFS, Wendland, h = 1.5 dx, dx = 0.25, jittered, RK4) on 2 ranks. Extra arguments go
# to psph, e.g. `bash run/main.sh --scheme PSE --arrangement regular`.
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$repo"
bash run/setup.sh
source run/env.sh
mpirun -n 2 .venv/bin/python -m psph run/gaussian_pulse.toml "$@"
