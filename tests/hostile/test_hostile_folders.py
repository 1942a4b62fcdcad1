"""Hostile output folders for ``armkit solve -o DIR`` (issue 20).

Every case: exit 0 or 2, one ``error:`` line naming DIR (never a traceback), and every
user file still there byte for byte; the previous armkit report stays intact when a
run fails.
"""

from __future__ import annotations

import errno
import json
import os
import tempfile
from pathlib import Path

import pytest
from tests.hostile.hostile_helpers import GOOD, run, snapshot

from armkit import app, outdir

pytestmark = pytest.mark.usefixtures("cheap_solve")


@pytest.fixture
def cheap_solve(monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "spec.toml").write_text(GOOD, encoding="utf-8")


def _refused(argv, *needles):
    status, _, err = run(argv)
    lines = [line for line in err.splitlines() if not line.startswith("✔ ")]  # progress
    assert status == 2, err
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    return lines[0]


def _first_run(target="out") -> dict[str, bytes]:
    status, _, err = run(["solve", "spec.toml", "-o", target])
    assert status == 0, err
    return snapshot(Path(target))


def test_a_run_writes_a_manifest_of_every_file():
    files = _first_run()
    manifest = json.loads(files[outdir.MANIFEST])
    assert set(manifest["files"]) == {k for k, v in files.items() if v != b"/"} - {
        outdir.MANIFEST}
    assert manifest["folders"] == ["figures"]
    assert {"results.json", "index.html", "report.md"} <= set(manifest["files"])
    assert manifest["armkit"] and manifest["format"] == 1


def test_a_rerun_replaces_its_own_output():
    _first_run()
    status, _, err = run(["solve", "spec.toml", "-o", "out"])
    assert status == 0, err
    assert not [p for p in Path(".").iterdir() if p.name.startswith(".armkit-")]


def test_a_project_folder_with_results_json_is_refused():
    project = Path("project")
    (project / "data").mkdir(parents=True)
    (project / "results.json").write_text("{}", encoding="utf-8")
    (project / "thesis.tex").write_text("\\chapter{mine}", encoding="utf-8")
    (project / "data" / "run1.csv").write_text("1,2\n", encoding="utf-8")
    before = snapshot(project)
    _refused(["solve", "spec.toml", "-o", "project"], "no armkit manifest", "data")
    assert snapshot(project) == before


def test_the_spec_being_solved_inside_the_output_is_refused():
    folder = Path("out")
    folder.mkdir()
    (folder / "my_robot_v2.toml").write_text(GOOD, encoding="utf-8")
    (folder / "NOTES.md").write_text("notes", encoding="utf-8")
    before = snapshot(folder)
    _refused(["solve", "out/my_robot_v2.toml", "-o", "out"], "holds the spec being solved")
    assert snapshot(folder) == before


@pytest.mark.parametrize("change", ["added", "edited", "folder", "link"])
def test_a_foreign_entry_in_an_armkit_output_is_named(change):
    _first_run()
    out = Path("out")
    if change == "added":
        (out / "figures" / "zz-mine.txt").write_text("mine", encoding="utf-8")
        needle = "figures/zz-mine.txt"
    elif change == "edited":
        (out / "report.md").write_text("edited by hand", encoding="utf-8")
        needle = "'report.md', changed since armkit wrote it"
    elif change == "folder":
        (out / "extra").mkdir()
        needle = "'extra'"
    else:
        (out / "link").symlink_to("/etc/passwd")
        needle = "'link'"
    before = snapshot(out)
    _refused(["solve", "spec.toml", "-o", "out"], needle, "refusing")
    assert snapshot(out) == before


def test_a_file_added_while_solving_is_kept(monkeypatch):
    _first_run()
    real = app.solve_read

    def solve_and_add(*args, **kwargs):
        Path("out/late.txt").write_text("added meanwhile", encoding="utf-8")
        return real(*args, **kwargs)

    monkeypatch.setattr(app, "solve_read", solve_and_add)
    _refused(["solve", "spec.toml", "-o", "out"], "late.txt", "added while solving")
    assert Path("out/late.txt").read_text(encoding="utf-8") == "added meanwhile"
    assert not [p for p in Path(".").iterdir() if p.name.startswith(".armkit-")]


@pytest.mark.parametrize("where", ["proc", "too-long", "not-a-dir", "file", "sys"])
def test_os_errors_on_the_output_path_are_one_line(where):
    target = {"proc": "/proc/armkit-out/x", "too-long": "o" * 300,
              "not-a-dir": "spec.toml/out", "file": "spec.toml.out",
              "sys": "/sys/armkit-out"}[where]
    if where == "file":
        Path(target).write_text("mine", encoding="utf-8")
    before = snapshot(Path("."))
    _refused(["solve", "spec.toml", "-o", target], target)
    assert snapshot(Path(".")) == before


def test_a_read_only_folder(monkeypatch):
    def read_only(*args, **kwargs):
        raise OSError(errno.EROFS, "Read-only file system")

    monkeypatch.setattr(tempfile, "mkdtemp", read_only)
    _refused(["solve", "spec.toml", "-o", "ro/out"], "ro/out", "Read-only file system")


@pytest.mark.skipif(os.geteuid() == 0, reason="root ignores folder permissions")
def test_a_read_only_folder_for_real():  # pragma: no cover - CI runs as root
    Path("ro").mkdir(mode=0o555)
    _refused(["solve", "spec.toml", "-o", "ro/out"], "ro/out")


def test_a_full_disk_keeps_the_previous_report(monkeypatch):
    before = _first_run()

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(app, "write_results", full)
    _refused(["solve", "spec.toml", "-o", "out"], "out", "no space left", "unchanged")
    assert snapshot(Path("out")) == before
    assert not [p for p in Path(".").iterdir() if p.name.startswith(".armkit-")]


def test_a_failing_final_rename_keeps_the_previous_report(monkeypatch):
    before = _first_run()
    real = os.rename
    calls = []

    def rename(src, dst):
        calls.append((src, dst))
        if Path(src).name.startswith(".armkit-staging-"):  # staging -> target
            raise OSError(errno.EIO, "Input/output error")
        return real(src, dst)

    monkeypatch.setattr(outdir.os, "rename", rename)
    _refused(["solve", "spec.toml", "-o", "out"], "Input/output error", "unchanged")
    assert snapshot(Path("out")) == before


@pytest.mark.parametrize("link", ["folder", "loop", "dangling"])
def test_symbolic_links_as_the_output(link):
    if link == "folder":
        Path("real").mkdir()
        (Path("real") / "mine.txt").write_text("mine", encoding="utf-8")
        Path("out").symlink_to("real", target_is_directory=True)
        needle = "is a symbolic link to a folder"
    elif link == "loop":
        Path("out").symlink_to("out2")
        Path("out2").symlink_to("out")
        needle = "in a loop"
    else:
        Path("out").symlink_to("nowhere")
        needle = "dangling"
    before = snapshot(Path("."))
    _refused(["solve", "spec.toml", "-o", "out"], needle)
    assert snapshot(Path(".")) == before
