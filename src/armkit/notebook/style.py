"""The report's stylesheet scoped to one notebook output (``.armkit-nb``).

A notebook page is shared with other outputs, so the report's rules must not reach
outside the cell: every selector is prefixed with ``.armkit-nb``; ``:root``, ``html``
and ``body`` become the wrapper itself; ``@media`` blocks are dropped (a cell is narrow).
"""

from __future__ import annotations

import re
from functools import lru_cache

from armkit.report.html import stylesheet

SCOPE = ".armkit-nb"

_RULE = re.compile(r"([^{}]+)\{([^{}]*)\}")


def _scoped_selector(selector: str) -> str:
    selector = selector.strip()
    if selector in (":root", "html", "body"):
        return SCOPE
    if selector == "*":
        return f"{SCOPE}, {SCOPE} *"
    return f"{SCOPE} {selector}"


def _without_media(css: str) -> str:
    """Remove ``@media {...}`` blocks (one level of nested rules)."""
    out, depth, i = [], 0, 0
    while i < len(css):
        if depth == 0 and css.startswith("@media", i):
            depth, i = -1, css.index("{", i) + 1
            level = 1
            while level and i < len(css):
                level += {"{": 1, "}": -1}.get(css[i], 0)
                i += 1
            depth = 0
            continue
        out.append(css[i])
        i += 1
    return "".join(out)


@lru_cache(maxsize=1)
def scoped_stylesheet() -> str:
    """Return the report's CSS with every rule confined to ``.armkit-nb``.

    Examples
    --------
    >>> css = scoped_stylesheet()
    >>> ".armkit-nb h2" in css and "@media" not in css
    True
    """
    css = re.sub(r"/\*.*?\*/", "", _without_media(stylesheet()), flags=re.S)
    rules = []
    for selectors, body in _RULE.findall(css):
        scoped = ", ".join(_scoped_selector(s) for s in selectors.split(","))
        rules.append(f"{scoped} {{{body.strip()}}}")
    # a cell is narrower than a page: no reading-measure cap
    rules.append(f"{SCOPE} {{max-width: 100%; font-size: 15px;}}")
    return "\n".join(rules)


def wrap(body: str) -> str:
    """Return ``body`` inside the scoped wrapper with its stylesheet."""
    return f'<div class="armkit-nb"><style>{scoped_stylesheet()}</style>{body}</div>'
