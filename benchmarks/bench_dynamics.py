"""Dynamics benchmarks beside their anchors (thin wrapper of ``armkit.bench.dynamics``).

Usage: ``python benchmarks/bench_dynamics.py [--quick] [--json FILE]``
"""

from __future__ import annotations

import sys

from armkit.bench import script_main

if __name__ == "__main__":
    sys.exit(script_main(__doc__, ("armkit.bench.dynamics",)))
