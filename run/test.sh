#!/usr/bin/env bash
# Set everything up (idempotent) and run the whole test suite: serial, then mpirun -n 2.
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$repo"
bash run/setup.sh
# ParaView (pvbatch) under xvfb, for the check that ParaView itself reads the XDMF output
if ! command -v pvbatch >/dev/null 2>&1 || ! command -v xvfb-run >/dev/null 2>&1 \
        || ! dpkg -s python3-paraview >/dev/null 2>&1; then
    echo "[test] installing ParaView and xvfb (about 90 s)"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
        paraview python3-paraview xvfb xauth >/dev/null
fi
source run/env.sh
py=.venv/bin/python
echo "== serial suite"
"$py" -m pytest -q -p no:cacheprovider tests "$@"
echo "== mpirun -n 2 suite"
mpirun -n 2 "$py" -m pytest -q -p no:cacheprovider -m mpi --timeout=600 --timeout-method=thread tests "$@"
