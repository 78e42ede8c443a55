#!/usr/bin/env bash
# Set up everything psph needs, idempotently, on Debian 12 as root:
#   Debian's Open MPI and parallel HDF5, a virtual environment at .venv, h5py built
#   against the parallel HDF5 (h5py.get_config().mpi is True), and psph in editable mode.
# When everything is already there it returns in well under a second.
# `run/setup.sh --debian` installs only the Debian packages (run/test.sh then installs
# ParaView alongside the h5py build).
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$repo"
venv="$repo/.venv"
stamp="$venv/.psph-setup"
python=${PYTHON:-python3}
h5py_version=$(sed -n 's/^h5py==\([0-9.]*\).*/\1/p' requirements.txt)  # the one pin list
apt_packages=(openmpi-bin libopenmpi-dev libhdf5-openmpi-dev pkgconf gcc)
hdf5_dir=/usr/lib/x86_64-linux-gnu/hdf5/openmpi

fingerprint() {
    cat run/setup.sh requirements.txt pyproject.toml | sha256sum | cut -d' ' -f1
}

# Fast path: the stamp is written only after a full, verified setup with these inputs.
if [[ -f "$stamp" && "$(cat "$stamp")" == "$(fingerprint)" && -x "$venv/bin/python" ]] \
    && dpkg-query -W -f='${Status}\n' "${apt_packages[@]}" 2>/dev/null | grep -qv 'not-installed' \
    && ! dpkg-query -W -f='${Status}\n' "${apt_packages[@]}" 2>/dev/null | grep -qv 'install ok installed'; then
    exit 0
fi

log() { printf '[setup] %s\n' "$*"; }

missing=()
for p in "${apt_packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
# Debian's own python3 needs python3-venv for `-m venv` and python3-dev for h5py's build.
if ! "$python" -c 'import ensurepip' 2>/dev/null; then missing+=(python3-venv); fi
if ! "$python" -c 'import sysconfig, os, sys; sys.exit(not os.path.exists(os.path.join(sysconfig.get_paths()["include"], "Python.h")))'; then
    missing+=(python3-dev)
fi
if ((${#missing[@]})); then
    log "installing Debian packages: ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
if [[ "${1:-}" == "--debian" ]]; then
    exit 0
fi

if [[ ! -x "$venv/bin/python" ]]; then
    log "creating $venv"
    "$python" -m venv "$venv"
fi
pip=("$venv/bin/python" -m pip --disable-pip-version-check -q)

log "installing Python packages"
"${pip[@]}" install -r <(grep -v '^h5py==' requirements.txt)

if ! "$venv/bin/python" -c 'import h5py, sys; sys.exit(not h5py.get_config().mpi)' 2>/dev/null; then
    log "building h5py $h5py_version against Debian's parallel HDF5 (about 3 minutes)"
    # --no-cache-dir: a cached serial wheel would otherwise be reused silently.
    CC=mpicc HDF5_MPI=ON HDF5_DIR="$hdf5_dir" "${pip[@]}" install --no-cache-dir \
        --no-binary=h5py --no-build-isolation --force-reinstall --no-deps "h5py==$h5py_version"
fi

log "installing psph (editable)"
"${pip[@]}" install --no-deps --no-build-isolation -e .

"$venv/bin/python" - <<'PY'
import h5py, mpi4py, numba, numpy
assert h5py.get_config().mpi, "h5py was built without MPI"
from mpi4py import MPI
print(f"[setup] ok: numpy {numpy.__version__}, numba {numba.__version__}, "
      f"mpi4py {mpi4py.__version__} ({MPI.Get_library_version().replace(chr(0), '').splitlines()[0].strip()}), "
      f"h5py {h5py.__version__} with MPI")
PY
fingerprint >"$stamp"
