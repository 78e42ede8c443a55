#!/usr/bin/env bash
# Set everything up (idempotent) and run the main job: the seed's laser-drilling case at
# 27k particles (psph/scenes/laser_27k.toml: FMFS, Wendland, h = 1.5 dx, 150 us pulse) on 2 ranks.
# Extra arguments go to psph, e.g. `bash run/main.sh laser_203k --scheme PSE`.
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$repo"
bash run/setup.sh
source run/env.sh
mpirun -n 2 .venv/bin/python -m psph "$@"
