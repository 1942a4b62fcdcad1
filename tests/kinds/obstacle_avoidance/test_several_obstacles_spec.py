"""Spec keys of several and moving obstacles: reading, located errors, quick solve."""

import json

import pytest
from obstacle_test_specs import write_small

from armkit.app import solve_command
from armkit.errors import SpecError
from armkit.kinds.obstacle_avoidance import read_scenario
from armkit.spec import load_spec

RADIUS = 'radius = [0.15, "L/4"]'


def test_count_speed_heading_and_explicit_rows_are_read(tmp_path):
    """Count, speed and heading describe a distribution; [[obstacles]] rows explicit cases."""
    spec = write_small(tmp_path / "a.toml", **{
        RADIUS: RADIUS + '\ncount = [2, 4]\nspeed = ["0.1*L", 0.3]\nheading = "path"'})
    space = read_scenario(load_spec(spec)).obstacles
    assert (space.count, space.speed, space.heading, space.slots) == ((2, 4), (0.1, 0.3),
                                                                      "path", 4)
    assert space.moving and space.speed_bound == 0.3
    rows = ('[[obstacles]]\ncenter = [1.0, 1.0]\nradius = 0.2\nvelocity = [0.1, 0.0]\n\n'
            '[[obstacles]]\ncenter = [-1.0, 1.2]\nradius = 0.1\n\n[sensor]')
    spec = write_small(tmp_path / "b.toml", **{"[obstacle]": "[unused]",
                                               "rho = [1.4, 2.4]\n" + RADIUS: "",
                                               "[sensor]": rows, "[unused]\n": ""})
    space = read_scenario(load_spec(spec)).obstacles
    assert space.slots == 2 and space.radius_bound == 0.2 and space.speed_bound == 0.1
    assert space.cases is not None and space.cases[1] == ((-1.0, 1.2), 0.1, (0.0, 0.0))


@pytest.mark.parametrize("change, message", [
    ((RADIUS, RADIUS + "\ncount = 6"), "must be <= 5"),
    ((RADIUS, RADIUS + "\ncount = [3, 2]"), "1 <= min <= max <= 5"),
    ((RADIUS, RADIUS + "\ncount = [1.5, 2]"), "pair of integers"),
    ((RADIUS, RADIUS + "\nspeed = [0.3, 0.1]"), "0 <= min <= max"),
    ((RADIUS, RADIUS + '\nspeed = 0.1\nheading = "up"'), "must be one of"),
    ((RADIUS, RADIUS + '\nheading = "path"'), "needs speed"),
    ((RADIUS, RADIUS + "\nvelocity = [0.1, 0.0]"), "for one case"),
    (("rho = [1.4, 2.4]", "center = [1.0, 1.0]\ncount = 2"), "use \\[\\[obstacles\\]\\]"),
    (("[sensor]", "[[obstacles]]\ncenter = [1.0, 1.0]\n\n[sensor]"), "not both"),
    (("[obstacle]\nrho = [1.4, 2.4]\n" + RADIUS, "[[obstacles]]\nradius = 0.1"),
     "missing required key"),
])
def test_bad_obstacle_keys_are_located_errors(tmp_path, change, message):
    """Every bad value of the new keys is one located SpecError."""
    spec = write_small(tmp_path / "bad.toml", **{change[0]: change[1]})
    with pytest.raises(SpecError, match=message) as info:
        read_scenario(load_spec(spec))
    assert info.value.line is not None


@pytest.mark.slow
def test_quick_solve_with_several_moving_obstacles(tmp_path):
    """A quick solve of a spec with 1-3 moving obstacles records all of them and draws."""
    spec = write_small(tmp_path / "multi.toml", **{
        RADIUS: RADIUS + '\ncount = [1, 3]\nspeed = [0.05, 0.2]\nheading = "path"',
        "episodes = 24": "episodes = 24\nquick_episodes = 6"})
    assert solve_command([str(spec)], output=str(tmp_path / "out"), quick=True) == 0
    results = json.loads((tmp_path / "out" / "results.json").read_text())
    case = results["problems"][0]["results"]["representative_case"]
    assert 2 <= len(case["obstacles"]) <= 3
    assert all(abs(sum(v * v for v in o["velocity"]) ** 0.5 - 0.2) < 1e-12
               for o in case["obstacles"])
    figures = sorted((tmp_path / "out" / "figures").iterdir())
    assert any(f.suffix == ".gif" for f in figures)
