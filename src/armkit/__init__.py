"""armkit: robot-manipulator problems from a TOML spec to exact derivations and a report.

The entry points for notebooks and scripts::

    import armkit
    result = armkit.solve("exam-2020-09-11/ex3")         # a file, a built-in name or a Spec
    spec = armkit.load_spec("exam-2020-09-11/ex3")       # the spec alone
    robot = armkit.robot_from_spec(spec)                 # an immutable Robot
    eom = armkit.derive_dynamics(robot)                  # M, c, S, g, energies (SymPy)
    coefficients = armkit.dynamic_coefficients(eom)      # a_i found by armkit
    fast = armkit.compile_dynamics(robot)                # batched numeric M, c, g, u, J

Conventions (symbols, units, DH form, planar angles): ``docs/conventions.md``.
"""

from __future__ import annotations

import importlib
from typing import Any

from armkit.version import __version__ as __version__  # re-exported (in __all__)

_PUBLIC = {
    "ArmkitError": "armkit.errors", "ModelError": "armkit.errors", "SpecError": "armkit.errors",
    "Body": "armkit.model", "DHLink": "armkit.model", "EquationsOfMotion": "armkit.model",
    "PlanarBody": "armkit.model", "PlanarLink": "armkit.model", "Robot": "armkit.model",
    "dh_chain": "armkit.model", "planar_bodies": "armkit.model", "planar_chain": "armkit.model",
    "CartesianInertia": "armkit.analysis.cartesian.inertia",
    "cartesian_inertia": "armkit.analysis.cartesian.inertia",
    "DynamicCoefficients": "armkit.model.coefficients",
    "dynamic_coefficients": "armkit.model.coefficients",
    "SkewCheck": "armkit.model.dynamics", "derive_dynamics": "armkit.model.dynamics",
    "CompiledDynamics": "armkit.numeric.evaluate", "compile_dynamics": "armkit.numeric.evaluate",
    "numeric_function": "armkit.numeric.evaluate",
    "ProblemResult": "armkit.results", "SolveContext": "armkit.kinds",
    "Spec": "armkit.spec", "load_spec": "armkit.spec", "parse_spec": "armkit.spec",
    "robot_from_spec": "armkit.spec",
}
"""Where each public name lives: imported on first use, so that ``import armkit`` (and every
command line call, ``armkit --version`` included) does not load SymPy, NumPy and Matplotlib
before it needs them. The notebook renderers are registered on the first rich display
(:func:`armkit.display.render`)."""


def __getattr__(name: str) -> Any:
    if name == "solve":
        value: Any = importlib.import_module("armkit.app").solve_spec
    elif name == "notebook":
        value = importlib.import_module("armkit.notebook")
    elif name in _PUBLIC:
        value = getattr(importlib.import_module(_PUBLIC[name]), name)
    else:
        raise AttributeError(f"module 'armkit' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


__all__ = sorted([*_PUBLIC, "__version__", "notebook", "solve"])
