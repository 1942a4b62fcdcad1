"""The ``regulation`` kind: reading errors located, and the built-in specs solved end to end."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from armkit.errors import SpecError
from armkit.kinds import SolveContext, get_kind
from armkit.kinds.regulation.inputs import read
from armkit.spec import load_spec, parse_spec

ARM = """armkit = 1
kind = "regulation"
[[robot.planar]]
joint = "R"
length = 1
com = 0.5
mass = 1
inertia = 0.1
[[robot.planar]]
joint = "{joint}"
length = 1
com = 0.5
mass = 1
inertia = 0.1
[robot]
gravity = [0, -9.81]
"""
CONTROL = """[control]
law = "{law}"
Kp = {Kp}
Kd = 5
qd = [0.5, 0]
"""


def _error(text: str) -> SpecError:
    with pytest.raises(SpecError) as info:
        read(parse_spec(text, "bad.toml"))
    return info.value


def test_bad_law_gain_and_range_are_located():
    error = _error(ARM.format(joint="R") + CONTROL.format(law="pid", Kp=20))
    assert "pid" in error.message and error.line == 18
    error = _error(ARM.format(joint="R") + CONTROL.format(law="pd", Kp=-1))
    assert "positive definite" in error.message
    error = _error(ARM.format(joint="P") + CONTROL.format(law="pd", Kp=20))
    assert "q_min and q_max" in error.message
    error = _error(ARM.format(joint="R") + CONTROL.format(law="pd", Kp=20)
                   + "[model]\nscale = {m9 = 2}\n")
    assert "m9" in error.message


def test_prismatic_robot_with_a_range():
    text = (ARM.format(joint="P") + CONTROL.format(law="pd-constant-gravity", Kp=40)
            + "q_min = [-3, -1]\nq_max = [3, 1]\n")
    inputs = read(parse_spec(text, "ok.toml"))
    assert inputs.q_min is not None and inputs.q_min.tolist() == [-3, -1]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["model-based/regulation-2r"])  # the 3R: read below
def test_builtins_solve(name, tmp_path):
    kind = get_kind("regulation")
    result = kind.solve(kind.read(load_spec(name)), SolveContext("reg", tmp_path))
    r = result.results
    assert r["certificate"]["complete"] and r["converged"]
    assert max(r["equilibria_residual"]) < 1e-10
    assert r["lyapunov"]["dV_plus_damping"] == 0
    if name.endswith("2r"):  # PD without gravity and low gains: three equilibria
        assert len(r["equilibria"]) == 3 and r["equilibria_stable"] == [True, False, True]
        assert r["gain_condition"]["verdict"] == "fails"
    else:  # above the bound: one equilibrium, off the goal because the model is wrong
        assert len(r["equilibria"]) == 1 and r["gain_condition"]["verdict"] == "holds"
        assert np.abs(r["steady_state_error"][0]).max() > 1e-3
    assert len(result.figures) == (2 if name.endswith("2r") else 1)


def test_exact_gravity_compensation_is_solved_symbolically():
    from dataclasses import replace

    from armkit.kinds.regulation import analysis

    inputs = replace(read(load_spec("model-based/regulation-2r")), law="pd-gravity")
    reg = analysis.build_regulation(inputs)
    outcome = analysis.symbolic_equilibria(reg)
    q1, q2 = inputs.robot.q
    assert outcome.solutions == [{q1: sp.pi / 4, q2: 0}]
    # PD alone mixes q and sin/cos(q): no closed form is attempted, and the result says why
    pd = analysis.build_regulation(read(load_spec("model-based/regulation-2r")))
    assert "transcendental" in analysis.symbolic_equilibria(pd).note


def test_the_3r_builtin_reads_with_its_wrong_model():
    inputs = read(load_spec("model-based/regulation-3r"))
    assert inputs.law == "pd-constant-gravity" and not inputs.scale.exact
    assert inputs.scale.links == (1.1, 0.9, 1.2)


def test_stated_equilibria_from_an_independent_grid_search_agree(tmp_path):
    """Newton (scipy) from a 15 x 15 grid finds the same equilibria; stated, they agree."""
    from scipy.optimize import fsolve

    from armkit.kinds.regulation import analysis
    from armkit.kinds.regulation.references import Stated, compare_all

    inputs = read(load_spec("model-based/regulation-2r"))
    reg = analysis.build_regulation(inputs)
    numeric = reg.numeric()
    roots: list[np.ndarray] = []
    for a in np.linspace(-5, 7, 15):
        for b in np.linspace(-6, 6, 15):
            x, _, ok, _ = fsolve(numeric.residual, [a, b], full_output=True, xtol=1e-13)
            if ok == 1 and not any(np.abs(x - r).max() < 1e-6 for r in roots):
                roots.append(x)
    box = analysis.search_box(reg, inputs)
    found = analysis.find_equilibria(reg, box)
    assert len(roots) == len(found.roots) == 3
    results = {"equilibria": found.roots.tolist(), "equilibria_stable": [True, False, True],
               "gain_condition": {"alpha": 26.0, "alpha_attained": 25.68}}
    stated = (Stated("equilibria", np.round(sorted(roots, key=lambda r: r[0]), 4)),
              Stated("unique", True), Stated("alpha", 20.0))
    agree = [r.agrees for r in compare_all(stated, results)]
    assert agree == [True, False, False]
