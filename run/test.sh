#!/usr/bin/env bash
# Set everything up (idempotent) and run the whole test suite: serial, then mpirun -n 2.
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$repo"
bash run/setup.sh
source run/env.sh
py=.venv/bin/python
echo "== serial suite"
"$py" -m pytest -q -p no:cacheprovider tests "$@"
echo "== mpirun -n 2 suite"
mpirun -n 2 "$py" -m pytest -q -p no:cacheprovider -m mpi --timeout=600 --timeout-method=thread tests "$@"
