r"""URDF robots: a serial chain from ``base`` to ``tip`` of a URDF file.

The file is parsed by ``yourdfpy`` (which gives every joint's raw ``<origin>`` as a 4x4
transform, its ``<axis>``, type and ``<mimic>``, and every link's raw ``<inertial>``);
meshes are never loaded. The chain is then built here:

* revolute and continuous joints are R, prismatic joints are P, in the order from ``base``
  to ``tip``; a floating or planar joint, or a mimic joint on the chain, is refused;
* a fixed joint folds its child link into the body it hangs from: the link's inertial is
  moved into the body frame (mass-weighted COM, rotated tensor, parallel-axis theorem), and
  the fixed origins compose into the next joint's origin;
* links off the chain (side branches, the links beyond ``tip``) are carried rigidly: their
  joints are locked at zero and their inertials fold into the chain body they hang from
  (listed in :attr:`UrdfChain.locked`); links before the first moving joint do not move
  and are left out of the dynamics;
* each moving joint's ``<dynamics>`` (``damping``, ``friction``) is kept in the chain and
  becomes its viscous and Coulomb friction when asked (``urdf_dynamics``).

Conventions: URDF's ``rpy`` is the fixed-axis roll-pitch-yaw ``Rz(y) Ry(p) Rx(r)``; the
inertia tensor of ``<inertial>`` is at the COM, in the axes of the inertial origin.
"""

from __future__ import annotations

import importlib.metadata
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Iterable, Literal, Sequence, cast

import numpy as np
import sympy as sp

from armkit.errors import ModelError
from armkit.model.chain import ChainBody, ChainJoint
from armkit.model.drive import JointDrive, drive_or_none
from armkit.model.spatial import spatial_chain
from armkit.store import entry_key, read_entry, source_digest, write_entry
from armkit.symbolic.types import IM

JOINT_TYPES = {"revolute": "R", "continuous": "R", "prismatic": "P"}
UNSUPPORTED = ("floating", "planar")


@dataclass(frozen=True)
class UrdfChain:
    """The chain of a URDF file from ``base`` to ``tip``, as plain numbers.

    Attributes
    ----------
    name : str
        The URDF's robot name.
    base, tip : str
        Link names.
    joint_names : tuple of str
        The moving joints, base to tip.
    joints : tuple of (str, ndarray (4, 4), ndarray (3,))
        Type ``"R"``/``"P"``, origin in the previous body frame, unit axis.
    bodies : tuple of (float, ndarray (3,), ndarray (3, 3))
        Mass [kg], COM [m] and inertia at the COM [kg m^2] of each body, in its frame.
    tool : ndarray, shape (4, 4)
        The tip link's frame in the last body frame.
    folded : tuple of tuple of str
        The links folded into each body (its own link first).
    locked : tuple of str
        Joints off the chain, locked at zero.
    dynamics : tuple of (float, float)
        Each moving joint's ``<dynamics>`` ``damping`` [N m s/rad or N s/m] and
        ``friction`` [N m or N] as written (0 where absent).
    """

    name: str
    base: str
    tip: str
    joint_names: tuple[str, ...]
    joints: tuple[tuple[str, np.ndarray, np.ndarray], ...]
    bodies: tuple[tuple[float, np.ndarray, np.ndarray], ...]
    tool: np.ndarray
    folded: tuple[tuple[str, ...], ...]
    locked: tuple[str, ...]
    dynamics: tuple[tuple[float, float], ...] = ()


def _load(path: Path):
    try:
        import yourdfpy
    except ImportError:  # pragma: no cover - a runtime dependency
        raise ModelError("reading URDF files needs the 'yourdfpy' package "
                         "(pip install yourdfpy)") from None
    if not path.is_file():
        raise ModelError(f"URDF file not found: {path}")
    from lxml import etree

    try:  # strict XML first: yourdfpy would otherwise recover from a broken file silently
        etree.parse(str(path), etree.XMLParser(resolve_entities=False, no_network=True))
    except etree.XMLSyntaxError as exc:
        raise ModelError(f"cannot read URDF file {path.name}: invalid XML at line "
                         f"{exc.lineno}: {exc.msg}") from None
    except OSError as exc:
        raise ModelError(f"cannot read URDF file {path.name}: {exc}") from None
    try:
        return yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False,
                                  build_collision_scene_graph=False,
                                  load_collision_meshes=False).robot
    except Exception as exc:  # lxml, yourdfpy and XML errors of every kind
        detail = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ModelError(f"cannot read URDF file {path.name}: {detail}") from None


def _names(items: Iterable[str]) -> str:
    return ", ".join(sorted(items))


