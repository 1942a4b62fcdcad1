"""Problem kinds: one module per ``kind`` of DESIGN §1.2, plus the built-in specs.

Each kind module defines

``KIND``
    the spec's ``kind`` string;
``validate(spec) -> object``
    checks the kind-specific sections cheaply (no derivation) and raises
    :class:`armkit.errors.SpecError` located at the offending line;
``solve(spec, context) -> ProblemResult``
    does the work and returns the result record.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Callable

KIND_MODULES = {
    "dynamics": "armkit.problems.dynamics",
    "cartesian-inertia": "armkit.problems.cartesian_inertia",
    "constrained-dynamics": "armkit.problems.constrained_dynamics",
    "tracking-comparison": "armkit.problems.tracking_comparison",
    "interaction-matrix": "armkit.problems.interaction_matrix",
    "obstacle-avoidance": "armkit.problems.obstacle_avoidance",
}

BUILTIN_DIR = Path(__file__).parent / "builtin"
DEFAULT_SET = "exam-2020-09-11"


@dataclass
class SolveContext:
    """What a problem's ``solve`` may use besides its spec.

    Parameters
    ----------
    problem_id : str
        Short id used in ``results.json`` and in figure file names (``"ex3"``).
    output_dir : Path
        The (temporary) output directory; figures go to ``output_dir / "figures"``.
    quick : bool
        Shorten simulations and sweeps for a fast look.
    progress : callable, optional
        ``progress(description, total)`` returns an object with ``advance(n=1)``
        and ``close()``; the command line passes Rich progress bars, tests a no-op.
    """

    problem_id: str
    output_dir: Path
    quick: bool = False
    progress: Callable[[str, int], "ProgressTask"] | None = None
    options: dict = field(default_factory=dict)

    @property
    def figures_dir(self) -> Path:
        """``output_dir / "figures"``, created on first use."""
        path = self.output_dir / "figures"
        path.mkdir(parents=True, exist_ok=True)
        return path

    def task(self, description: str, total: int) -> "ProgressTask":
        """Start a progress task (a no-op when no progress display is attached)."""
        if self.progress is None:
            return ProgressTask()
        return self.progress(description, total)


class ProgressTask:
    """A progress task that does nothing (the default)."""

    def advance(self, n: int = 1) -> None:
        """Record ``n`` more units done."""

    def close(self) -> None:
        """Finish the task."""


def kind_module(kind: str) -> ModuleType:
    """Import and return the module implementing ``kind``."""
    return importlib.import_module(KIND_MODULES[kind])


def builtin_sets() -> dict[str, list[Path]]:
    """Return ``{set name: [spec paths, sorted]}`` of the built-in problem sets."""
    sets: dict[str, list[Path]] = {}
    if BUILTIN_DIR.is_dir():
        for folder in sorted(p for p in BUILTIN_DIR.iterdir() if p.is_dir()):
            specs = sorted(folder.glob("*.toml"))
            if specs:
                sets[folder.name] = specs
    return sets


def resolve_builtin(name: str) -> list[Path] | None:
    """Return the spec paths of a built-in set or problem; ``None`` if unknown.

    A set is named like ``"exam-2020-09-11"``, a problem like ``"exam-2020-09-11/ex3"`` or
    just ``"ex3"`` of the default set.
    """
    sets = builtin_sets()
    if name in sets:
        return sets[name]
    set_name, _, problem = name.rpartition("/")
    set_name = set_name or DEFAULT_SET
    for path in sets.get(set_name, []):
        if path.stem == problem:
            return [path]
    return None
