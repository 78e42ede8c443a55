#!/usr/bin/env bash
# Run one psph scene as a (re)startable cluster job step. Used by the *.sbatch scripts;
# works without slurm too (it then uses mpirun), which is how the tests run it.
#
#   slurm/run_scene.sh SCENE OUT_DIR [psph options...]
#
# - one Numba thread per rank (ranks = cores), so ranks do not fight for cores;
# - warms the Numba cache with a tiny serial run first, so that the ranks do not all
#   compile at once;
# - continues from OUT_DIR's last checkpoint when there is one (a requeued job).
set -euo pipefail
scene=$1
out=$2
shift 2
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
py=${PSPH_PYTHON:-$repo/.venv/bin/python}
export NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1
source "$repo/run/env.sh"   # Open MPI as root (harmless elsewhere)
if [ -n "${SLURM_JOB_ID:-}" ] && command -v srun >/dev/null 2>&1; then
    launch=(srun --cpu-bind=cores)
else
    launch=(mpirun -n "${RANKS:-2}" --bind-to core)
fi
# JIT warm-up: every kernel compiled once, serially, into the on-disk cache
"$py" -m psph laser_27k --set 'output.dir=""' --set domain.lx=20e-6 --set domain.ly=20e-6 \
    --set domain.lz=20e-6 --set time.end=3e-6 --set effects.laser.end=3e-6 >/dev/null
if [ -f "$out/checkpoints/latest" ]; then
    echo "[psph] restarting from $out/checkpoints/$(cat "$out/checkpoints/latest")"
    exec "${launch[@]}" "$py" -m psph --restart "$out"
fi
exec "${launch[@]}" "$py" -m psph "$scene" --out "$out" "$@"
