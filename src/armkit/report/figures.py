"""Figures embedded in the self-contained HTML report as ``data:`` URIs.

SVG, PNG, GIF (animations), JPEG and WebP are embedded base64-encoded in an ``<img>``,
which keeps each figure's CSS and element ids apart from the page's. A figure path
that leaves the output directory or names a missing file is reported, not read.
"""

from __future__ import annotations

import base64
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

from armkit.results import Figure

MEDIA_TYPES = {
    ".svg": "image/svg+xml",
    ".png": "image/png",
    ".gif": "image/gif",
    ".jpg": "image/jpeg",
    ".jpeg": "image/jpeg",
    ".webp": "image/webp",
}


def pyplot() -> Any:
    """Return ``matplotlib.pyplot`` on the ``Agg`` backend (no window, files only)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figure_file(figure: Figure, directory: Path) -> Path | None:
    """Return the figure's file inside ``directory``, or ``None`` when it is not there.

    Examples
    --------
    >>> figure_file(Figure("../etc/passwd", "no"), Path(".")) is None
    True
    """
    root = directory.resolve()
    candidate = (root / figure.path).resolve()
    try:
        candidate.relative_to(root)
    except ValueError:
        return None
    return candidate if candidate.is_file() else None


def data_uri(path: Path) -> str:
    """Return a ``data:`` URI with the file's bytes, typed by its suffix.

    Raises
    ------
    ValueError
        For a suffix that is not an image type the report embeds.
    """
    media_type = MEDIA_TYPES.get(path.suffix.lower())
    if media_type is None:
        raise ValueError(f"cannot embed {path.name}: expected one of {', '.join(MEDIA_TYPES)}")
    encoded = base64.b64encode(path.read_bytes()).decode("ascii")
    return f"data:{media_type};base64,{encoded}"


FIGURE_STYLE: dict[str, Any] = {
    "font.size": 9.0,
    "axes.titlesize": 10.0,
    "axes.labelsize": 9.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "legend.fontsize": 7.5,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.5,
    "savefig.dpi": 110.0,
    "savefig.bbox": "tight",
    "svg.fonttype": "none",
}
"""One look for every figure of the report (Matplotlib rcParams)."""


@contextmanager
def figure_style() -> Iterator[None]:
    """Draw figures in :data:`FIGURE_STYLE` inside this context (restored on exit).

    ``armkit solve`` wraps every problem's solve in it; figure code may still set sizes
    of its own where a figure needs them.

    Examples
    --------
    >>> import matplotlib
    >>> with figure_style():
    ...     matplotlib.rcParams["axes.titlesize"]
    10.0
    """
    import matplotlib.style

    with matplotlib.style.context(FIGURE_STYLE):
        yield
def mpl_text(text: str) -> str:
    r"""Return user text for a Matplotlib label or title, shown literally.

    Matplotlib reads ``$...$`` as mathtext (and fails on an unbalanced ``$``); a
    controller label such as ``cost $5`` must print as written.

    Examples
    --------
    >>> print(mpl_text("cost $5"))
    cost \$5
    """
    return str(text).replace("$", r"\$")
