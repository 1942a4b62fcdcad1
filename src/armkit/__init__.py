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

from armkit import notebook  # noqa: E402,I001  (registers the notebook renderers)
from armkit.analysis.cartesian.inertia import CartesianInertia, cartesian_inertia
from armkit.app import solve_spec as solve
from armkit.errors import ArmkitError, ModelError, SpecError
from armkit.kinds import SolveContext
from armkit.model import (
    Body,
    DHLink,
    EquationsOfMotion,
    PlanarBody,
    PlanarLink,
    Robot,
    dh_chain,
    planar_bodies,
    planar_chain,
)
from armkit.model.coefficients import DynamicCoefficients, dynamic_coefficients
from armkit.model.dynamics import SkewCheck, derive_dynamics
from armkit.numeric.evaluate import CompiledDynamics, compile_dynamics, numeric_function
from armkit.results import ProblemResult
from armkit.spec import Spec, load_spec, parse_spec, robot_from_spec
from armkit.version import __version__

__all__ = [
    "ArmkitError", "Body", "CartesianInertia", "CompiledDynamics", "DHLink",
    "DynamicCoefficients", "EquationsOfMotion", "ModelError", "PlanarBody", "PlanarLink",
    "ProblemResult", "Robot", "SkewCheck", "SolveContext", "Spec", "SpecError", "__version__",
    "cartesian_inertia", "compile_dynamics", "derive_dynamics", "dh_chain",
    "dynamic_coefficients", "load_spec", "notebook", "numeric_function", "parse_spec",
    "planar_bodies", "planar_chain", "robot_from_spec", "solve",
]
