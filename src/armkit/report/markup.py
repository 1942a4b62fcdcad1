r"""A small Markdown subset with TeX math, rendered to HTML (statements, steps, captions).

What it reads — enough for an exam statement copied from a solution sheet:

- paragraphs (blank-line separated), headings ``#`` .. ``######`` (shifted down so they
  nest under the section that holds them), ``-``/``*`` and ``1.`` lists, ``---`` rules,
  pipe tables (``| a | b |`` rows, the second row ``|---|---|``);
- ``**bold**``, ``*italic*``, `` `code` ``, the tags ``<sup> <sub> <br>`` (all other
  HTML is shown as text);
- math: ``$...$`` inline and ``$$...$$`` display (also over several lines), ``\$`` for
  a literal dollar sign. Math becomes MathML (:mod:`armkit.report.mathml`).

Everything else is escaped, so text from a spec can never inject markup.

Examples
--------
>>> inline_html("the *mass* $m_1$")[:30]
'the <em>mass</em> <math alttex'
>>> block_html("- one\n- two")
'<ul><li>one</li><li>two</li></ul>'
"""

from __future__ import annotations

import html
import re
from typing import Iterator

from armkit.report.mathml import to_mathml

_ALLOWED_TAG = re.compile(r"&lt;(/?)(sup|sub|br)\s*/?&gt;", re.IGNORECASE)
_CODE = re.compile(r"`([^`]+)`")
# Emphasis opens after a space, the start or an opening bracket, and closes before a space,
# the end or punctuation: so ``2*x*(y*z)`` or ``a**2`` in program text stay as they are.
_OPEN = r"(?:(?<=^)|(?<=[\s(\[{\"'“]))"
_CLOSE = r"(?=$|[\s.,;:!?)\]}\"'”])"
_BOLD = re.compile(_OPEN + r"\*\*(?=[^\s*])([^*]+?)(?<=[^\s*])\*\*" + _CLOSE)
_ITALIC = re.compile(_OPEN + r"\*(?=[^\s*])([^*]+?)(?<=[^\s*])\*" + _CLOSE)
_HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")
_BULLET = re.compile(r"^(\s*)([-*+])\s+(.*)$")
_NUMBERED = re.compile(r"^(\s*)(\d+)[.)]\s+(.*)$")
_RULE = re.compile(r"^\s*(?:-{3,}|\*{3,}|_{3,})\s*$")
_TABLE_ROW = re.compile(r"^\s*\|.*\|\s*$")
_TABLE_RULE = re.compile(r"^\s*\|?\s*:?-{3,}:?\s*(\|\s*:?-{3,}:?\s*)*\|?\s*$")


def split_math(text: str) -> Iterator[tuple[str, str]]:
    r"""Split text into ``("text", s)``, ``("inline", tex)`` and ``("display", tex)`` parts.

    Examples
    --------
    >>> list(split_math(r"a $x$ b $$y$$ \$5"))
    [('text', 'a '), ('inline', 'x'), ('text', ' b '), ('display', 'y'), ('text', ' $5')]
    """
    buffer: list[str] = []
    i, n = 0, len(text)
    while i < n:
        char = text[i]
        if char == "\\" and i + 1 < n and text[i + 1] == "$":
            buffer.append("$")
            i += 2
            continue
        if char == "$":
            display = text.startswith("$$", i)
            delimiter = "$$" if display else "$"
            end = _find_closing(text, i + len(delimiter), delimiter)
            if end is not None:
                if buffer:
                    yield "text", "".join(buffer)
                    buffer = []
                yield ("display" if display else "inline"), text[i + len(delimiter):end]
                i = end + len(delimiter)
                continue
        buffer.append(char)
        i += 1
    if buffer:
        yield "text", "".join(buffer)


_LINK = re.compile(r"(!?)\[([^\]\n]*)\]\(\s*<?((?:[^()\s>]|\([^()\s]*\))*)>?"
                   r"(?:\s+\"[^\"]*\")?\s*\)")
_SAFE_TARGET = re.compile(r"(?:https?://|mailto:|#)[^\s]*$", re.IGNORECASE)


def safe_markdown(text: str) -> str:
    r"""Return user text made safe for the Markdown report, math left as it is.

    Outside ``$...$``: ``<`` and ``>`` are escaped (no raw HTML, no ``<script>``, no
    autolinks), and a link or image whose target is not ``http(s)://``, ``mailto:`` or
    ``#anchor`` (``javascript:``, ``data:``, ``file:``...) becomes its text.

    Examples
    --------
    >>> safe_markdown("[me](javascript:alert(1)) <script>x</script> $a<b$")
    'me &lt;script&gt;x&lt;/script&gt; $a<b$'
    """
    parts = []
    for kind, piece in split_math(text):
        if kind != "text":
            fence = "$$" if kind == "display" else "$"
            parts.append(f"{fence}{piece}{fence}")
            continue
        piece = piece.replace("$", "\\$").replace("<", "&lt;").replace(">", "&gt;")
        parts.append(_LINK.sub(lambda m: m.group(0) if _SAFE_TARGET.match(m.group(3))
                               else m.group(2), piece))
    return "".join(parts)


def _find_closing(text: str, start: int, delimiter: str) -> int | None:
    i = start
    while True:
        j = text.find(delimiter, i)
        if j < 0:
            return None
        if j > 0 and text[j - 1] == "\\":  # an escaped dollar inside math
            i = j + 1
            continue
        if delimiter == "$" and text.startswith("$$", j):
            return None if j == start else j
        return j if j > start else None