def _choose(name: str | None, what: str, links: dict) -> None:
    if name is not None and name not in links:
        from difflib import get_close_matches

        close = get_close_matches(name, list(links), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ModelError(f"{what} {name!r} is not a link of the URDF{hint} (links: "
                         f"{_names(links)})")


def _subtree(start: str, children: dict) -> list[str]:
    found, stack = [], [start]
    while stack:
        link = stack.pop()
        found.append(link)
        stack.extend(j.child for j in children.get(link, []))
    return found


def _path(base: str, tip: str, parent_joint: dict) -> list:
    path, link = [], tip
    while link != base:
        joint = parent_joint.get(link)
        if joint is None:
            raise ModelError(f"tip {tip!r} is not below base {base!r} in the URDF tree")
        path.append(joint)
        link = joint.parent
    return path[::-1]


def _default_tip(base: str, children: dict, parent_joint: dict) -> str:
    """Return the only leaf; else the end of the longest chain of moving joints if unique."""
    leaves = [link for link in _subtree(base, children) if not children.get(link)]
    if len(leaves) == 1:
        return leaves[0]
    moving = {leaf: tuple(j.name for j in _path(base, leaf, parent_joint) if j.type != "fixed")
              for leaf in leaves}
    longest = max(len(v) for v in moving.values())
    chains = {v for v in moving.values() if len(v) == longest}
    if len(chains) == 1 and longest:
        last = next(iter(chains))[-1]
        for joints in children.values():
            for joint in joints:
                if joint.name == last:
                    return joint.child
    raise ModelError(f"the URDF has several leaf links ({_names(leaves)}): choose the chain's "
                     "end with [robot] tip = \"<link>\"")


def _origin(joint) -> np.ndarray:
    return np.eye(4) if joint.origin is None else np.asarray(joint.origin, dtype=float)


def _axis(joint) -> np.ndarray:
    axis = np.array([1.0, 0.0, 0.0]) if joint.axis is None else np.asarray(joint.axis, float)
    norm = float(np.linalg.norm(axis))
    if not norm > 0:
        raise ModelError(f"joint {joint.name!r}: axis must not be zero")
    return axis / norm


def _kind(joint) -> str:
    if joint.type in UNSUPPORTED:
        raise ModelError(f"joint {joint.name!r} is {joint.type}: only revolute, continuous, "
                         "prismatic and fixed joints are supported")
    if joint.type != "fixed" and joint.type not in JOINT_TYPES:
        raise ModelError(f"joint {joint.name!r} has unknown type {joint.type!r} (expected "
                         "revolute, continuous, prismatic or fixed)")
    return JOINT_TYPES.get(joint.type, "fixed")


def _inertial(link) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, the inertial origin (4x4, link frame) and the tensor of a link (zero if none)."""
    inertial = link.inertial
    if inertial is None:
        return 0.0, np.eye(4), np.zeros((3, 3))
    mass = float(inertial.mass or 0.0)
    origin = np.eye(4) if inertial.origin is None else np.asarray(inertial.origin, float)
    tensor = np.zeros((3, 3)) if inertial.inertia is None else np.asarray(inertial.inertia,
                                                                           float)
    if mass < 0:
        raise ModelError(f"link {link.name!r}: mass must be >= 0, got {mass:g}")
    return mass, origin, tensor


def fold_inertials(parts: Sequence[tuple[float, np.ndarray, np.ndarray]]
                   ) -> tuple[float, np.ndarray, np.ndarray]:
    r"""Combine rigidly joined inertials into one, in the common frame.

    Each part is ``(mass, X, I)``: ``X`` (4x4) the part's inertial frame in the common
    frame, ``I`` its tensor at its COM in that frame's axes. Returns the total mass, the
    mass-weighted COM and the tensor at that COM in the common axes,
    :math:`\sum R I R^T + m(\|d\|^2 E - d d^T)` with :math:`d = c - c_{total}`.
    """
    total = sum(m for m, _, _ in parts)
    if total > 0:
        com = sum((m * X[:3, 3] for m, X, _ in parts), np.zeros(3)) / total
    else:
        com = np.zeros(3)
    tensor = np.zeros((3, 3))
    for m, X, local in parts:
        R = X[:3, :3]
        d = X[:3, 3] - com
        tensor += R @ local @ R.T + m * (float(d @ d) * np.eye(3) - np.outer(d, d))
    return total, com, 0.5 * (tensor + tensor.T)


def read_urdf(path: str | Path, base: str | None = None, tip: str | None = None) -> UrdfChain:
    """Read the serial chain ``base`` -> ``tip`` of a URDF file.

    A chain read once is kept in the on-disk cache (:mod:`armkit.store`, folder ``urdf``)
    under the SHA-256 of the file's bytes, ``base``, ``tip``, the source of this module,
    the ``yourdfpy`` release and armkit's: any change to the file (one byte) reads it
    again, and a cached read never imports ``yourdfpy`` (whose import, with ``trimesh``,
    costs seconds). Failures are not cached.

    Raises
    ------
    ModelError
        For an unreadable file, unknown links, several leaves without ``tip``, and
        floating, planar or mimic joints on the chain (one line naming the joint).
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError:
        return _read_urdf(path, base, tip)  # not found, unreadable: _load says which
    key = entry_key(("urdf-chain", source_digest(__file__), _parser_release(), data,
                     repr(base), repr(tip)))
    found = read_entry("urdf", key)
    if isinstance(found, UrdfChain):
        return found
    chain = _read_urdf(path, base, tip)
    write_entry("urdf", key, chain)
    return chain


def _parser_release() -> str:
    try:
        return importlib.metadata.version("yourdfpy")
    except importlib.metadata.PackageNotFoundError:  # pragma: no cover - a dependency
        return "yourdfpy missing"


def _read_urdf(path: Path, base: str | None, tip: str | None) -> UrdfChain:
    """Parse ``path`` with yourdfpy and build its chain (:func:`read_urdf` without cache)."""
    robot = _load(path)
    links = {link.name: link for link in robot.links}
    children: dict[str, list] = {}
    parent_joint = {}
    for joint in robot.joints:
        children.setdefault(joint.parent, []).append(joint)
        parent_joint[joint.child] = joint
    roots = [name for name in links if name not in parent_joint]
    if len(roots) != 1:
        raise ModelError(f"the URDF must form one tree (roots: {_names(roots)})")
    _choose(base, "base", links)
    _choose(tip, "tip", links)
    base = base or roots[0]
    tip = tip or _default_tip(base, children, parent_joint)
    path_joints = _path(base, tip, parent_joint)
    for joint in path_joints:
        if _kind(joint) != "fixed" and joint.mimic is not None:
            raise ModelError(f"joint {joint.name!r} mimics {joint.mimic.joint!r}: mimic joints "
                             "on the chain are not supported")
    moving = [j for j in path_joints if _kind(j) != "fixed"]
    if not moving:
        raise ModelError(f"no revolute, continuous or prismatic joint between {base!r} and "
                         f"{tip!r}")
    return _build(robot.name or "urdf robot", base, tip, path_joints, moving, links, children)


def _build(name, base, tip, path_joints, moving, links, children) -> UrdfChain:
    """Assign every link to a body and fold the inertials (see the module docstring)."""
    on_path = {base} | {j.child for j in path_joints}
    owner: dict[str, int] = {}  # link -> body index (-1: the fixed base)
    where: dict[str, np.ndarray] = {base: np.eye(4)}  # link frame in its owner's frame
    locked: list[str] = []
    stack = [(base, -1)]
    while stack:
        link, body = stack.pop()
        owner[link] = body
        for joint in children.get(link, []):
            kind = _kind(joint)
            if joint.child in on_path and kind != "fixed":
                index = moving.index(joint)
                where[joint.child] = np.eye(4)
                stack.append((joint.child, index))
                continue
            if joint.child not in on_path and kind != "fixed":
                locked.append(joint.name)
            where[joint.child] = where[link] @ _origin(joint)
            stack.append((joint.child, body))
    joints = []
    for joint in moving:
        joints.append((JOINT_TYPES[joint.type], where[joint.parent] @ _origin(joint),
                       _axis(joint)))
    bodies, folded = [], []
    for index, joint in enumerate(moving):
        members = [joint.child] + sorted(
            (link for link, body in owner.items() if body == index and link != joint.child))
        parts = []
        for link in members:
            mass, origin, tensor = _inertial(links[link])
            parts.append((mass, where[link] @ origin, tensor))
        bodies.append(fold_inertials(parts))
        folded.append(tuple(members))
    tool = where[tip] if owner[tip] == len(moving) - 1 else np.eye(4)
    return UrdfChain(name, base, tip, tuple(j.name for j in moving), tuple(joints),
                     tuple(bodies), tool, tuple(folded), tuple(locked),
                     tuple(_dynamics(j) for j in moving))


def _dynamics(joint) -> tuple[float, float]:
    """Return a joint's ``<dynamics>`` (damping, friction), 0 for what it does not give."""
    found = getattr(joint, "dynamics", None)
    damping = getattr(found, "damping", None)
    friction = getattr(found, "friction", None)
    return (float(damping) if damping is not None else 0.0,
            float(friction) if friction is not None else 0.0)


def number(value: float) -> sp.Expr:
    """Return a URDF number as SymPy: an Integer when integral, else the float64 exactly."""
    value = float(value)
    if value.is_integer() and abs(value) < 2**53:
        return sp.Integer(int(value))
    return sp.Float(value, 17)


def _matrix(values: np.ndarray) -> IM:
    return IM(sp.Matrix(np.atleast_2d(values).shape[0], np.atleast_2d(values).shape[1],
                        [number(v) for v in np.atleast_2d(values).ravel()]))


def urdf_robot(chain: UrdfChain, *, gravity: Sequence = (0, 0, -9.81), name: str | None = None,
               dynamics: bool = False):
    """Build the :class:`~armkit.model.robot.Robot` of a :class:`UrdfChain`.

    ``dynamics``: take each joint's ``<dynamics>`` as its friction, ``damping`` as the
    viscous coefficient :math:`F_v` and ``friction`` as the Coulomb torque :math:`F_s`
    (docs/drive-train.md); otherwise they are left out, and a note says so when the file
    gives any.

    Raises
    ------
    ModelError
        With ``dynamics``, for a negative damping or friction (naming the joint).
    """
    drive = urdf_drive(chain) if dynamics else None  # checked before the chain is built
    joints = [ChainJoint(cast(Literal["R", "P"], kind), _matrix(origin), IM(_matrix(axis).T),
                         name=joint_name)
              for (kind, origin, axis), joint_name in zip(chain.joints, chain.joint_names,
                                                          strict=True)]
    bodies = [ChainBody(number(mass), IM(_matrix(com).T), _matrix(inertia), name=links[0])
              for (mass, com, inertia), links in zip(chain.bodies, chain.folded, strict=True)]
    robot = spatial_chain(joints, bodies, tool=_matrix(chain.tool), gravity=gravity,
                          name=name or chain.name, form="urdf")
    return replace(robot, notes=urdf_notes(chain, dynamics), drive=drive)


def urdf_drive(chain: UrdfChain):
    """Return the joint friction the chain's ``<dynamics>`` give (``None`` when all are 0)."""
    drives = []
    for joint, (damping, friction) in zip(chain.joint_names, chain.dynamics, strict=True):
        for what, value in (("damping", damping), ("friction", friction)):
            if not np.isfinite(value) or value < 0:
                raise ModelError(f"joint {joint!r}: <dynamics> {what} must be a number >= 0, "
                                 f"got {value:g}")
        drives.append(JointDrive(viscous=number(damping), coulomb=number(friction)))
    return drive_or_none(drives)


def urdf_notes(chain: UrdfChain, dynamics: bool = False) -> tuple[str, ...]:
    """Say which chain was read, which links were folded and which joints locked.

    And what became of the joints' ``<dynamics>`` (``dynamics``: taken as their friction).
    """
    notes = [f"URDF chain {chain.base} → {chain.tip}: joints "
             f"{', '.join(chain.joint_names)} (q1..q{len(chain.joint_names)})."]
    folded = [f"{', '.join(links[1:])} into {links[0]}" for links in chain.folded
              if len(links) > 1]
    if folded:
        notes.append(f"Rigidly attached links folded into their bodies: {'; '.join(folded)}.")
    if chain.locked:
        notes.append(f"Joints off the chain locked at zero: {', '.join(chain.locked)}.")
    groups: dict[tuple[float, float], list[str]] = {}  # joints with the same values together
    for joint, values in zip(chain.joint_names, chain.dynamics, strict=True):
        if any(values):
            groups.setdefault(values, []).append(joint)
    given = [f"damping {damping:g}, friction {friction:g} for {', '.join(joints)}"
             for (damping, friction), joints in groups.items()]
    if given and dynamics:
        notes.append("Joint friction from the URDF's `<dynamics>` (damping as the viscous "
                     f"F_v, friction as the Coulomb F_s): {'; '.join(given)}.")
    elif given:
        notes.append(f"The URDF's `<dynamics>` ({'; '.join(given)}) are not in the model "
                     "(urdf_dynamics = true in [robot] takes them as viscous and Coulomb "
                     "friction).")
    return tuple(notes)


def load_urdf(path: str | Path, *, base: str | None = None, tip: str | None = None,
              gravity: Sequence = (0, 0, -9.81), name: str | None = None,
              dynamics: bool = False):
    """Read a URDF file and build its robot (:func:`read_urdf`, then :func:`urdf_robot`)."""
    return urdf_robot(read_urdf(path, base, tip), gravity=gravity, name=name,
                      dynamics=dynamics)


__all__ = ["UrdfChain", "fold_inertials", "load_urdf", "read_urdf", "urdf_drive", "urdf_notes",
           "urdf_robot"]
