"""Check that a sheet scene gives the same result on N ranks as on one.

    mpirun -n 3 .venv/bin/python tools/rank_invariance.py [SCENE] [--set k=v ...] [--beam-on-cut]

Prints the comparison (labels, removal times, per-step label counts, temperatures)
and exits non-zero if anything differs (temperatures by more than 1e-12 relative).
"""

import argparse
import json
import sys

import psph
from psph.studies.compare import beam_on_cut, compare_with_one_rank
from psph.parallel import world


def main():
    p = argparse.ArgumentParser()
    p.add_argument("scene", nargs="?", default="laser_27k")
    p.add_argument("--set", action="append", default=[])
    p.add_argument("--beam-on-cut", action="store_true", help="move the beam onto a rank cut")
    args = p.parse_args()
    comm = world()
    config = psph.load(args.scene, args.set).config
    if args.beam_on_cut and comm.size > 1:
        config = beam_on_cut(config, comm.size)
    report = compare_with_one_rank(config, comm)
    ok = (report["same_gid"] and report["same_labels"] and report["same_removal_times"]
          and report["same_label_counts_every_step"]
          and report["max_relative_temperature_difference"] <= 1e-12)
    if comm.is_root:
        print(json.dumps({**report, "ok": ok}, indent=2))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
