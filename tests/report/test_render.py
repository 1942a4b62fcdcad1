"""index.html and report.md from sample results: structure, self-containment, content."""

from __future__ import annotations

import base64
import re
from dataclasses import replace
from html.parser import HTMLParser
from pathlib import Path

import pytest
from report_helpers import SVG, sample_result, tiny_png

from armkit.report.document import meta_for_set
from armkit.report.render import write_reports
from armkit.results import Figure, ProblemResult


class _Collector(HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags: list[tuple[str, dict]] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))


def _failed(problem_id="ex4"):
    return ProblemResult(id=problem_id, kind="constrained-dynamics", title="3R constrained",
                         spec="builtin:test/ex4", statement="A 3R robot with $M = 2$.",
                         error="SingularConfigurationError: A D is singular at q = (0, 0, 0)")


@pytest.fixture
def written(tmp_path):
    results = [sample_result("ex3", tmp_path), _failed()]
    paths = write_reports(results, tmp_path, meta_for_set("exam-2020-09-11"))
    return tmp_path, results, paths


def test_write_reports_writes_both_files(written):
    directory, _, paths = written
    assert [p.name for p in paths] == ["index.html", "report.md"]
    assert all(p.is_file() and p.stat().st_size > 1000 for p in paths)


def test_html_is_self_contained(written):
    directory, _, _ = written
    page = (directory / "index.html").read_text(encoding="utf-8")
    parser = _Collector()
    parser.feed(page)
    tags = parser.tags
    assert not [t for t, _ in tags if t in ("script", "link", "iframe", "object", "embed")]
    for tag, attrs in tags:
        for key in ("src", "href", "srcset", "poster", "data"):
            value = attrs.get(key)
            if value is not None:
                assert value.startswith(("data:", "#")), (tag, key, value[:60])
    csp = [a for t, a in tags if t == "meta" and a.get("http-equiv") == "Content-Security-Policy"]
    assert csp and "default-src 'none'" in csp[0]["content"]
    assert "url(" not in page.split("</style>")[0]  # no fonts or images fetched by the CSS


def test_html_embeds_every_figure_byte_for_byte(written):
    directory, results, _ = written
    page = (directory / "index.html").read_text(encoding="utf-8")
    uris = re.findall(r'<img src="(data:[^"]+)"', page)
    assert len(uris) == len(results[0].figures) == 2
    assert base64.b64decode(uris[0].split(",", 1)[1]).decode() == SVG
    assert uris[0].startswith("data:image/svg+xml;base64,")
    assert base64.b64decode(uris[1].split(",", 1)[1]) == tiny_png()
    assert "Figure ex3.1." in page and "Figure ex3.2." in page


def test_html_has_toc_with_working_anchors(written):
    directory, _, _ = written
    page = (directory / "index.html").read_text(encoding="utf-8")
    parser = _Collector()
    parser.feed(page)
    ids = {a["id"] for _, a in parser.tags if "id" in a}
    links = [a["href"][1:] for t, a in parser.tags
             if t == "a" and a.get("href", "").startswith("#")]
    assert links and set(links) <= ids
    for part in ("statement", "derivation", "results", "references", "findings", "figures"):
        assert f"p-ex3-{part}" in ids
    assert "p-ex4-failure" in ids and "p-ex4-results" not in ids


def test_html_content(written):
    directory, _, _ = written
    page = (directory / "index.html").read_text(encoding="utf-8")
    assert "<title>Exam of 11 September 2020</title>" in page
    assert "How each result was verified" in page
    assert page.count("<math") > 15 and 'class="tex-fallback"' not in page
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in page   # statement text is escaped
    assert '<li class="step"><h4>Kinetic energy</h4>' in page
    assert 'class="ref ref-disagrees"' in page and "✘ disagrees" in page
    assert 'class="ref ref-agrees"' in page and "✔ agrees" in page
    assert "1 of 2 stated answers agree with armkit." in page
    assert "1 of 2 problems failed" in page
    assert "A D is singular at q = (0, 0, 0)" in page
    assert "@media print" in page


def test_markdown_has_the_same_content_for_a_code_host(written):
    directory, results, _ = written
    text = (directory / "report.md").read_text(encoding="utf-8")
    assert text.startswith("# Exam of 11 September 2020\n")
    assert "## ex3: RP robot: Cartesian inertia at the tip" in text
    assert ("- [ex3: RP robot: Cartesian inertia at the tip]"
            "(#ex3-rp-robot-cartesian-inertia-at-the-tip)") in text
    assert "##### Exercise #3" in text            # the statement's heading nests below
    assert "$$\nT_1 = \\frac{1}{2} (I_1 + m_1 d_1^2) \\dot{q}_1^2\n$$" in text
    for figure in results[0].figures:
        assert f"]({figure.path})" in text
        assert (directory / figure.path).is_file()  # relative links that resolve
    assert ("| $\\det J(q)$ | $d_{2} + q_{2}$ | $- d_{2} - q_{2}$ | $- 2 \\left(d_{2} + q_{2}"
            "\\right)$ | ✘ **disagrees** |") in text
    # nested: one row per leaf, named in words
    assert "| controllers · switching · success rate (share of episodes) | 0.9 |" in text
    assert r"the pipe \| stays in its cell" in text
    assert "**failed**" in text and "A D is singular" in text
    # every table row has the same number of cells as its header
    for block in re.findall(r"((?:^\|.*\|\n)+)", text, flags=re.M):
        rows = block.strip().splitlines()
        widths = {len(re.split(r"(?<!\\)\|", row)) for row in rows}
        assert len(widths) == 1, rows


def test_missing_or_escaping_figure_paths_are_shown_as_missing(tmp_path):
    result = sample_result("ex9")
    result = replace(result, figures=[Figure("figures/none.svg", "gone"),
                                      Figure("../outside.png", "outside")])
    (tmp_path.parent / "outside.png").write_bytes(tiny_png())
    write_reports([result], tmp_path)
    page = (tmp_path / "index.html").read_text(encoding="utf-8")
    assert "<img" not in page and page.count("is missing or not an image") == 2
    assert "figure file `figures/none.svg` is missing" in (tmp_path / "report.md").read_text()


def test_plain_meta_and_gif_figures(tmp_path):
    gif = tmp_path / "figures" / "anim.gif"
    gif.parent.mkdir()
    gif.write_bytes(base64.b64decode("R0lGODlhAQABAIAAAP///wAAACH5BAEAAAAALAAAAAABAAEAAAICRAEAOw=="))
    result = sample_result("ex5")
    result = replace(result, figures=[Figure("figures/anim.gif", "An animation.")])
    write_reports([result], Path(tmp_path))
    page = (tmp_path / "index.html").read_text(encoding="utf-8")
    assert 'src="data:image/gif;base64,' in page and "<title>armkit report</title>" in page
