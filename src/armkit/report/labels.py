r"""Reader-facing names of result keys: words with units, or the formula's symbol.

results.json keeps the keys (``path_error_rms``, ``Mp_value``); the reports show
:func:`label`, e.g. ``path error RMS [m]`` or ``$M_p(q^*)$``. A key that is not known
is turned into words (underscores to spaces, abbreviations spelled out), so no internal
key reaches the reader verbatim.

Examples
--------
>>> label("path_error_rms")
'path error RMS [m]'
>>> label("Mp_value")
'$M_p(q^*)$'
>>> label("J_value")
'$J(q^*)$'
>>> label("detJ_meaning")
'meaning of the determinant'
>>> label("switching-points")
'switching-points'
"""

from __future__ import annotations

import re

SYMBOLS = {
    "M": "M(q)", "J": "J(q)", "p": "p(q)", "Mp": "M_p(q)", "detJ": r"\det J(q)",
    "Jinv": "J^{-1}(q)", "Mp_inverse": "M_p^{-1}(q)", "h": "h(q)", "A": "A(q)", "D": "D(q)",
    "E": "E(q)", "F": "F(q)", "MF": "M F", "det_AD": r"\det \begin{pmatrix}A \\ D\end{pmatrix}",
    "c": r"c(q, \dot q)", "g": "g(q)", "e": "e", "de": r"\dot e", "qd": "q_d",
    "dqd": r"\dot q_d", "ddqd": r"\ddot q_d", "q0": "q_0", "B": "B", "delta_u": r"\Delta u",
    "u_fbl": r"u_{\mathrm{FBL}}", "u_glb": r"u_{\mathrm{GLB}}", "lambda": r"\lambda",
    "v": "v", "u": "u", "dv": r"\dot v", "T": "T", "dt": r"\Delta t", "M_ddqd": r"M \ddot q_d",
    "Kp_e": "K_P e", "feature": "s",
}
"""Keys that name a formula's symbol: shown as math."""

WORDS = {
    "detJ_meaning": "meaning of the determinant",
    "singularities": "singularities",
    "singular_configurations": "singular configurations",
    "isotropy_conditions": "isotropy conditions",
    "isotropic_configurations": "isotropic configurations",
    "isotropic_configurations_value": "isotropic configurations (given parameters)",
    "isotropy_at_q": "isotropy condition at $q^*$",
    "isotropy_at_q_parameters": "parameter values isotropic at $q^*$",
    "singular_at_q": "singular at $q^*$",
    "isotropy_index": "isotropy index (smallest / largest eigenvalue)",
    "Mp_eigenvalues": "eigenvalues of $M_p(q^*)$ [kg]",
    "Mp_axes": "principal axes of $M_p(q^*)$ (columns)",
    "acceleration_semi_axes": "acceleration ellipse semi-axes [m/s² per N]",
    "velocity_semi_axes": "velocity ellipse semi-axes",
    "dynamic_manipulability_semi_axes": "dynamic manipulability semi-axes",
    "dynamic_manipulability_axes": "dynamic manipulability axes",
    "force_check": "tip acceleration under test forces",
    "Mp_route_difference": "difference between the two routes to $M_p(q^*)$",
    "tracking_error_no_obstacle": "path error without obstacle [m]",
    "representative_case": "representative case",
    "center": "obstacle center [m]", "radius": "obstacle radius [m]",
    "null_basis_note": "null-space basis",
    "velocity_order": "order of the camera-velocity components",
    "rank_generic": "generic rank",
    "rank_A": "rank of $A$",
    "constraint_count": "number of constraints",
    "pseudo_velocity_meaning": "meaning of the pseudo-velocity",
    "D_choice": "choice of $D(q)$",
    "max_dq": "max joint speed [rad/s]",
    "max_dq_jump": "max joint-velocity jump [rad/s]",
    "max_dq_jump_mean": "mean largest joint-velocity jump [rad/s]",
    "max_dq_jump_at_switch": "max joint-velocity jump at a switch [rad/s]",
    "max_dq_jump_smooth": "max joint-velocity jump between switches [rad/s]",
    "completion_time": "completion time [s]",
    "avoid_time": "time in avoidance [s]",
    "switches": "switches per episode",
    "blind_near": "obstacle near but not sensed (episodes)",
    "blind_near_cases": "obstacle near but not sensed (episodes)",
    "excluded_cases": "excluded episodes",
    "collisions_unseen": "collisions and unseen obstacles",
    "min_depth": "min feature depth [m]",
    "converged_time": "convergence time [s]",
    "final_time": "final time [s]",
    "max_speed": "max camera speed [m/s]",
    "decay_rate": "error decay rate [1/s]",
    "commanded_rate": "commanded decay rate [1/s]",
    "final_position_error": "final position error [m]",
    "final_rotation_error": "final rotation error [rad]",
    "torque_max": "max torque [N m]", "torque_rms": "RMS torque [N m]",
    "error_rms": "RMS tracking error [rad]", "error_final": "final tracking error [rad]",
    "error_max_second_half": "max tracking error, second half [rad]",
    "diverged_at": "diverged at [s]",
}
"""Keys named in words (with units)."""

_TOKENS = {"rms": "RMS", "dq": "joint-velocity", "avoid": "avoidance", "ddq": "acceleration",
           "mp": "$M_p$", "q": "$q$", "3d": "3-D", "at": "at", "num": "number of"}
_UNITS = (("path_error", "[m]"), ("clearance", "[m]"), ("_time", "[s]"), ("time_", "[s]"))
_SUFFIXES = (("_value", " at the evaluation point $q^*$"), ("_at_t", " at $t^*$"),
             ("_symbolic", " (symbolic)"), ("_link_parameters", " (link parameters)"),
             ("_deg", " [deg]"))
_INDEXED = re.compile(r"^(Mp|T|a|m|I|d|l)(\d+)$")


def _symbol(key: str) -> str | None:
    """Return ``$...$`` for a key that names a symbol (``Mp11``, ``T2``, ``a3``), else None."""
    if key in SYMBOLS:
        return f"${SYMBOLS[key]}$"
    match = _INDEXED.match(key)
    if match:
        base, index = match.groups()
        if base == "Mp":
            return f"$M_{{p,{index}}}$"
        return f"${base}_{{{index}}}$"
    return None


def label(key: str, symbols: bool = True) -> str:
    """Return the reader-facing name of a result key (Markdown with TeX math).

    ``symbols``: also name formula keys by their symbol (``M`` -> :math:`M(q)`); off for
    keys nested in a value, whose meaning depends on the mapping that holds them.
    """
    key = str(key)
    if "$" in key or " " in key:  # already words or math (``$q_{1} = 0$``)
        return key
    if key in WORDS:
        return WORDS[key]
    symbol = _symbol(key) if symbols else None
    if symbol is not None:
        return symbol
    base = key.removesuffix("_value")
    if symbols and base != key and SYMBOLS.get(base, "").endswith("(q)"):
        return f"${SYMBOLS[base][:-3]}(q^*)$"
    for suffix, words in _SUFFIXES:
        if key.endswith(suffix) and len(key) > len(suffix):
            return label(key[: -len(suffix)], symbols) + words
    if "_" not in key:
        return key
    words = " ".join(_TOKENS.get(t.lower(), t) for t in key.split("_"))
    units = next((u for pattern, u in _UNITS if pattern in f"_{key}_"), "")
    if key.endswith("_rate") and key != "decay_rate":
        units = "(share of episodes)" if not units else units
    return f"{words} {units}".strip()
