"""``report.md``: the report's content for a code host.

Math as ``$...$``/``$$...$$``, figures as relative image links into ``figures/``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from armkit.report.document import (
    INTRODUCTION,
    SUMMARY_HEADING,
    VERIFICATION,
    ReportMeta,
    difference,
    disagreements,
    failed,
    reader_findings,
    reference_summary,
    sections,
    status_word,
)
from armkit.report.figures import figure_file
from armkit.report.markup import safe_markdown
from armkit.report.values import flatten, grid, key_markdown, md_cell, value_markdown
from armkit.results import ProblemResult


def _slug(heading: str) -> str:
    """Return the anchor a code host gives a heading (lower case, spaces to dashes)."""
    keep = [c for c in heading.lower() if c.isalnum() or c in " -_"]
    return "".join(keep).strip().replace(" ", "-")


def _heading(result: ProblemResult) -> str:
    return f"{result.id}: {_one_line(result.title)}"


def _one_line(text: str) -> str:
    """User text for a heading or a cell: one line, no raw HTML, no unsafe links."""
    return safe_markdown(" ".join(str(text).split()))


def _statement(text: str) -> str:
    """Shift the statement's own headings down so they nest under the problem's."""
    lines = []
    for line in safe_markdown(text.strip()).splitlines():
        stripped = line.lstrip()
        if stripped.startswith("#"):
            level = len(stripped) - len(stripped.lstrip("#"))
            line = "#" * min(6, level + 3) + stripped[level:]
        lines.append(line)
    return "\n".join(lines)


def _display_math(tex: str) -> str:
    return "$$\n" + tex.strip() + "\n$$"


def _table(head: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def _overview(results: Sequence[ProblemResult], meta: ReportMeta) -> str:
    rows = []
    for r in results:
        seconds = meta.durations.get(r.id)
        key = " ".join(r.error.split()) if failed(r) else (r.summary or "—")
        rows.append([f"[{r.id}](#{_slug(_heading(r))})", md_cell(_one_line(r.title)), f"`{r.kind}`",
                     f"**{status_word(r)}**", md_cell(key), reference_summary(r),
                     f"{seconds:.1f} s" if seconds is not None else "—"])
    return _table(["problem", "title", "kind", "status", "key numbers", "references", "time"],
                  rows)


def _difference_cell(ref) -> str:
    delta = None if ref.agrees else difference(ref.stated, ref.computed)
    return "" if delta is None else value_markdown(delta)


def summary_markdown(results: Sequence[ProblemResult]) -> list[str]:
    """Return the lines of the section that lists every disagreement."""
    found = disagreements(results)
    out = [f"## {SUMMARY_HEADING}", ""]
    if not found:
        checked = sum(len(r.references) for r in results)
        out += [f"Every one of the {checked} stated answers agrees with armkit." if checked
                else "No problem states answers to compare with.", ""]
        return out
    out += [f"{len(found)} stated answer{'s' if len(found) != 1 else ''} disagree with "
            "armkit's computation: the stated value, the computed one and the reason.", ""]
    rows = [[f"[{r.id}](#{_slug(_heading(r))})", key_markdown(ref.name, True),
             value_markdown(ref.stated), value_markdown(ref.computed), md_cell(ref.detail)]
            for r, ref in found]
    out += [_table(["problem", "answer", "stated", "computed", "why they differ"], rows), ""]
    return out


def problem_markdown(result: ProblemResult, directory: Path) -> str:
    """Return the Markdown of one problem (solved or failed)."""
    out = [f"## {_heading(result)}", "",
           f"**{status_word(result)}** · kind `{result.kind}` · spec `{result.spec}`"
           + (f" · {result.summary}" if result.summary and not failed(result) else ""), ""]
    for key, heading in sections(result):
        out += [f"### {heading}", ""]
        if key == "statement":
            out += [_statement(result.statement), ""]
        elif key == "failure":
            out += ["This problem could not be solved:", "", "```text",
                    result.error.strip(), "```", "",
                    "No partial results of it are shown and none of its files were kept.", ""]
        elif key == "derivation":
            for number, step in enumerate(result.steps, start=1):
                out += [f"#### {number}. {step.title}", ""]
                if step.text.strip():
                    out += [step.text.strip(), ""]
                for equation in step.equations:
                    if equation.strip():
                        out += [_display_math(equation), ""]
        elif key == "results":
            grids = {name: grid(value) for name, value in result.results.items()}
            plain = {name: value for name, value in result.results.items() if not grids[name]}
            if plain:
                rows = [[key_markdown(name, True), value_markdown(value)]
                        for name, value in flatten(plain)]
                out += [_table(["result", "value"], rows), ""]
            for name, found in grids.items():
                if found:
                    columns, names = found
                    rows = [[key_markdown(row)] + [value_markdown(c[row]) if row in c else ""
                                                   for c in columns.values()] for row in names]
                    out += [f"{key_markdown(name, True)}:", "",
                            _table([""] + [key_markdown(c) for c in columns], rows), ""]
        elif key == "references":
            rows = [[key_markdown(ref.name, True), value_markdown(ref.stated),
                     value_markdown(ref.computed), _difference_cell(ref),
                     "✔ agrees" if ref.agrees else "✘ **disagrees**", md_cell(ref.detail)]
                    for ref in result.references]
            out += [_table(["answer", "stated", "computed", "computed − stated", "verdict",
                            "reason"], rows), ""]
        elif key == "findings":
            out += [f"- {' '.join(finding.split())}" for finding in reader_findings(result)]
            out += [""]
        else:
            for index, figure in enumerate(result.figures, start=1):
                label = f"Figure {result.id}.{index}"
                if figure_file(figure, directory) is None:
                    out += [f"*{label}: figure file `{figure.path}` is missing.*", ""]
                    continue
                alt = " ".join(figure.caption.replace("]", ")").replace("[", "(").split())
                caption = safe_markdown(figure.caption)
                out += [f"![{alt}]({figure.path})", "", f"*{label}.* {caption}", ""]
    return "\n".join(out)


def render_markdown(results: Sequence[ProblemResult], directory: Path,
                    meta: ReportMeta | None = None) -> str:
    """Return the whole ``report.md``."""
    meta = meta or ReportMeta()
    out = [f"# {_one_line(meta.title)}", ""]
    if meta.subtitle:
        out += [_one_line(meta.subtitle), ""]
    out += [f"*{meta.run_line}*", "", "## Contents", "",
            f"- [{SUMMARY_HEADING}](#{_slug(SUMMARY_HEADING)})",
            "- [About this report](#about-this-report)"]
    for r in results:
        out.append(f"- [{_heading(r)}](#{_slug(_heading(r))})"
                   + (" — **failed**" if failed(r) else ""))
    out += ["", *summary_markdown(results), "## About this report", "", INTRODUCTION, "",
            "### How each result was verified", "", VERIFICATION, ""]
    n_failed = sum(1 for r in results if failed(r))
    if n_failed:
        out += [f"**{n_failed} of {len(results)} problems failed**; their sections say why "
                "and hold no partial results.", ""]
    out += ["### Overview", "", _overview(results, meta), ""]
    for r in results:
        out += [problem_markdown(r, directory), ""]
    return "\n".join(out).rstrip() + "\n"
