"""Symbolic UR5 derivations beside the Toolbox's symbolic rne and skidy (``armkit.bench.symbolic``).

Usage: ``python benchmarks/bench_symbolic.py [--quick] [--json FILE]``
"""

from __future__ import annotations

import argparse
import sys

from armkit.bench import bench_command


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--json", default=None, metavar="FILE")
    args = parser.parse_args()
    return bench_command(quick=args.quick, json_path=args.json,
                         modules=("armkit.bench.symbolic",))


if __name__ == "__main__":
    sys.exit(main())
