"""Animations in a notebook: an SVG with a slider over time, or a GIF.

:func:`animation_html` lets Matplotlib draw the axes and the static layers of an
:class:`~armkit.results.Animation` once, and moves the other layers through the
simulation's own samples with a slider (a few lines of JavaScript, no network);
:func:`gif_html` and :func:`write_gif` draw every frame with the same artists
(:class:`Player`) for front ends that run no JavaScript.
"""

from __future__ import annotations

import base64
import html
import io
import json
import re
import tempfile
import uuid
from pathlib import Path
from typing import Any

import numpy as np

from armkit.report.figures import pyplot
from armkit.results import Animation, Layer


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
    if animation.equal_aspect:  # one span on both axes: a square scene, nothing squeezed
        middle, half = (low + high) / 2, max(float((high - low).max()), 1e-9) / 2
        low, high = middle - half, middle + half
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
        plt = pyplot()
        self.animation = animation
        self.figure, self.axes = plt.subplots(figsize=size, dpi=dpi)
        ax = self.axes
        (x0, x1), (y0, y1) = _limits(animation)
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        if animation.equal_aspect:
            ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel(animation.xlabel)
        ax.set_ylabel(animation.ylabel)
        ax.grid(True, alpha=0.3)
        self.artists: list[Any] = [self._artist(layer) for layer in animation.layers]
        self.clock = ax.set_title("")
        if any(layer.label for layer in animation.layers):
            ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8,
                      borderaxespad=0.0)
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
        pyplot().close(self.figure)


def _frames(animation: Animation, limit: int) -> np.ndarray:
    n = animation.frames
    return np.unique(np.linspace(0, n - 1, min(n, limit)).round().astype(int))


def _svg_root(svg: str) -> str:
    """Matplotlib's SVG from its ``<svg`` on, scaled to its container's width."""
    svg = svg[svg.index("<svg"):]
    head, rest = svg.split(">", 1)
    head = re.sub(r'\swidth="[^"]*"', ' width="100%"', head, count=1)
    head = re.sub(r'\sheight="[^"]*"', "", head, count=1)
    return f"{head}>{rest}"


def _pixels(player: Player, layer: Layer, height: float) -> np.ndarray:
    """Return the layer's points in the SVG's coordinates (pt, y down), NaN: not drawn."""
    pts = layer.points
    xy = player.axes.transData.transform(pts[..., :2].reshape(-1, 2)).reshape(
        pts.shape[:-1] + (2,))
    xy[..., 1] = height - xy[..., 1]
    if layer.style == "circle":  # the radius in pt, along x
        scale = player.axes.transData.transform([[1.0, 0.0]])[0, 0] - \
            player.axes.transData.transform([[0.0, 0.0]])[0, 0]
        xy = np.concatenate([xy, pts[..., 2:3] * abs(scale)], axis=-1)
    return xy


def _json_frames(xy: np.ndarray) -> list:
    return [[[None if not np.isfinite(v) else round(float(v), 2) for v in point]
             for point in frame] for frame in xy]


_SCRIPT = """
(function () {
  var root = document.getElementById("%(id)s");
  if (!root) { return; }
  var data = JSON.parse(root.querySelector("script[type='application/json']").textContent);
  var slider = root.querySelector("input"), button = root.querySelector("button");
  var clock = root.querySelector(".clock"), timer = null;
  root.querySelector(".nojs").style.display = "none";
  root.querySelector(".controls").style.display = "flex";
  function draw(k) {
    data.layers.forEach(function (layer, i) {
      var frame = layer.frames[k], group = root.querySelector("g[data-layer='" + i + "']");
      if (layer.style === "line") {
        var pts = frame.filter(function (p) { return p[0] !== null; });
        group.firstElementChild.setAttribute("points", pts.map(function (p) {
          return p[0] + "," + p[1]; }).join(" "));
      } else {
        Array.prototype.forEach.call(group.children, function (c, j) {
          var p = frame[j];
          c.setAttribute("visibility", p && p[0] !== null ? "visible" : "hidden");
          if (p && p[0] !== null) {
            c.setAttribute("cx", p[0]); c.setAttribute("cy", p[1]);
            if (layer.style === "circle") { c.setAttribute("r", p[2]); }
          }
        });
      }
    });
    clock.textContent = "t = " + data.t[k].toFixed(2) + " s";
    slider.value = k;
  }
  slider.addEventListener("input", function () { draw(parseInt(slider.value, 10)); });
  button.addEventListener("click", function () {
    if (timer) { clearInterval(timer); timer = null; button.textContent = "play"; return; }
    if (parseInt(slider.value, 10) >= data.t.length - 1) { draw(0); }
    button.textContent = "pause";
    timer = setInterval(function () {
      var k = parseInt(slider.value, 10) + 1;
      if (k >= data.t.length) {
        clearInterval(timer); timer = null; button.textContent = "play"; return;
      }
      draw(k);
    }, data.interval);
  });
  draw(0);
})();
"""


