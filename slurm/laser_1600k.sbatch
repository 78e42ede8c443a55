#!/usr/bin/env bash
#SBATCH --job-name=psph-laser-1600k
#SBATCH --nodes=1
#SBATCH --ntasks=16
#SBATCH --cpus-per-task=1
#SBATCH --mem-per-cpu=2G
#SBATCH --time=01:00:00
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=psph-laser-1600k-%j.log
# The seed's laser case at 1600k particles (psph/scenes/laser_1600k.toml), with HDF5 snapshots every
# 10 us and a checkpoint every 200 steps. Requeued jobs (preemption, node failure)
# continue from the last checkpoint. Submit from the repository root after
# `bash run/setup.sh`:  sbatch slurm/laser_1600k.sbatch
set -euo pipefail
cd "${SLURM_SUBMIT_DIR:-$(dirname "$0")/..}"
module load openmpi 2>/dev/null || true   # site-specific; Debian's Open MPI needs nothing
exec slurm/run_scene.sh laser_1600k "out/laser_1600k" \
    --set output.interval=10e-6 --set output.checkpoint_every=200
