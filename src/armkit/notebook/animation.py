"""Animations in a notebook: a slider over time (Matplotlib's JavaScript player), or a GIF.

:func:`animation_html` draws an :class:`~armkit.results.Animation` frame by frame with
the same artists the GIF uses (:class:`Player`), so what a reader scrubs through is the
simulation's own samples. Front ends that run no JavaScript get :func:`gif_html`.
"""

from __future__ import annotations

import base64
import html
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from armkit.results import Animation, Layer

SLIDER_FRAMES = 60
"""Most frames embedded in the JavaScript player (every k-th frame of the animation)."""


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _limits(animation: Animation) -> tuple[tuple[float, float], tuple[float, float]]:
    xy = []
    for layer in animation.layers:
        pts = layer.points.reshape(-1, layer.points.shape[-1])
        if layer.style == "circle":
            xy += [pts[:, :2] - pts[:, 2:3], pts[:, :2] + pts[:, 2:3]]
        else:
            xy.append(pts[:, :2])
    allxy = np.concatenate(xy) if xy else np.zeros((1, 2))
    allxy = allxy[np.isfinite(allxy).all(axis=1)]
    if allxy.size == 0:
        return (-1.0, 1.0), (-1.0, 1.0)
    low, high = allxy.min(axis=0), allxy.max(axis=0)
    pad = 0.08 * max(float((high - low).max()), 1e-9)
    return (low[0] - pad, high[0] + pad), (low[1] - pad, high[1] + pad)


class Player:
    """The figure and artists of an animation; :meth:`draw` shows one frame.

    Parameters
    ----------
    animation : Animation
    size : tuple of float
        Figure size [in].
    dpi : int
    """

    def __init__(self, animation: Animation, size: tuple[float, float] = (5.6, 4.4),
                 dpi: int = 90) -> None:
        plt = _pyplot()
        self.animation = animation
        self.figure, self.axes = plt.subplots(figsize=size, dpi=dpi)
        ax = self.axes
        (x0, x1), (y0, y1) = _limits(animation)
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        if animation.equal_aspect:
            ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(animation.xlabel)
        ax.set_ylabel(animation.ylabel)
        ax.grid(True, alpha=0.3)
        self.artists: list[Any] = [self._artist(layer) for layer in animation.layers]
        self.clock = ax.set_title("")
        if any(layer.label for layer in animation.layers):
            ax.legend(loc="upper right", fontsize=8)
        self.figure.tight_layout()

    def _artist(self, layer: Layer) -> Any:
        ax = self.axes
        if layer.style == "circle":
            from matplotlib.collections import PatchCollection
            from matplotlib.patches import Circle

            rows = layer.at(0)
            patches = [Circle((x, y), r) for x, y, r in rows]
            collection = PatchCollection(patches, facecolor=layer.color, alpha=0.35,
                                         edgecolor=layer.color, label=layer.label or None)
            ax.add_collection(collection)
            return collection
        style = "o" if layer.style == "markers" else "-o"
        (line,) = ax.plot([], [], style, color=layer.color, lw=2, ms=4,
                          label=layer.label or None)
        return line

    def draw(self, frame: int) -> list[Any]:
        """Set every artist to ``frame`` and return them."""
        from matplotlib.patches import Circle

        for layer, artist in zip(self.animation.layers, self.artists, strict=True):
            pts = layer.at(frame)
            if layer.style == "circle":
                artist.set_paths([Circle((x, y), r) for x, y, r in pts])
            else:
                artist.set_data(pts[:, 0], pts[:, 1])
        self.clock.set_text(f"{self.animation.title} — t = {self.animation.t[frame]:.2f} s")
        return [*self.artists, self.clock]

    def close(self) -> None:
        """Release the figure."""
        _pyplot().close(self.figure)


def _frames(animation: Animation, limit: int) -> np.ndarray:
    n = animation.frames
    return np.unique(np.linspace(0, n - 1, min(n, limit)).round().astype(int))


def animation_html(animation: Animation, frames: int = SLIDER_FRAMES) -> str:
    """Return the animation as Matplotlib's JavaScript player (play buttons and a slider)."""
    from matplotlib.animation import FuncAnimation

    player = Player(animation)
    index = _frames(animation, frames)
    duration = max(float(animation.t[-1] - animation.t[0]), 1e-9)
    fps = min(max(1.0, len(index) / duration), 20.0)  # real time, at most 20 frames/s
    try:
        movie = FuncAnimation(player.figure, lambda k: player.draw(int(index[k])),
                              frames=len(index), interval=1000.0 / fps, blit=False)
        page: str = movie.to_jshtml(default_mode="once")
    finally:
        player.close()
    return page


def write_gif(animation: Animation, path: Path, frames: int = 80, fps: int = 10) -> Path:
    """Write the animation to a GIF file (no JavaScript needed to play it)."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    player = Player(animation)
    index = _frames(animation, frames)
    try:
        movie = FuncAnimation(player.figure, lambda k: player.draw(int(index[k])),
                              frames=len(index), blit=False)
        movie.save(str(path), writer=PillowWriter(fps=fps))
    finally:
        player.close()
    return path


def gif_html(animation: Animation, frames: int = 80) -> str:
    """Return the animation as an ``<img>`` holding a GIF (front ends without JavaScript)."""
    with tempfile.TemporaryDirectory(prefix="armkit-gif-") as folder:
        path = write_gif(animation, Path(folder) / "animation.gif", frames=frames)
        data = base64.b64encode(path.read_bytes()).decode("ascii")
    alt = html.escape(animation.title, quote=True)
    return f'<img src="data:image/gif;base64,{data}" alt="{alt}" style="max-width:100%">'