def _prose_html(text: str) -> str:
    """Escape prose and apply the inline Markdown subset (no math here)."""
    out = html.escape(text, quote=False)
    out = _ALLOWED_TAG.sub(lambda m: f"<{m.group(1)}{m.group(2).lower()}>"
                           if m.group(2).lower() != "br" else "<br>", out)
    out = _CODE.sub(r"<code>\1</code>", out)
    out = _BOLD.sub(r"<strong>\1</strong>", out)
    out = _ITALIC.sub(r"<em>\1</em>", out)
    return out.replace("\\*", "*")


def inline_html(text: str) -> str:
    """Render one piece of text (no block structure) with math to HTML."""
    parts = []
    for kind, piece in split_math(text):
        if kind == "text":
            parts.append(_prose_html(piece))
        else:
            parts.append(to_mathml(piece, display=(kind == "display")))
    return "".join(parts)


def _blocks(text: str) -> Iterator[tuple[str, list[str]]]:
    """Group lines into blocks: paragraph, heading, list, rule, display math."""
    lines = text.replace("\r\n", "\n").replace("\t", "    ").split("\n")
    i = 0
    while i < len(lines):
        line = lines[i]
        stripped = line.strip()
        if not stripped:
            i += 1
            continue
        if stripped.startswith("$$") and _find_closing("\n".join(lines[i:]), 2, "$$") is None:
            i += 1  # an unclosed $$: show the rest as text rather than lose it
            yield "paragraph", [line]
            continue
        if stripped.startswith("$$"):
            block = [line]
            joined = stripped
            while _find_closing(joined, 2, "$$") is None and i + 1 < len(lines):
                i += 1
                block.append(lines[i])
                joined = "\n".join(block).strip()
            i += 1
            yield "paragraph", block
            continue
        if (_TABLE_ROW.match(line) and i + 1 < len(lines)
                and _TABLE_RULE.match(lines[i + 1])):
            block = [line, lines[i + 1]]
            i += 2
            while i < len(lines) and _TABLE_ROW.match(lines[i]):
                block.append(lines[i])
                i += 1
            yield "table", block
            continue
        if _RULE.match(line):
            i += 1
            yield "rule", []
            continue
        if _HEADING.match(stripped):
            i += 1
            yield "heading", [stripped]
            continue
        if _BULLET.match(line) or _NUMBERED.match(line):
            block = [line]
            i += 1
            while i < len(lines) and lines[i].strip() and not _HEADING.match(lines[i].strip()):
                block.append(lines[i])
                i += 1
            yield "list", block
            continue
        block = [line]
        i += 1
        while i < len(lines) and lines[i].strip() and not (
            _HEADING.match(lines[i].strip()) or _BULLET.match(lines[i])
            or _NUMBERED.match(lines[i]) or _RULE.match(lines[i]) or _TABLE_ROW.match(lines[i])
        ):
            block.append(lines[i])
            i += 1
        yield "paragraph", block


def _list_html(lines: list[str]) -> str:
    items: list[str] = []
    ordered = bool(_NUMBERED.match(lines[0]))
    for line in lines:
        match = _BULLET.match(line) or _NUMBERED.match(line)
        if match and (ordered == bool(_NUMBERED.match(line))):
            items.append(match.group(3))
        elif items:
            items[-1] += " " + line.strip()
        else:
            items.append(line.strip())
    tag = "ol" if ordered else "ul"
    body = "".join(f"<li>{inline_html(item)}</li>" for item in items)
    return f"<{tag}>{body}</{tag}>"


def _cells(row: str) -> list[str]:
    body = row.strip()
    body = body[1:] if body.startswith("|") else body
    body = body[:-1] if body.endswith("|") and not body.endswith("\\|") else body
    return [cell.strip().replace("\\|", "|") for cell in re.split(r"(?<!\\)\|", body)]


def _table_html(lines: list[str]) -> str:
    head = _cells(lines[0])
    rules = _cells(lines[1])
    align = ["right" if r.endswith(":") and not r.startswith(":") else
             "center" if r.startswith(":") and r.endswith(":") else "" for r in rules]

    def cell(tag: str, text: str, k: int) -> str:
        style = f' style="text-align:{align[k]}"' if k < len(align) and align[k] else ""
        return f"<{tag}{style}>{inline_html(text)}</{tag}>"

    thead = "".join(cell("th", text, k) for k, text in enumerate(head))
    rows = []
    for line in lines[2:]:
        cells = (_cells(line) + [""] * len(head))[:len(head)]
        rows.append("<tr>" + "".join(cell("td", text, k) for k, text in enumerate(cells)) + "</tr>")
    return (f'<div class="table-wrap"><table class="text-table"><thead><tr>{thead}</tr></thead>'
            f'<tbody>{"".join(rows)}</tbody></table></div>')


def block_html(text: str, heading_offset: int = 3) -> str:
    """Render Markdown-ish text with math to HTML blocks.

    Parameters
    ----------
    text : str
        The source text.
    heading_offset : int
        Added to a heading's level (``#`` becomes ``<h4>`` by default), capped at 6.
    """
    out = []
    for kind, lines in _blocks(text):
        if kind == "rule":
            out.append("<hr>")
        elif kind == "heading":
            match = _HEADING.match(lines[0])
            level = min(6, len(match.group(1)) + heading_offset) if match else 6
            content = match.group(2) if match else lines[0]
            out.append(f'<h{level} class="statement-heading">{inline_html(content)}</h{level}>')
        elif kind == "list":
            out.append(_list_html(lines))
        elif kind == "table":
            out.append(_table_html(lines))
        else:
            joined = "\n".join(line.strip() for line in lines)
            rendered = inline_html(joined)
            if joined.startswith("$$") and joined.endswith("$$") and rendered.startswith("<math"):
                out.append(f'<div class="math-display">{rendered}</div>')
            else:
                out.append(f"<p>{rendered}</p>")
    return "".join(out)
