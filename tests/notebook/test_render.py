"""Rich display in notebooks: every renderer returns balanced HTML with MathML, no Python math."""

from __future__ import annotations

import json
import re
from html.parser import HTMLParser

import numpy as np
import pytest
import sympy as sp

import armkit
from armkit.display import register, render
from armkit.notebook.animation import Player, animation_html
from armkit.results import Animation, Layer, frame_indices
from armkit.sim.avoidance.sweep import SweepReport

VOID = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source",
        "track", "wbr"}
PYTHON_MATH = re.compile(r"\*\*|\bsqrt\(|\bMatrix\(|\bsin\(|\bcos\(|ImmutableMatrix")


class _Checker(HTMLParser):
    """Balanced tags (void elements aside); the text a reader sees, outside code/script/style."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.stack: list[str] = []
        self.errors: list[str] = []
        self.text: list[str] = []
        self.hidden = 0
        self.tags: set[str] = set()

    def handle_starttag(self, tag, attrs):
        self.tags.add(tag)
        if tag in VOID:
            return
        self.stack.append(tag)
        if tag in ("script", "style", "code", "pre"):
            self.hidden += 1

    def handle_startendtag(self, tag, attrs):
        self.tags.add(tag)

    def handle_endtag(self, tag):
        if tag in VOID:
            return
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> closes <{self.stack[-1] if self.stack else None}>")
            return
        self.stack.pop()
        if tag in ("script", "style", "code", "pre"):
            self.hidden -= 1

    def handle_data(self, data):
        if not self.hidden:
            self.text.append(data)


def check_html(page: str) -> _Checker:
    checker = _Checker()
    checker.feed(page)
    checker.close()
    assert not checker.errors, checker.errors[:3]
    assert not checker.stack, f"unclosed: {checker.stack[:5]}"
    visible = " ".join(checker.text)
    assert not PYTHON_MATH.search(visible), PYTHON_MATH.search(visible)
    return checker


@pytest.fixture(scope="module")
def two_link():
    links = [armkit.PlanarLink("R", length=sp.Symbol("l1", positive=True),
                               com=sp.Symbol("d1", positive=True), mass=sp.Symbol("m1"),
                               inertia=sp.Symbol("I1")),
             armkit.PlanarLink("R", length=1, com=sp.Rational(1, 2), mass=2, inertia=0)]
    robot = armkit.planar_chain(links, gravity=(0, -sp.Symbol("g0")))
    return robot, armkit.derive_dynamics(robot)


def test_equations_of_motion_show_as_mathml_and_latex(two_link):
    _, eom = two_link
    page = eom._repr_html_()
    assert "math" in check_html(page).tags
    latex = eom._repr_latex_()
    assert latex.startswith("$$") and "c_{2}" in latex and "c_{12}" in latex  # textbook c_i
    assert "**" not in latex and "cos(" not in latex


def test_coefficients_show_every_definition(two_link):
    _, eom = two_link
    coefficients = armkit.dynamic_coefficients(eom)
    page = coefficients._repr_html_()
    check_html(page)
    assert page.count("<tr>") >= len(coefficients.symbols)
    assert "a_{1}" in coefficients._repr_latex_() or "a_1" in coefficients._repr_latex_()


def test_compiled_dynamics_lists_shapes_and_operations(two_link):
    robot, _ = two_link
    values = {s: 1.0 for s in robot.parameters}
    fast = armkit.compile_dynamics(robot, params=values, backend="numpy")
    page = fast._repr_html_()
    check_html(page)
    for name, f in fast.functions.items():
        assert f"<code>{name}</code>" in page and str(f.operations) in page


def test_robot_draws_with_numbers_and_explains_without(two_link):
    robot, _ = two_link
    page = robot._repr_html_()  # l1 symbolic: no drawing, and it says why
    check_html(page)
    assert "No drawing" in page and "l1" in page
    values = {s: 1.0 for s in robot.parameters}
    drawing = armkit.notebook.draw(robot, [0.3, 0.4], params=values)._repr_html_()
    assert "<svg" in drawing and "x [m]" in drawing
    check_html(drawing)


def test_sweep_report_is_a_table():
    report = SweepReport("abc", 10, 20, 1.5, {"switching": {"success_rate": 0.9}}, 20)
    page = report._repr_html_()
    check_html(page)
    assert "switching" in page and "success rate" in page


def test_registry_walks_the_class_hierarchy():
    class Base(armkit.display.RichDisplay):
        pass

    class Child(Base):
        pass

    register(Base, "text/html", lambda obj: "<p>base</p>")
    assert render(Child(), "text/html") == "<p>base</p>"
    assert Child()._repr_latex_() is None


def _moving_arm() -> Animation:
    t = np.linspace(0.0, 2.0, 41)
    tip = np.stack([np.cos(t), np.sin(t)], axis=-1)
    arm = np.stack([np.zeros_like(tip), tip], axis=1)
    return Animation("unit", t, [Layer("obstacle", [[0.5, 0.5, 0.1]], "circle", "0.5"),
                                 Layer("arm", arm)])


def test_animation_frames_in_the_page_are_the_layer_points():
    animation = _moving_arm()
    page = animation._repr_html_()
    check_html(page)
    data = json.loads(re.search(r'<script type="application/json">(.*?)</script>', page,
                                re.S).group(1).replace("<\\/", "</"))
    assert data["t"] == pytest.approx(animation.t.tolist(), abs=1e-4)
    pixels = np.array(data["layers"][0]["frames"], dtype=float)  # (F, 2, 2) pt, y down
    points = animation.layers[1].points
    # the page's coordinates are one affine map of the layer's: fit it on two frames
    # and check it on every frame
    X = points.reshape(-1, 2)
    A = np.column_stack([X, np.ones(len(X))])
    fit, *_ = np.linalg.lstsq(A, pixels.reshape(-1, 2), rcond=None)
    assert np.abs(A @ fit - pixels.reshape(-1, 2)).max() < 0.02  # rounded to 0.01 pt
    assert fit[0, 0] > 0 and fit[1, 1] < 0  # x right, y up on the page


def test_player_draws_each_frame_from_the_layer():
    animation = _moving_arm()
    player = Player(animation)
    try:
        for k in (0, 17, animation.frames - 1):
            player.draw(k)
            assert np.allclose(player.artists[1].get_xydata(), animation.layers[1].at(k))
    finally:
        player.close()


def test_gif_plays_without_javascript():
    t = np.linspace(0, 1, 4)
    arm = np.stack([np.zeros((4, 2)), np.stack([np.cos(t), np.sin(t)], -1)], 1)
    page = armkit.notebook.gif(Animation("gif", t, [Layer("arm", arm)]))._repr_html_()
    assert page.startswith('<img src="data:image/gif;base64,')


def test_animation_refuses_layers_of_another_length():
    with pytest.raises(ValueError, match="frames"):
        Animation("bad", np.arange(3.0), [Layer("arm", np.zeros((4, 2, 2)))])


def test_frame_indices_keep_first_and_last():
    index = frame_indices(1001, 150)
    assert index[0] == 0 and index[-1] == 1000 and len(index) <= 150
    assert np.all(np.diff(index) > 0)


def test_animation_html_works_for_markers_with_missing_points():
    t = np.arange(3.0)
    pts = np.full((3, 2, 2), np.nan)
    pts[1, 0] = (0.2, 0.3)
    page = animation_html(Animation("m", t, [Layer("sensed", pts, "markers")]))
    check_html(page)


def test_problem_result_shows_its_report_section_and_figures(tmp_path):
    from armkit.results import Figure, ProblemResult, Reference, Step

    (tmp_path / "figures").mkdir()
    (tmp_path / "figures" / "p.svg").write_text(
        '<svg xmlns="http://www.w3.org/2000/svg" width="4" height="4"></svg>', encoding="utf-8")
    q2 = sp.Symbol("q2")
    result = ProblemResult(
        id="p", kind="dynamics", title="A test", spec="test.toml",
        results={"M": sp.ImmutableMatrix([[sp.cos(q2) ** 2, 0], [0, 1]])},
        references=[Reference("M", False, "differs by $\\cos^2 q_2$", stated=sp.Integer(1),
                              computed=sp.cos(q2) ** 2)],
        steps=[Step("Kinetic energy", "From the velocities:",
                    (r"T = \tfrac12 \dot q^T M \dot q",))],
        figures=[Figure("figures/p.svg", "A figure.")], output_dir=str(tmp_path))
    page = result._repr_html_()
    checker = check_html(page)
    assert "math" in checker.tags and "figcaption" in checker.tags
    assert "data:image/svg+xml;base64," in page
    assert page.startswith('<div class="armkit-nb"><style>')


def test_a_spatial_arm_is_drawn_in_3d_with_its_frames():
    arm = armkit.dh_chain([armkit.DHLink("R", a=1, alpha=sp.pi / 2, mass=1),
                           armkit.DHLink("R", a=1, mass=1)])
    page = armkit.notebook.draw(arm, [0.2, 0.4])._repr_html_()
    check_html(page)
    assert "z [m]" in page and page.count("<path") > 10  # links, three axes per frame, grid
