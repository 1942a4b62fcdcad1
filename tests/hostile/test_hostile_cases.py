"""The hostile-input corpus (issue 20): every ``cases/*.toml`` through check and solve.

Each case file states in its first comment lines what it is (``# hostile case:``), the
exit status expected of ``check`` (``# expect: 0`` or ``2``) and, when ``check`` accepts
but ``solve`` must refuse, ``# solve-expect: 2``; optionally a pattern the one error line
must match (``# match:``), ``# slow: yes`` for a case over ~2 s (skipped by
``make test-fast``) and ``# solve: no`` when only ``check`` runs (a long solve is
covered by a direct test instead). Every case: exit 0 or 2, no traceback, no "internal
failure", one ``error:`` line when refused; a refused case writes nothing; a solved case
writes a report with no script, no ``javascript:`` link and no ``href`` from user text.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from tests.hostile.hostile_helpers import run, snapshot

CASES = sorted((Path(__file__).parent / "cases").glob("*.toml"))


def header(path: Path) -> dict[str, str]:
    """Return the ``# key: value`` lines at the top of a case file."""
    found = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        match = re.match(r"#\s*(hostile case|expect|solve-expect|match|solve|slow):\s*(.*)$",
                         line)
        if not match:
            break
        found[match.group(1)] = match.group(2)
    return found


def test_the_corpus_is_there():
    assert len(CASES) >= 20
    for path in CASES:
        assert {"hostile case", "expect"} <= set(header(path)), path.name


def _clean(status: int, err: str) -> list[str]:
    assert status in (0, 2), err
    assert "Traceback" not in err and "internal failure" not in err, err
    return [line for line in err.splitlines() if line.startswith("error:")]


@pytest.mark.timeout(60)
@pytest.mark.parametrize("path", [
    pytest.param(p, marks=pytest.mark.slow) if header(p).get("slow") == "yes" else p
    for p in CASES], ids=[p.stem for p in CASES])
def test_case(path, tmp_path, monkeypatch):
    info = header(path)
    expect = int(info["expect"])
    case = tmp_path / path.name
    case.write_bytes(path.read_bytes())
    monkeypatch.chdir(tmp_path)
    status, out, err = run(["check", path.name])
    errors = _clean(status, err)
    assert status == expect, (out, err)
    if expect == 2:
        assert len(errors) == 1 and errors[0].startswith(f"error: {path.name}"), err
        assert re.search(info.get("match", ""), errors[0]), (info.get("match"), errors[0])
        before = snapshot(tmp_path)
        status, _, err = run(["solve", path.name, "-o", "OUT"])
        assert status == 2 and len(_clean(status, err)) == 1, err
        assert snapshot(tmp_path) == before  # nothing written
        return
    if info.get("solve", "").startswith("no"):
        return
    status, _, err = run(["solve", path.name, "--quick", "-o", "OUT"])
    errors = _clean(status, err)
    if info.get("solve-expect") == "2":  # found while solving: one line, the run reported
        assert status == 2 and len(errors) == 1, err
        assert re.search(info.get("match", ""), errors[0]), (info.get("match"), errors[0])
        assert (tmp_path / "OUT" / "results.json").is_file()
        return
    assert status == 0, err
    page = (tmp_path / "OUT" / "index.html").read_text(encoding="utf-8")
    markdown = (tmp_path / "OUT" / "report.md").read_text(encoding="utf-8")
    assert "<script" not in page.lower()
    assert not re.search(r"""(href|src)\s*=\s*["']?\s*javascript:""", page, re.IGNORECASE)
    assert "<script" not in markdown.lower()
    assert "](javascript:" not in markdown.lower()
    problem = json.loads((tmp_path / "OUT" / "results.json").read_text())["problems"][0]
    findings = " ".join(problem["findings"])
    assert not re.search(r"\bnan\b", findings), findings  # no NaN stated as a value
    printed = _numbers_as_text(problem["results"])
    assert not printed, printed  # no inf / nan exported as a value
    if path.stem == "cartesian-singular-inf":  # inf without an overflow: undefined, named
        assert problem["results"]["Mp_eigenvalues"] == "undefined"
        assert "eigenvalues of" in findings and 'given as "undefined"' in findings
    if path.stem == "zero-length-links-cartesian":  # undefined, not a claimed property
        assert "M_p is undefined everywhere" in findings and "isotropic at" not in findings
        assert problem["results"]["Mp"].startswith("undefined")
        assert problem["results"]["isotropic"].startswith("does not exist")


def _numbers_as_text(value, name: str = "") -> list[str]:
    """Return the names of results exported as the text of a non-finite number."""
    if isinstance(value, str):
        return [name] if value.strip().lower() in ("inf", "-inf", "nan", "+inf") else []
    if isinstance(value, dict):
        if set(value) == {"sympy", "latex"}:
            return [name] if value["sympy"] in ("oo", "-oo", "zoo", "nan") else []
        return [n for k, v in value.items() for n in _numbers_as_text(v, f"{name}.{k}")]
    if isinstance(value, list):
        return [n for i, v in enumerate(value) for n in _numbers_as_text(v, f"{name}[{i}]")]
    return []


def test_a_dollar_in_a_controller_label_renders_in_matplotlib(tmp_path):
    """The obstacle figures pass labels through mpl_text: '$' and TeX print literally."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from armkit.report.figures import mpl_text

    label = header(Path(__file__).parent / "cases" / "controller-label-dollar.toml")
    text = r"$\frac{a}{$ 100% _x_ \ "
    figure, axes = plt.subplots()
    try:
        axes.set_title(mpl_text(text))
        axes.plot([0, 1], [0, 1], label=mpl_text("cost $5"))
        axes.legend()
        figure.savefig(tmp_path / "label.png")  # mathtext would raise on the bare '$'
        with pytest.raises(ValueError):
            axes.set_title(text)
            figure.savefig(tmp_path / "broken.png")
    finally:
        plt.close(figure)
    assert label["expect"] == "0"


@pytest.mark.parametrize("kind, needle", [
    ("loop", "is a symbolic link in a loop"),
    ("dangling", "is a symbolic link to 'nowhere.toml', which does not exist"),
    ("utf32", "file is UTF-32 text (expected UTF-8)"),
    ("utf16", "file is UTF-16 text (expected UTF-8)"),
])
def test_unclear_file_messages_are_clear(tmp_path, monkeypatch, kind, needle):
    monkeypatch.chdir(tmp_path)
    if kind == "loop":
        Path("a.toml").symlink_to("b.toml")
        Path("b.toml").symlink_to("a.toml")
    elif kind == "dangling":
        Path("a.toml").symlink_to("nowhere.toml")
    else:
        Path("a.toml").write_bytes('armkit = 1\n'.encode("utf-32" if kind == "utf32"
                                                          else "utf-16"))
    status, _, err = run(["check", "a.toml"])
    assert status == 2 and len(err.splitlines()) == 1 and needle in err, err
