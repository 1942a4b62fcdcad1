"""LaTeX to MathML for the HTML report (latex2mathml: no JavaScript, works offline).

A formula that latex2mathml cannot read is shown as its LaTeX source in a ``<code>``
element (class ``tex-fallback``), so one odd formula never breaks the report.
"""

from __future__ import annotations

import html
import importlib.metadata
import re
from functools import lru_cache

from latex2mathml.converter import convert

from armkit.store import remembered, source_digest

# Commands that latex2mathml does not know, rewritten to ones it does.
_REWRITES = (
    (re.compile(r"\\bm\b"), r"\\boldsymbol"),
    (re.compile(r"\\eqref\{[^}]*\}"), ""),
    # links and HTML hooks from user text never reach the MathML: \href{url}{x} shows x
    (re.compile(r"\\(?:href|url|class|cssId|style|data|htmlData|htmlClass|htmlId|"
                r"htmlStyle)\s*\{[^{}]*\}"), ""),
    (re.compile(r"\\label\{[^}]*\}"), ""),
    (re.compile(r"\\nonumber\b"), ""),
    (re.compile(r"\\notag\b"), ""),
    # latex2mathml puts the delimiters of pmatrix/bmatrix/vmatrix and the matrix as separate
    # children of <msup> (a superscript then sits on the baseline): use stretchy delimiters
    # around a plain matrix, which it groups in one <mrow>.
    (re.compile(r"\\begin\{pmatrix\}"), r"\\left(\\begin{matrix}"),
    (re.compile(r"\\end\{pmatrix\}"), r"\\end{matrix}\\right)"),
    (re.compile(r"\\begin\{bmatrix\}"), r"\\left[\\begin{matrix}"),
    (re.compile(r"\\end\{bmatrix\}"), r"\\end{matrix}\\right]"),
    (re.compile(r"\\begin\{vmatrix\}"), r"\\left|\\begin{matrix}"),
    (re.compile(r"\\end\{vmatrix\}"), r"\\end{matrix}\\right|"),
)


_UNSAFE_ATTRIBUTE = re.compile(
    r"""\s(?:href|xlink:href|src|on\w+)\s*=\s*("[^"]*"|'[^']*')""", re.IGNORECASE)
"""Attributes that could link, load or run something: never kept in the MathML."""


def normalize_latex(source: str) -> str:
    r"""Rewrite the few LaTeX commands latex2mathml lacks into equivalent ones.

    Examples
    --------
    >>> normalize_latex(r"\bm{q} \label{eq:a}")
    '\\boldsymbol{q}'
    """
    text = source
    for pattern, replacement in _REWRITES:
        text = pattern.sub(replacement, text)
    return text.strip()


@lru_cache(maxsize=8192)
def to_mathml(source: str, display: bool = False) -> str:
    r"""Return a ``<math>`` element for LaTeX ``source`` (or a ``<code>`` fallback).

    Parameters
    ----------
    source : str
        LaTeX math without delimiters.
    display : bool
        Block (display) math when true, inline otherwise.

    Examples
    --------
    >>> to_mathml("x^2").startswith('<math alttext="x^2" xmlns=')
    True
    >>> 'class="tex-fallback"' in to_mathml(r"\frac{1}{")
    True
    """
    text = normalize_latex(source)
    if not text:
        return ""
    if len(text) < STORED_LENGTH:
        return _convert(source, text, display)
    return remembered("printed", ("mathml", text, str(display), _release(),
                                  source_digest(__file__)),
                      lambda: _convert(source, text, display))


STORED_LENGTH = 2000
"""Formulas of at least this many characters are converted once and kept on disk (the
MathML of a 6-DOF arm's Coriolis terms takes seconds): :func:`armkit.store.remembered`,
keyed by the LaTeX, this module's source and latex2mathml's release."""


def _release() -> str:
    try:
        return importlib.metadata.version("latex2mathml")
    except importlib.metadata.PackageNotFoundError:  # pragma: no cover - a dependency
        return "unknown"


def _convert(source: str, text: str, display: bool) -> str:
    try:
        markup = convert(text, display="block" if display else "inline")
    except Exception:  # latex2mathml raises many types; any of them means "cannot read"
        return fallback(source, display)
    markup = _UNSAFE_ATTRIBUTE.sub("", markup)
    # The TeX source rides along in ``alttext`` (accessibility, copy/paste, tests).
    return markup.replace("<math ", f'<math alttext="{html.escape(text, quote=True)}" ', 1)


def fallback(source: str, display: bool) -> str:
    """Return the LaTeX source as code, for a formula that could not be converted."""
    tag = "pre" if display else "code"
    return f'<{tag} class="tex-fallback">{html.escape(source)}</{tag}>'
