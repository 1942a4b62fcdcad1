"""Redundancy benchmarks (SNS, task priority) beside a plain NumPy loop.

A thin wrapper of ``armkit.bench.redundancy``.

Usage: ``python benchmarks/bench_redundancy.py [--quick] [--json FILE]``
"""

from __future__ import annotations

import sys

from armkit.bench import script_main

if __name__ == "__main__":
    sys.exit(script_main(__doc__, ("armkit.bench.redundancy",)))
