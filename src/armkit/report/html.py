"""``index.html``: one self-contained page (inline CSS, MathML, figures as ``data:`` URIs).

No JavaScript, no external resource: a Content-Security-Policy in the page forbids any
fetch but ``data:`` images, so the report opens offline and leaks nothing.
"""

from __future__ import annotations

import html
from importlib import resources
from pathlib import Path
from typing import Sequence

from armkit.report.document import (
    INTRODUCTION,
    SUMMARY_HEADING,
    VERIFICATION,
    ReportMeta,
    anchor,
    difference,
    disagreements,
    failed,
    reader_findings,
    reference_summary,
    sections,
    status_word,
)
from armkit.report.figures import data_uri, figure_file
from armkit.report.markup import block_html, inline_html
from armkit.report.mathml import to_mathml
from armkit.report.values import key_html, value_html
from armkit.results import ProblemResult

CSP = "default-src 'none'; img-src data:; style-src 'unsafe-inline'"


def stylesheet() -> str:
    """Return the report's CSS (``report.css``, shipped with the package)."""
    return resources.files("armkit.report").joinpath("report.css").read_text(encoding="utf-8")


def _esc(text: str) -> str:
    return html.escape(str(text), quote=True)


def _toc(results: Sequence[ProblemResult]) -> str:
    items = [f'<li><a href="#differences">{SUMMARY_HEADING}</a></li>',
             '<li><a href="#introduction">About this report</a></li>']
    for result in results:
        subs = "".join(f'<li><a href="#{anchor(result, key)}">{heading}</a></li>'
                       for key, heading in sections(result))
        mark = ' <span class="badge badge-failed">failed</span>' if failed(result) else ""
        items.append(f'<li><a href="#{anchor(result)}"><span class="pid">{_esc(result.id)}'
                     f"</span> {inline_html(result.title)}</a>{mark}<ol>{subs}</ol></li>")
    return ('<nav class="toc" aria-label="Contents"><h2>Contents</h2><ol>'
            + "".join(items) + "</ol></nav>")


def _overview(results: Sequence[ProblemResult], meta: ReportMeta) -> str:
    rows = []
    for result in results:
        status = status_word(result)
        seconds = meta.durations.get(result.id)
        time_cell = f"{seconds:.1f} s" if seconds is not None else "—"
        key = (_esc(" ".join(result.error.split())) if failed(result)
               else inline_html(result.summary) if result.summary else "—")
        rows.append(
            f'<tr class="status-{status}">'
            f'<td><a href="#{anchor(result)}">{_esc(result.id)}</a></td>'
            f"<td>{inline_html(result.title)}</td><td><code>{_esc(result.kind)}</code></td>"
            f'<td><span class="badge badge-{status}">{status}</span></td><td>{key}</td>'
            f"<td>{_esc(reference_summary(result))}</td><td class=\"num\">{time_cell}</td></tr>")
    head = ("<tr><th>problem</th><th>title</th><th>kind</th><th>status</th><th>key numbers</th>"
            "<th>references</th><th>time</th></tr>")
    return (f'<div class="table-wrap"><table class="overview"><thead>{head}</thead>'
            f'<tbody>{"".join(rows)}</tbody></table></div>')


def _introduction(results: Sequence[ProblemResult], meta: ReportMeta) -> str:
    n_failed = sum(1 for r in results if failed(r))
    status = (f'<p class="run-status run-failed"><strong>{n_failed} of {len(results)} '
              "problems failed</strong>; their sections say why and hold no partial "
              "results.</p>" if n_failed else "")
    return ('<section id="introduction" class="introduction"><h2>About this report</h2>'
            f"<p>{inline_html(INTRODUCTION)}</p><h3>How each result was verified</h3>"
            f"<p>{inline_html(VERIFICATION)}</p>{status}<h3>Overview</h3>"
            f"{_overview(results, meta)}</section>")


def summary_html(results: Sequence[ProblemResult]) -> str:
    """Return the section that lists every disagreement: stated, computed, why."""
    found = disagreements(results)
    if not found:
        checked = sum(len(r.references) for r in results)
        body = (f"<p>Every one of the {checked} stated answers agrees with armkit.</p>"
                if checked else "<p>No problem states answers to compare with.</p>")
    else:
        rows = "".join(
            f'<li class="difference"><p class="what"><a href="#{anchor(r, "references")}">'
            f'<span class="pid">{_esc(r.id)}</span></a> {key_html(ref.name, True)}</p>'
            f'<div class="pair"><div><p class="label">stated</p><div class="value">'
            f'{value_html(ref.stated)}</div></div><div><p class="label">computed</p>'
            f'<div class="value">{value_html(ref.computed)}</div></div></div>'
            f'<p class="reason"><span class="label">why</span> {inline_html(ref.detail)}</p>'
            "</li>" for r, ref in found)
        body = (f"<p>{len(found)} stated answer{'s' if len(found) != 1 else ''} "
                "disagree with armkit's computation. One entry each: the stated value, the "
                "computed one and the reason; the problem's reference comparison has the "
                f'details.</p><ol class="differences">{rows}</ol>')
    return (f'<section id="differences" class="differences"><h2>{SUMMARY_HEADING}</h2>'
            f"{body}</section>")


def _steps(result: ProblemResult) -> str:
    items = []
    for step in result.steps:
        equations = "".join(f'<div class="math-display">{to_mathml(eq, display=True)}</div>'
                            for eq in step.equations if eq.strip())
        text = block_html(step.text, heading_offset=4) if step.text.strip() else ""
        items.append(f'<li class="step"><h4>{inline_html(step.title)}</h4>{text}{equations}</li>')
    return f'<ol class="steps">{"".join(items)}</ol>'


