"""``armkit solve`` with a fake kind: atomic output, failed problems, exit codes, summary."""

from __future__ import annotations

import json
import os

import pytest

from armkit import app
from armkit.cli import main
from armkit.report import render


def _entries(folder):
    return sorted(p.name for p in folder.iterdir())


def _solve(*args):
    return main(["solve", *map(str, args)])


def test_solve_writes_the_whole_output(fake_kind, spec_dir, tmp_path, capsys):
    out = tmp_path / "out"
    assert _solve(spec_dir / "a.toml", spec_dir / "b.toml", "-o", out) == 0
    assert _entries(out) == [".armkit-manifest.json", "figures", "index.html", "report.md",
                             "results.json"]
    assert _entries(out / "figures") == ["a_disc.svg", "b_disc.svg"]
    payload = json.loads((out / "results.json").read_text())
    assert [p["id"] for p in payload["problems"]] == ["a", "b"]
    assert {p["status"] for p in payload["problems"]} == {"solved"}
    assert payload["problems"][0]["results"]["Mp_value"] == [[0.5, 0.0], [0.0, 0.5]]
    page = (out / "index.html").read_text()
    assert page.count('<img src="data:image/svg+xml;base64,') == 2
    assert "Fake problem a" in page and "Solve <em>a</em> with <math" in page
    assert _entries(tmp_path) == ["out", "specs"]  # nothing else written beside DIR
    printed = capsys.readouterr().out
    assert "solved" in printed and "1/2 agree" in printed
    assert f"wrote {out}/: index.html, report.md, results.json, 2 figure files" in printed


def test_quick_reaches_the_kinds(fake_kind, spec_dir, tmp_path):
    assert _solve(spec_dir / "a.toml", "-o", tmp_path / "q", "--quick") == 0
    assert _solve(spec_dir / "a.toml", "-o", tmp_path / "f") == 0
    assert [c["quick"] for c in fake_kind] == [True, False]
    assert "quick run" in (tmp_path / "q" / "index.html").read_text()
    assert "full run" in (tmp_path / "f" / "report.md").read_text()


def test_a_crashing_problem_is_marked_failed_and_leaves_no_files(fake_kind, spec_dir, tmp_path,
                                                                 capsys):
    out = tmp_path / "out"
    code = _solve(spec_dir / "a.toml", spec_dir / "crash.toml", spec_dir / "b.toml", "-o", out)
    assert code == 1  # an internal failure
    assert _entries(out / "figures") == ["a_disc.svg", "b_disc.svg"]  # crash_disc.svg is gone
    payload = json.loads((out / "results.json").read_text())
    crash = payload["problems"][1]
    assert crash["status"] == "failed" and crash["results"] == {}
    assert "RuntimeError: fake kind crashed half-way" in crash["error"]
    assert "1 of 3 problems failed" in (out / "index.html").read_text()
    captured = capsys.readouterr()
    assert "error: " in captured.err and "fake kind crashed half-way" in captured.err
    assert "FAILED" in captured.out and "(1 of 3 problems FAILED)" in captured.out
    assert not any(p.name.startswith(".armkit") for p in tmp_path.iterdir())


def test_an_armkit_error_is_bad_input_exit_2(fake_kind, spec_dir, tmp_path, capsys):
    out = tmp_path / "out"
    assert _solve(spec_dir / "sing.toml", spec_dir / "a.toml", "-o", out) == 2
    payload = json.loads((out / "results.json").read_text())
    assert payload["problems"][0]["error"] == (
        "SingularConfigurationError: A D is singular at q = (0, 0, 0)")
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert f"error: {spec_dir / 'sing.toml'}: SingularConfigurationError: A D is singular" in err


def test_a_spec_error_found_while_solving_is_located(fake_kind, spec_dir, tmp_path, capsys):
    late = spec_dir / "late.toml"
    late.write_text('armkit = 1\nkind = "dynamics"\n\n[evaluate]\nmode = "spec-error"\n')
    assert _solve(late, "-o", tmp_path / "out") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == f"error: {late}:5: this value cannot be solved (found while solving)"
    assert [line for line in err if line.startswith("error:")] == err[-1:]


def test_internal_failure_outranks_bad_input(fake_kind, spec_dir, tmp_path):
    assert _solve(spec_dir / "sing.toml", spec_dir / "crash.toml", "-o", tmp_path / "o") == 1