def _overlay_element(layer: Layer, frame0: np.ndarray, index: int) -> str:
    color = html.escape(_css_color(layer.color))
    if layer.style == "line":
        pts = " ".join(f"{x:.2f},{y:.2f}" for x, y in frame0[:, :2] if np.isfinite(x))
        return (f'<g data-layer="{index}"><polyline points="{pts}" fill="none" '
                f'stroke="{color}" stroke-width="2.5" stroke-linejoin="round"/></g>')
    radius = "3.5"
    items = []
    for point in frame0:
        visible = "visible" if np.isfinite(point[0]) else "hidden"
        x, y = (float(point[0]), float(point[1])) if np.isfinite(point[0]) else (0.0, 0.0)
        r = f"{point[2]:.2f}" if layer.style == "circle" and np.isfinite(point[0]) else radius
        fill = f'fill="{color}" fill-opacity="0.35"' if layer.style == "circle" else \
            f'fill="{color}"'
        items.append(f'<circle cx="{x:.2f}" cy="{y:.2f}" r="{r}" {fill} '
                     f'visibility="{visible}"/>')
    return f'<g data-layer="{index}">{"".join(items)}</g>'


def _css_color(name: str) -> str:
    from matplotlib.colors import to_hex

    return str(to_hex(name))


def animation_html(animation: Animation) -> str:
    """Return the animation as an SVG with a slider and a play button.

    Matplotlib draws the axes, labels and the static layers once; the moving layers are
    SVG elements whose coordinates, one set per frame, are embedded as JSON and updated
    by a few lines of JavaScript. Without JavaScript the first frame shows, with a note.
    """
    player = Player(animation, size=(7.0, 4.8), dpi=72)
    try:
        moving = [(i, layer) for i, layer in enumerate(animation.layers) if layer.animated]
        for i, _ in moving:
            player.artists[i].set_visible(False)
        player.draw(0)
        player.clock.set_text(animation.title)
        player.figure.tight_layout()
        player.figure.canvas.draw()
        height = player.figure.get_size_inches()[1] * 72.0
        frames = {i: _pixels(player, layer, height) for i, layer in moving}
        buffer = io.StringIO()
        player.figure.savefig(buffer, format="svg")
        width = player.figure.get_size_inches()[0] * 72.0
    finally:
        player.close()
    uid = f"armkit-anim-{uuid.uuid4().hex[:12]}"
    duration = max(float(animation.t[-1] - animation.t[0]), 1e-9)
    interval = max(50.0, 1000.0 * duration / max(animation.frames - 1, 1))
    data = {"t": [round(float(v), 4) for v in animation.t], "interval": interval,
            "layers": [{"style": layer.style, "frames": _json_frames(frames[i])}
                       for i, layer in moving]}
    overlay = "".join(_overlay_element(layer, frames[i][0], k)
                      for k, (i, layer) in enumerate(moving))
    payload = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    return (f'<div class="armkit-anim" id="{uid}" style="max-width:42rem">'
            f'<div style="position:relative">{_svg_root(buffer.getvalue())}'
            f'<svg viewBox="0 0 {width:.2f} {height:.2f}" width="100%" '
            f'style="position:absolute;left:0;top:0;height:100%">{overlay}</svg></div>'
            f'<div class="controls" style="display:none;gap:0.6rem;align-items:center">'
            f'<button type="button">play</button><input type="range" min="0" '
            f'max="{animation.frames - 1}" value="0" step="1" style="flex:1">'
            f'<span class="clock">t = {animation.t[0]:.2f} s</span></div>'
            f'<p class="nojs" style="font-size:0.85em;color:#5b6470">First frame '
            f"(t = {animation.t[0]:.2f} s) of {animation.frames}; the slider needs "
            "JavaScript — armkit.notebook.gif(animation) plays without it.</p>"
            f'<script type="application/json">{payload}</script>'
            f"<script>{_SCRIPT % {'id': uid}}</script></div>")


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
