"""``python -m psph.studies.pages [--check] [--figures [DIR]]``: regenerate every generated
page and span of the docs (and with ``--figures`` the figures) from ``docs/results/``
(see :mod:`.build`)."""

from __future__ import annotations

import argparse
import sys

from psph.studies.pages.build import build, check
from psph.studies.results import CHECKOUT, FIGURES


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m psph.studies.pages", description=__doc__)
    p.add_argument("--check", action="store_true",
                   help="write nothing; list every generated figure that differs, exit 1 if any")
    p.add_argument("--figures", metavar="DIR", nargs="?", const=str(FIGURES),
                   help="also draw the figures (matplotlib), into DIR (default docs/figures/)")
    p.add_argument("--root", default=str(CHECKOUT),
                   help="the checkout whose pages to check or write (default: this psph's)")
    args = p.parse_args(argv)
    if args.check:
        problems = check(args.root)
        for line in problems:
            print(line)
        print(f"{len(problems)} difference(s)" if problems else "the generated docs are up to date")
        return 1 if problems else 0
    for path in build(args.root, figures=args.figures):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