def test_existing_dir_is_replaced_only_when_the_new_output_is_complete(
        fake_kind, spec_dir, tmp_path, monkeypatch):
    out = tmp_path / "out"
    assert _solve(spec_dir / "a.toml", "-o", out) == 0
    before = (out / "results.json").read_text()

    def broken(*args, **kwargs):
        raise RuntimeError("disk full while writing the report")

    monkeypatch.setattr(render, "write_reports", broken)
    assert _solve(spec_dir / "b.toml", "-o", out) == 1
    assert (out / "results.json").read_text() == before
    assert _entries(tmp_path) == ["out", "specs"]  # the staging directory is gone
    monkeypatch.undo()


def test_success_replaces_the_old_output_entirely(fake_kind, spec_dir, tmp_path):
    out = tmp_path / "out"
    assert _solve(spec_dir / "a.toml", "-o", out) == 0
    assert _solve(spec_dir / "b.toml", "-o", out) == 0
    assert _entries(out / "figures") == ["b_disc.svg"]
    assert _entries(tmp_path) == ["out", "specs"]


def test_interrupt_leaves_the_old_output(fake_kind, spec_dir, tmp_path, monkeypatch):
    out = tmp_path / "out"
    assert _solve(spec_dir / "a.toml", "-o", out) == 0

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(app, "solve_read", interrupted)
    assert _solve(spec_dir / "b.toml", "-o", out) == 130
    assert _entries(out / "figures") == ["a_disc.svg"]
    assert _entries(tmp_path) == ["out", "specs"]


def test_bad_input_writes_nothing(fake_kind, spec_dir, tmp_path, capsys):
    bad = spec_dir / "bad.toml"
    bad.write_text('armkit = 1\nkind = "dynamics"\n[evaluate]\nmode = "nope"\n')
    assert _solve(spec_dir / "a.toml", bad, "-o", tmp_path / "out") == 2
    assert not (tmp_path / "out").exists()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {bad}:4: ")


@pytest.mark.parametrize("kind", ["file", "foreign"])
def test_refuses_to_replace_what_is_not_an_armkit_output(fake_kind, spec_dir, tmp_path, kind,
                                                         capsys):
    out = tmp_path / "out"
    if kind == "file":
        out.write_text("my notes")
    else:
        out.mkdir()
        (out / "thesis.tex").write_text("precious")
    assert _solve(spec_dir / "a.toml", "-o", out) == 2
    expected = "is a file, not a folder" if kind == "file" else "refusing to replace it"
    assert expected in capsys.readouterr().err
    assert (out.read_text() if kind == "file" else (out / "thesis.tex").read_text()) in (
        "my notes", "precious")
    assert _entries(tmp_path) == ["out", "specs"]


def test_refuses_the_current_directory(fake_kind, spec_dir, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "results.json").write_text("{}")
    assert _solve(spec_dir / "a.toml", "-o", ".") == 2
    assert "current directory" in capsys.readouterr().err
    assert (tmp_path / "results.json").read_text() == "{}"


def test_output_keeps_the_umask_permissions(fake_kind, spec_dir, tmp_path):
    out = tmp_path / "out"
    old = os.umask(0o022)
    try:
        assert _solve(spec_dir / "a.toml", "-o", out) == 0
    finally:
        os.umask(old)
    assert out.stat().st_mode & 0o777 == 0o755


def test_a_missing_kind_module_fails_that_problem_only(fake_kind, spec_dir, tmp_path,
                                                       monkeypatch):
    import armkit.kinds as problems

    (spec_dir / "other.toml").write_text(
        'armkit = 1\nkind = "interaction-matrix"\ntitle = "Not built"\n')
    monkeypatch.setitem(problems.KIND_PACKAGES, "interaction-matrix", "armkit_no_such_module")
    out = tmp_path / "out"
    assert _solve(spec_dir / "a.toml", spec_dir / "other.toml", "-o", out) == 1
    payload = json.loads((out / "results.json").read_text())
    assert [p["status"] for p in payload["problems"]] == ["solved", "failed"]
    assert "armkit_no_such_module" in payload["problems"][1]["error"]
    assert main(["check", str(spec_dir / "other.toml")]) == 1


def test_figure_name_collisions_are_resolved(fake_kind, spec_dir, tmp_path):
    same = spec_dir / "sub"
    same.mkdir()
    (same / "a.toml").write_text((spec_dir / "a.toml").read_text())
    out = tmp_path / "out"
    assert _solve(spec_dir / "a.toml", same / "a.toml", "-o", out) == 0
    payload = json.loads((out / "results.json").read_text())
    assert [p["id"] for p in payload["problems"]] == ["a", "a-2"]
    assert _entries(out / "figures") == ["a-2_disc.svg", "a_disc.svg"]
    assert (out / "index.html").read_text().count("<img src=\"data:image/svg+xml") == 2
