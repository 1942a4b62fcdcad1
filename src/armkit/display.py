"""Rich display in notebooks: the hook every displayable armkit object carries.

Objects a user holds (a solved problem, equations of motion, coefficients, compiled
functions, robots, animations, sweeps) derive from :class:`RichDisplay`. Their
``_repr_html_`` and ``_repr_latex_`` look up a renderer registered for their type, so the
records stay in their own layer while the renderers, which need the report's MathML and
figures, live above them in :mod:`armkit.notebook` (registered on the first display).
A type without a renderer displays as its plain ``repr``.
"""

from __future__ import annotations

import importlib
from typing import Any, Callable

Renderer = Callable[[Any], str]

_RENDERERS: dict[tuple[str, str], Renderer] = {}
_LOADED: list[bool] = []


def _name(cls: type) -> str:
    return f"{cls.__module__}.{cls.__qualname__}"


def register(cls: type | str, mime: str, renderer: Renderer) -> None:
    """Make ``renderer(obj)`` the ``mime`` form (``"text/html"`` or ``"text/latex"``) of ``cls``.

    ``cls`` may be given by its dotted name (``"armkit.sim.avoidance.sweep.SweepReport"``), so
    registering a renderer does not import the module that defines the type.
    """
    _RENDERERS[(cls if isinstance(cls, str) else _name(cls), mime)] = renderer


def render(obj: Any, mime: str) -> str | None:
    """Return the ``mime`` form of ``obj`` from the renderer of its nearest registered type.

    The first call loads :mod:`armkit.notebook`, which registers armkit's own renderers
    (by name, so this lowest layer imports nothing above it at import time).
    """
    if not _LOADED:
        _LOADED.append(True)
        importlib.import_module("armkit.notebook")
    for cls in type(obj).__mro__:
        renderer = _RENDERERS.get((_name(cls), mime))
        if renderer is not None:
            return renderer(obj)
    return None


class RichDisplay:
    """Mixin: ``_repr_html_`` and ``_repr_latex_`` through the registered renderers."""

    __slots__ = ()

    def _repr_html_(self) -> str | None:
        return render(self, "text/html")

    def _repr_latex_(self) -> str | None:
        return render(self, "text/latex")


__all__ = ["RichDisplay", "register", "render"]
