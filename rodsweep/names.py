"""User-facing names of the sweep's categorical axes and their canonical forms, shared by
:mod:`rodsweep.config` (which must stay light: no numba) and :mod:`rodsweep.model.scene`."""

#: end conditions of the paper's scenes: user name -> canonical name
BC_ALIASES = {
    "cantilever": "cantilever", "clamped-free": "cantilever", "CF": "cantilever",
    "FF": "FF", "clamped-clamped": "FF", "CC": "FF",
    "PF": "PF", "clamped-pinned": "PF", "CP": "PF",
}
#: direction of the follower force: user name -> canonical name ("towards-fixed": towards the
#: clamp at s = 0, the paper's P->F for PF and compressive for the cantilever)
DIRECTION_ALIASES = {
    "towards-fixed": "towards-fixed", "P-to-F": "towards-fixed", "to0": "towards-fixed",
    "away-from-fixed": "away-from-fixed", "F-to-P": "away-from-fixed", "toL": "away-from-fixed",
}
DRAG_NAMES = ("none", "stokes", "morrison")
METHOD_NAMES = ("linear", "bisection")
