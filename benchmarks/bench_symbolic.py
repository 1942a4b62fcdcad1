"""Symbolic UR5 derivations beside the Toolbox's symbolic rne and skidy (``armkit.bench.symbolic``).

Usage: ``python benchmarks/bench_symbolic.py [--quick] [--json FILE]``
"""

from __future__ import annotations

import sys

from armkit.bench import script_main

if __name__ == "__main__":
    sys.exit(script_main(__doc__, ("armkit.bench.symbolic",)))