def _results_table(result: ProblemResult) -> str:
    rows = "".join(f"<dt>{key_html(name, True)}</dt><dd>{value_html(value)}</dd>"
                   for name, value in result.results.items())
    return f'<dl class="results">{rows}</dl>'


def _references_table(result: ProblemResult) -> str:
    """Return one card per reference: verdict and reason first, then the two values."""
    agree = sum(1 for ref in result.references if ref.agrees)
    cards = [f'<p class="ref-count">{agree} of {len(result.references)} stated answers agree '
             "with armkit.</p>"]
    for ref in result.references:
        verdict = "agrees" if ref.agrees else "disagrees"
        mark = "✔" if ref.agrees else "✘"
        delta = None if ref.agrees else difference(ref.stated, ref.computed)
        delta_html = ("" if delta is None else
                      '<div class="ref-difference"><p class="label">computed − stated</p>'
                      f'<div class="value">{value_html(delta)}</div></div>')
        cards.append(
            f'<div class="ref ref-{verdict}"><p class="ref-head">{key_html(ref.name, True)} '
            f'<span class="verdict verdict-{verdict}">{mark} {verdict}</span></p>'
            f'<p class="reason">{inline_html(ref.detail)}</p><div class="ref-values">'
            f'<div><p class="label">stated</p><div class="value">{value_html(ref.stated)}</div>'
            f'</div><div><p class="label">computed</p><div class="value">'
            f"{value_html(ref.computed)}</div></div>{delta_html}</div></div>")
    return f'<div class="references">{"".join(cards)}</div>'


def figure_label(result: ProblemResult, index: int) -> str:
    """Return ``Figure ex3.1``: the label both reports give a problem's ``index``-th figure."""
    return f"Figure {result.id}.{index}"


def _figures(result: ProblemResult, directory: Path) -> str:
    out = []
    for index, figure in enumerate(result.figures, start=1):
        caption = f"<strong>{figure_label(result, index)}.</strong> {inline_html(figure.caption)}"
        path = figure_file(figure, directory)
        try:
            uri = data_uri(path) if path is not None else None
        except ValueError:
            uri = None
        if uri is None:
            out.append(f'<figure class="figure missing"><p class="missing-figure">figure file '
                       f"<code>{_esc(figure.path)}</code> is missing or not an image</p>"
                       f"<figcaption>{caption}</figcaption></figure>")
            continue
        out.append(f'<figure class="figure" id="{anchor(result, f"fig{index}")}">'
                   f'<img src="{uri}" alt="{_esc(figure.caption)}" loading="eager">'
                   f"<figcaption>{caption}</figcaption></figure>")
    return "".join(out)


def problem_html(result: ProblemResult, directory: Path) -> str:
    """Return the ``<section>`` of one problem (solved or failed)."""
    status = status_word(result)
    parts = [f'<section class="problem status-{status}" id="{anchor(result)}">',
             f'<h2><span class="pid">{_esc(result.id)}</span> {inline_html(result.title)}</h2>',
             f'<p class="problem-meta"><span class="badge badge-{status}">{status}</span> '
             f"kind <code>{_esc(result.kind)}</code> · spec <code>{_esc(result.spec)}</code>"
             + (f" · {inline_html(result.summary)}" if result.summary and not failed(result)
                else "") + "</p>"]
    for key, heading in sections(result):
        if key == "statement":
            body = f'<div class="statement">{block_html(result.statement)}</div>'
        elif key == "failure":
            body = (f'<div class="failure"><p>This problem could not be solved:</p>'
                    f"<pre>{_esc(result.error)}</pre><p>No partial results of it are shown "
                    "and none of its files were kept.</p></div>")
        elif key == "derivation":
            body = _steps(result)
        elif key == "results":
            body = _results_table(result)
        elif key == "references":
            body = _references_table(result)
        elif key == "findings":
            body = ('<ul class="findings">' + "".join(f"<li>{inline_html(f)}</li>"
                                                       for f in reader_findings(result))
                    + "</ul>")
        else:
            body = _figures(result, directory)
        parts.append(f'<section class="part part-{key}" id="{anchor(result, key)}">'
                     f"<h3>{heading}</h3>{body}</section>")
    parts.append("</section>")
    return "".join(parts)


def render_html(results: Sequence[ProblemResult], directory: Path,
                meta: ReportMeta | None = None) -> str:
    """Return the whole ``index.html`` page.

    Parameters
    ----------
    results : sequence of ProblemResult
        The problems, in report order.
    directory : Path
        The output directory the figure paths are relative to.
    meta : ReportMeta, optional
        Title, date and run information.
    """
    meta = meta or ReportMeta()
    subtitle = f'<p class="subtitle">{inline_html(meta.subtitle)}</p>' if meta.subtitle else ""
    body = "".join(problem_html(r, directory) for r in results)
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en"><head><meta charset="utf-8">'
        f'<meta http-equiv="Content-Security-Policy" content="{CSP}">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f'<meta name="generator" content="armkit"><title>{_esc(meta.title)}</title>'
        f"<style>{stylesheet()}</style></head><body>"
        f'<header class="report-header"><h1>{inline_html(meta.title)}</h1>{subtitle}'
        f'<p class="run">{_esc(meta.run_line)}</p></header>'
        f'<div class="layout">{_toc(results)}<main>{summary_html(results)}'
        f"{_introduction(results, meta)}{body}</main>"
        "</div>"
        f'<footer><p>{_esc(meta.run_line)}. Math is MathML; figures are embedded; the page '
        "needs no network and runs no script.</p></footer></body></html>\n"
    )
