"""End to end: the ``armkit`` command in a child process, with the fake kind and on the exam.

The exam test runs only when every kind module the built-in set needs imports and the set
holds all five exercises; otherwise it is skipped saying which piece is missing.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import jsonschema
import pytest
from report_helpers import READER_PROBE, probe_page

import armkit.app
from armkit.kinds import KIND_PACKAGES
from armkit.spec import DEFAULT_SET, builtin_sets
from armkit.spec.document import load_spec

pytestmark = pytest.mark.slow  # the whole exam, a child process and Chromium

HELPERS = Path(__file__).parent

SITECUSTOMIZE = f"""
import sys, types
sys.path.insert(0, {str(HELPERS)!r})
import armkit.kinds as problems
import report_helpers as helpers
module = types.ModuleType("armkit_test_fake_kind")
module.KIND = problems.Kind("dynamics", (), read=helpers.fake_validate, solve=helpers.fake_solve)
sys.modules["armkit_test_fake_kind"] = module
problems.KIND_PACKAGES["dynamics"] = "armkit_test_fake_kind"
"""


def _run(args, cwd, extra_path=None, timeout=600):
    env = dict(os.environ, COLUMNS="120")
    env.pop("ARMKIT_DEBUG", None)
    if extra_path:
        env["PYTHONPATH"] = os.pathsep.join([str(extra_path), env.get("PYTHONPATH", "")])
    return subprocess.run([sys.executable, "-m", "armkit", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout,
                          stdin=subprocess.DEVNULL)


def test_armkit_solve_in_a_child_process(spec_dir, tmp_path):
    site = tmp_path / "site"
    site.mkdir()
    (site / "sitecustomize.py").write_text(SITECUSTOMIZE, encoding="utf-8")
    done = _run(["solve", str(spec_dir / "a.toml"), str(spec_dir / "crash.toml")], tmp_path,
                site, timeout=120)
    assert done.returncode == 1, done.stderr
    out = tmp_path / "armkit-out"  # the default DIR, in the working directory
    assert sorted(p.name for p in out.iterdir()) == [".armkit-manifest.json", "figures",
                                                     "index.html", "report.md",
                                                     "results.json"]
    assert "error: " in done.stderr and "Traceback" not in done.stderr
    assert "FAILED" in done.stdout and "(1 of 2 problems FAILED)" in done.stdout


def _exam_or_skip() -> list:
    specs = builtin_sets().get(DEFAULT_SET, [])
    if len(specs) < 5:
        pytest.skip(f"{DEFAULT_SET} holds {len(specs)} of its 5 exercises so far")
    for path in specs:
        kind = load_spec(f"{DEFAULT_SET}/{path.stem}").kind
        pytest.importorskip(KIND_PACKAGES[kind], reason=f"{path.stem}: kind {kind} not built yet")
    return specs


@pytest.fixture(scope="module")
def exam_output(tmp_path_factory):
    specs = _exam_or_skip()
    work = tmp_path_factory.mktemp("exam")
    done = _run(["solve", "--quick", "-o", "out"], work)
    return specs, work / "out", done


@pytest.mark.timeout(900)
def test_the_exam_solves_end_to_end(exam_output):
    specs, out, done = exam_output
    assert done.returncode == 0, done.stderr[-2000:]
    payload = json.loads((out / "results.json").read_text())
    schema = json.loads((Path(armkit.app.__file__).parent / "results.schema.json").read_text())
    jsonschema.validate(payload, schema)  # written by a child process: not seen by conftest
    problems = payload["problems"]
    assert [p["id"] for p in problems] == [p.stem for p in specs]
    for problem in problems:
        assert problem["status"] == "solved"
        assert problem["results"] and problem["findings"]
    assert any(problem["references"] for problem in problems)
    text = (out / "report.md").read_text()
    for problem in problems:
        assert f"## {problem['id']}: " in text
    for line in (p["id"] for p in problems):
        assert any(row.lstrip().startswith(line) for row in done.stdout.splitlines())


@pytest.mark.timeout(300)
def test_the_exam_report_renders_in_chromium(exam_output, chromium_profile):
    _, out, done = exam_output
    if done.returncode != 0:
        pytest.skip("the exam did not solve (see test_the_exam_solves_end_to_end)")
    facts = probe_page(out / "index.html", chromium_profile)
    assert facts["mathCount"] > 50 and facts["zeroSizeMath"] == 0
    assert facts["fracStacked"] == facts["fracCount"]
    assert facts["images"] and all(i["w"] > 0 for i in facts["images"])
    assert all(url.startswith(("file:", "data:")) for url in facts["requests"])
    assert facts["violations"] == [] and facts["scripts"] == 0




KEY_LIKE = re.compile(r"\b[A-Za-z][A-Za-z0-9]*_(?:[a-z]{2,}\w*)\b")
"""An internal result key in running text (``detJ_meaning``, ``M_value``, ``path_error``)."""


@pytest.mark.timeout(300)
def test_the_exam_report_reads_as_a_document(exam_output, chromium_profile):
    """What a reader sees: typeset math, the differences first, captions, nothing clipped."""
    _, out, done = exam_output
    if done.returncode != 0:
        pytest.skip("the exam did not solve (see test_the_exam_solves_end_to_end)")
    facts = probe_page(out / "index.html", chromium_profile, READER_PROBE, width=1280)
    text = facts["visibleText"]
    assert "**" not in text
    assert KEY_LIKE.findall(text) == []
    # the summary opens the report and lists each disagreement once, with stated/computed
    assert facts["summaryTop"] == "differences"
    payload = json.loads((out / "results.json").read_text())
    expected = [(p["id"], r["name"]) for p in payload["problems"] for r in p["references"]
                if not r["agrees"]]
    assert expected, "the exam's stated solution has known slips"
    assert [(row[0], key) for row, key in zip(facts["rows"], facts["rowKeys"],
                                              strict=True)] == expected
    # each: problem, stated, computed, reason (math has no text content: its markup counts)
    assert all(len(row) == 4 and all(cell for cell in row) for row in facts["rows"])
    # every figure and image has a caption
    assert facts["figures"] and all(length > 0 for length in facts["figures"])
    assert all(image["caption"] > 0 and image["alt"] > 0 for image in facts["images"])
    # nothing runs off the 1280 px page or hides behind a clipping box
    assert facts["pageWidth"] <= facts["width"], facts["pageWidth"]
    assert facts["clippedCount"] == 0, facts["clipped"]
    # the terminal summary lists them too
    assert done.stdout.count("Where the stated solution differs") == 1
    for pid, name in expected:
        assert any(line.strip().startswith(pid) and "stated" in line
                   for line in done.stdout.splitlines()), (pid, name)
