#!/usr/bin/env bash
# Set everything up (idempotent) and run the whole test suite: serial (on two pytest
# workers, each test limited to 300 s), then mpirun -n 2.
#   bash run/test.sh            # everything (what CI runs)
#   bash run/test.sh --quick    # leave out the tests marked slow
# Further arguments go to pytest, e.g. `bash run/test.sh -k restart`.
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$repo"
marker=()
if [[ "${1:-}" == "--quick" ]]; then
    marker=(-m "not slow")
    shift
fi
bash run/setup.sh --debian
# ParaView (pvbatch) under xvfb, for the check that ParaView itself reads the XDMF output;
# it installs from Debian's archive while the setup below builds h5py
paraview=""
if ! command -v pvbatch >/dev/null 2>&1 || ! command -v xvfb-run >/dev/null 2>&1 \
        || ! dpkg -s python3-paraview >/dev/null 2>&1; then
    echo "[test] installing ParaView and xvfb in the background (about 90 s)"
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
        --no-install-recommends paraview python3-paraview xvfb xauth >/dev/null) &
    paraview=$!
fi
bash run/setup.sh
if [[ -n "$paraview" ]]; then
    wait "$paraview"
fi
source run/env.sh
py=.venv/bin/python
echo "== serial suite"
"$py" -m pytest -q -p no:cacheprovider -n 2 --dist loadfile --timeout=300 "${marker[@]}" \
    tests "$@"
echo "== mpirun -n 2 suite"
if [[ ${#marker[@]} -gt 0 ]]; then
    mpi_marker=(-m "mpi and not slow")
else
    mpi_marker=(-m mpi)
fi
mpirun -n 2 "$py" -m pytest -q -p no:cacheprovider "${mpi_marker[@]}" --timeout=600 \
    --timeout-method=thread tests "$@"
