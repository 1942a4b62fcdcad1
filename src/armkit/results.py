"""Result records shared by every problem kind, and their JSON form (``docs/report.md``).

A problem module returns one :class:`ProblemResult`. The report layer only renders it;
``results.json`` is made from :func:`to_json_value` of each value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Mapping, Sequence

import numpy as np
import sympy as sp

from armkit.display import RichDisplay
from armkit.symbolic.budgets import LATEX_EXPORT, operation_count
from armkit.symbolic.printed import remembered_text


@dataclass(frozen=True)
class Figure:
    """A figure written by a problem into the output's ``figures/`` folder.

    Parameters
    ----------
    path : str
        Path relative to the output directory, e.g. ``"figures/ex3_ellipses.svg"``.
    caption : str
        One or two sentences saying what the figure shows.
    """

    path: str
    caption: str


@dataclass(frozen=True, eq=False)
class Layer:
    """One drawn element of an :class:`Animation`.

    Parameters
    ----------
    label : str
        Legend text.
    points : ndarray, shape (F, P, 2) or (P, 2)
        The element's points at each of the ``F`` frames, or once for a static element,
        in the animation's axis units.
    style : {"line", "markers", "circle"}
        A polyline (an arm, a path, a sensor ray), separate markers (image features), or
        circles given as rows ``(x, y, r)`` (obstacles; ``points`` then has 3 columns).
    color : str
        A Matplotlib colour.
    """

    label: str
    points: np.ndarray
    style: str = "line"
    color: str = "tab:blue"

    def __post_init__(self) -> None:
        """Keep a read-only float copy of the points."""
        points = np.array(self.points, dtype=float)
        points.setflags(write=False)
        object.__setattr__(self, "points", points)

    @property
    def animated(self) -> bool:
        """True when the element changes from frame to frame."""
        return self.points.ndim == 3

    def at(self, frame: int) -> np.ndarray:
        """Return the element's points at ``frame``."""
        return self.points[frame] if self.animated else self.points


@dataclass(frozen=True, eq=False)
class Animation(RichDisplay):
    """A simulation as frames of a 2-D scene (an arm moving, features in the image plane).

    Kinds record one for every simulation they run; a notebook shows it with a slider
    over time (:mod:`armkit.notebook`). Frames are the simulation's own samples (a
    subset at most :data:`MAX_FRAMES` long), never interpolated.

    Parameters
    ----------
    title : str
    t : ndarray, shape (F,)
        Time of each frame [s].
    layers : sequence of Layer
    xlabel, ylabel : str
        Axis labels with units.
    equal_aspect : bool
        Draw with equal axis scales (workspaces; image planes).
    """

    title: str
    t: np.ndarray
    layers: Sequence[Layer]
    xlabel: str = "x [m]"
    ylabel: str = "y [m]"
    equal_aspect: bool = True

    def __post_init__(self) -> None:
        """Check that every animated layer has one entry per frame; store read-only."""
        t = np.array(self.t, dtype=float).reshape(-1)
        t.setflags(write=False)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "layers", tuple(self.layers))
        for layer in self.layers:
            if layer.animated and layer.points.shape[0] != t.size:
                raise ValueError(f"layer {layer.label!r} has {layer.points.shape[0]} frames, "
                                 f"the animation {t.size}")

    @property
    def frames(self) -> int:
        """Number of frames."""
        return int(self.t.size)


MAX_FRAMES = 150
"""Most frames an :class:`Animation` keeps (every k-th sample of a longer simulation)."""


def frame_indices(samples: int, limit: int = MAX_FRAMES) -> np.ndarray:
    """Return the sample indices an animation of ``samples`` samples shows (first and last kept).

    Examples
    --------
    >>> frame_indices(5).tolist()
    [0, 1, 2, 3, 4]
    >>> idx = frame_indices(1001, 150); int(idx[0]), int(idx[-1]), len(idx) <= 150
    (0, 1000, True)
    """
    if samples <= limit:
        return np.arange(samples)
    step = int(np.ceil((samples - 1) / (limit - 1)))
    index = np.arange(0, samples, step)
    return index if index[-1] == samples - 1 else np.append(index, samples - 1)


@dataclass(frozen=True)
class Step:
    """One step of a derivation as a solution sheet shows it.

    ``text`` is plain prose (Markdown allowed); ``equations`` are LaTeX display
    equations (already in textbook notation, see :mod:`armkit.symbolic.latex`).
    """

    title: str
    text: str = ""
    equations: tuple[str, ...] = ()


@dataclass(frozen=True)
class Reference:
    """The comparison of one answer stated elsewhere with what armkit computed."""

    name: str
    agrees: bool
    detail: str
    stated: Any = None
    computed: Any = None


@dataclass(frozen=True)
class ProblemResult(RichDisplay):
    """Everything a problem kind produces for one spec (frozen: build it once).

    ``results`` maps the result names of each kind (listed on its ``docs/*.md`` page, and
    more) to values: numbers, nested lists, booleans, strings, SymPy objects (exported as
    ``{"sympy", "latex"}``) or dicts of those. ``findings`` are plain-language
    statements, including one per reference comparison. ``steps`` and ``figures`` feed
    the report. ``error`` stays empty for a solved problem; the command line sets it to
    the reason when ``solve`` failed, and the report then marks the problem as failed.
    """

    id: str
    kind: str
    title: str
    spec: str
    results: Mapping[str, Any] = field(default_factory=dict)
    findings: Sequence[str] = ()
    references: Sequence[Reference] = ()
    steps: Sequence[Step] = ()
    figures: Sequence[Figure] = ()
    statement: str = ""
    summary: str = ""
    error: str = ""  # set (by armkit.app) when the problem could not be solved
    animations: Sequence[Animation] = ()
    output_dir: str = field(default="", compare=False, repr=False)
    """The folder the figure paths are relative to (set by :func:`armkit.solve`)."""

    def __post_init__(self) -> None:
        """Store the sequences as tuples and the results read-only (no later edits)."""
        for name in ("findings", "references", "steps", "figures", "animations"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        object.__setattr__(self, "results", MappingProxyType(dict(self.results)))

    def to_json(self) -> dict[str, Any]:
        """Return the problem's entry of ``results.json``."""
        return {
            "id": self.id,
            "kind": self.kind,
            "title": self.title,
            "spec": self.spec,
            "results": {k: to_json_value(v) for k, v in self.results.items()},
            "findings": list(self.findings),
            "references": [
                {"name": r.name, "agrees": bool(r.agrees), "detail": r.detail,
                 "stated": reference_value(r.stated), "computed": reference_value(r.computed)}
                for r in self.references
            ],
        }


def reference_value(value: Any) -> Any:
    """Return the JSON form of a stated or computed value of a :class:`Reference`.

    Numbers, arrays and SymPy values as in :func:`to_json_value`; anything else (a claim, a
    word) as its text; ``None`` when the comparison kept no value.

    Examples
    --------
    >>> reference_value(np.array([0.5, 1.0])), reference_value(None)
    ([0.5, 1.0], None)
    """
    try:
        return to_json_value(value)
    except TypeError:
        return str(value)


def to_json_value(value: Any) -> Any:
    """Convert a result value to its JSON form (``docs/report.md``).

    Examples
    --------
    >>> import sympy as sp
    >>> to_json_value(sp.Matrix([[1, 0], [0, sp.Symbol("a")]]))["sympy"]
    'Matrix([[1, 0], [0, a]])'
    >>> to_json_value(np.array([1.0, 2.5]))
    [1.0, 2.5]
    """
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else str(v)
    if isinstance(value, np.ndarray):
        return to_json_value(value.tolist())
    if isinstance(value, (sp.Basic, sp.MatrixBase)):
        if isinstance(value, sp.MatrixBase):
            if not value.free_symbols and all(e.is_number for e in value):
                try:
                    return [[to_json_value(float(e)) for e in row] for row in value.tolist()]
                except TypeError:
                    pass
        elif value.is_number and not value.free_symbols:
            try:
                return to_json_value(float(value))
            except TypeError:
                pass
        return symbolic_json(value)
    if isinstance(value, Mapping):
        return {str(k): to_json_value(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_json_value(v) for v in value]
    if hasattr(value, "_asdict"):
        return to_json_value(value._asdict())
    raise TypeError(f"cannot export a value of type {type(value).__name__} to results.json")




_EXPORTED: dict = {}
_EXPORTED_MAX = 1024


def symbolic_json(value: sp.Basic | sp.MatrixBase) -> dict[str, str]:
    """``{"sympy": one-line str() form, "latex": textbook LaTeX}`` of a symbolic value.

    Remembered per (immutable) value: a result is exported once even when checked for
    export before it is written.
    """
    if isinstance(value, sp.MatrixBase) and not isinstance(value, sp.ImmutableMatrix):
        value = sp.ImmutableMatrix(value)  # the same printed forms, and remembered
    try:
        found = _EXPORTED.get((type(value), value))
    except TypeError:  # a mutable matrix
        return _symbolic_json(value)
    if found is None:
        found = _symbolic_json(value)
        if len(_EXPORTED) >= _EXPORTED_MAX:
            _EXPORTED.clear()
        _EXPORTED[(type(value), value)] = found
    return dict(found)


STORED_ORDER_OPS = 1000
"""A symbolic value of more operations is exported with its terms in SymPy's stored order
(``sstr(..., order="none")``: the same expression, printed about three times faster than
sorted; a 6-DOF arm's Coriolis vector takes 0.35 s instead of 1.2 s). Smaller values
print their terms sorted, as SymPy shows them."""


def _symbolic_json(value: sp.Basic | sp.MatrixBase) -> dict[str, str]:
    from armkit.symbolic.latex import latex

    ops = operation_count(value)
    order = "none" if ops > STORED_ORDER_OPS else None
    if isinstance(value, sp.MatrixBase):
        text = remembered_text("sstr", value, lambda: "Matrix(" + sp.sstr(
            value.tolist(), order=order) + ")", f"order={order}")
    else:
        text = remembered_text("sstr", value, lambda: sp.sstr(value, order=order),
                               f"order={order}")
    if not LATEX_EXPORT.allows(ops):
        tex = rf"\text{{(expression of {ops} operations: see the sympy form)}}"
    else:
        tex = latex(value)
    return {"sympy": text, "latex": tex}


UNDEFINED = "undefined"
"""What a non-finite result (inf, nan) is exported and shown as: never a number."""


def _not_finite(value: Any) -> bool:
    """Whether ``value`` is a number or numeric array with an inf or nan in it."""
    if isinstance(value, (bool, np.bool_, str)) or value is None:
        return False
    if isinstance(value, (float, np.floating, complex, np.complexfloating)):
        return not np.isfinite(value)
    if isinstance(value, np.ndarray):
        return value.dtype.kind in "fc" and not bool(np.isfinite(value).all())
    if isinstance(value, sp.MatrixBase):
        return any(_not_finite(e) for e in value)
    if isinstance(value, sp.Basic):
        return bool(value.is_number and value.has(sp.nan, sp.zoo, sp.oo, -sp.oo))
    if isinstance(value, (list, tuple)) and value and not isinstance(value[0], Mapping):
        return any(_not_finite(v) for v in value)
    return False


def mark_non_finite(results: Mapping[str, Any], prefix: str = ""
                    ) -> tuple[dict[str, Any], list[str]]:
    """Replace every non-finite numeric result by :data:`UNDEFINED`; name the ones replaced.

    A number, array or numeric SymPy value with an inf or a nan in it is not a value to
    print (an overflow, or a quantity undefined there): the whole value becomes
    ``"undefined"``. Mappings are walked, so a nested entry (``summary.switching.
    completion_time``) is replaced alone.

    Returns
    -------
    results : dict
        A copy with the replacements.
    names : list of str
        The dotted names replaced.

    Examples
    --------
    >>> mark_non_finite({"a": 1.0, "b": [1.0, float("inf")], "c": {"d": float("nan")}})
    ({'a': 1.0, 'b': 'undefined', 'c': {'d': 'undefined'}}, ['b', 'c.d'])
    """
    out: dict[str, Any] = {}
    names: list[str] = []
    for key, value in results.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out[key], inner = mark_non_finite(value, f"{name}.")
            names += inner
        elif isinstance(value, (list, tuple)) and value and all(
                isinstance(v, Mapping) for v in value):
            rows = [mark_non_finite(v, f"{name}[{i}].") for i, v in enumerate(value)]
            out[key] = [row for row, _ in rows]
            names += [n for _, inner in rows for n in inner]
        elif _not_finite(value):
            out[key] = UNDEFINED
            names.append(name)
        else:
            out[key] = value
    return out, names
