"""Physical description of a planar rod scene and its translation to kernel arrays.

A :class:`Scene` is everything the physics needs: the rod (:class:`Rod`, defaults = Table 1 of
Fatehiboroujeni, Gopinath & Goyal, "Effect of boundary constraints on the nonlinear flapping of
filaments animated by follower forces"), the two ends (:class:`End`), the follower force density
and its direction, the drag law and the perturbation that starts a run. The numerical
resolution lives elsewhere (:class:`rodsweep.model.solver.Solver`); the kernel arrays are made
by :func:`rodsweep.model.state.kernel_arrays`, so that the same scene can be solved at
several resolutions.

Conventions (see ``docs/model.md``):

* arc length ``s`` runs from end 0 (``s = 0``) to end L (``s = L``); the unstressed rod lies on
  the x axis with end 0 at the origin;
* the follower force per length is ``-sigma * F * r_s`` with ``sigma = +1`` when the force points
  towards end 0 and ``-1`` towards end L;
* the paper's scenes clamp end 0: cantilever (clamped-free), FF (clamped-clamped) and PF
  (clamped-pinned, pin at end L). "towards-fixed" (the paper's P->F for PF, and compressive for
  the cantilever) therefore means towards end 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from rodsweep.limits import SLACK_MAX
from rodsweep.names import BC_ALIASES, DIRECTION_ALIASES, DRAG_NAMES

END_KINDS = ("free", "pinned", "clamped")
PIN_KINDS = ("spherical", "hinge")
KICK_DIRECTIONS = {"in-plane": (0.0, 1.0, 0.0), "out-of-plane": (0.0, 0.0, 1.0),
                   "both": (0.0, math.sqrt(0.5), math.sqrt(0.5))}
DRAG_LAWS = DRAG_NAMES
DIRECTIONS = ("to0", "toL")

#: paper scenes: name -> (kind at end 0, kind at end L); aliases map onto these names
BC_SCENES = {"cantilever": ("clamped", "free"), "FF": ("clamped", "clamped"), "PF": ("clamped", "pinned")}
#: user direction names -> the end the force points towards (end 0 is the clamp in paper scenes)
DIRECTION_TO_END = {name: ("to0" if canon == "towards-fixed" else "toL")
                    for name, canon in DIRECTION_ALIASES.items()}


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (value > 0.0 and math.isfinite(value)):
        raise ValueError(f"{name} must be a finite number > 0 (got {value!r})")
    return value


@dataclass(frozen=True)
class Rod:
    """Material and fluid properties of the rod, SI units (defaults: the paper's Table 1).

    ``Cn``, ``Ct`` are used literally in both drag laws (physics.md section 3): the Stokes-like
    law's coefficients then carry units s/m, so ``c_n = rho_f d Cn / 2`` is 0.48 N s/m^2 for the
    defaults.
    """

    L: float = 8.0          # m
    d: float = 0.0096       # m
    m: float = 0.2019       # kg/m
    E: float = 68.95e9      # Pa
    G: float = 27.58e9      # Pa
    I: float = 4.24e-10     # m^4 (tabulated; pi d^4/64 would be 1.7% smaller)
    I3: float = 8.48e-10    # m^4
    Cn: float = 0.1
    Ct: float = 0.01
    rho_f: float = 1000.0   # kg/m^3
    rotary_inertia: bool = True
    #: 3D model only: second moments about the directors d1 (out of the base state's plane) and
    #: d2 (in plane), m^4; None means I (a round rod)
    I1: float | None = None
    I2: float | None = None

    def __post_init__(self):
        for name in ("L", "d", "m", "E", "G", "I", "I3", "rho_f"):
            _positive(name, getattr(self, name))
        for name in ("I1", "I2"):
            if getattr(self, name) is not None:
                _positive(name, getattr(self, name))
        for name in ("Cn", "Ct"):
            value = float(getattr(self, name))
            if not (value >= 0.0 and math.isfinite(value)):
                raise ValueError(f"{name} must be a finite number >= 0 (got {value!r})")

    @property
    def EI(self) -> float:
        """Bending stiffness, N m^2."""
        return self.E * self.I

    @property
    def rhoI(self) -> float:
        """Rotary inertia per length, kg m: (m / A) I with A = pi d^2 / 4."""
        return self.m / (math.pi * self.d**2 / 4.0) * self.I if self.rotary_inertia else 0.0

    @property
    def c_n(self) -> float:
        """Normal drag coefficient rho_f d Cn / 2 (paper eqs. 8-9)."""
        return 0.5 * self.rho_f * self.d * self.Cn

    @property
    def c_t(self) -> float:
        """Tangential drag coefficient rho_f d pi Ct / 2 (paper eqs. 8-9)."""
        return 0.5 * self.rho_f * self.d * math.pi * self.Ct

    @property
    def force_scale(self) -> float:
        """EI / L^3, N/m: the unit of the dimensionless force F L^3 / EI."""
        return self.EI / self.L**3

    @property
    def time_scale(self) -> float:
        """sqrt(m L^4 / EI), s: the unit of dimensionless time (Omega = omega * this)."""
        return math.sqrt(self.m * self.L**4 / self.EI)


@dataclass(frozen=True)
class End:
    """One end of the rod: ``kind`` clamped | pinned | free, its position and (clamped) angle.
    ``pin`` says what a pinned end is in 3D: "spherical" (moment free about every axis) or
    "hinge" (rotation only about e_z, the normal of the base state's plane); the planar model
    has one pin."""

    kind: str = "free"
    x: float = 0.0
    y: float = 0.0
    angle: float = 0.0   # rad, tangent angle imposed by a clamp
    pin: str = "spherical"

    def __post_init__(self):
        if self.kind not in END_KINDS:
            raise ValueError(f"end kind must be one of {sorted(END_KINDS)} (got {self.kind!r})")
        if self.pin not in PIN_KINDS:
            raise ValueError(f"pin must be one of {PIN_KINDS} (got {self.pin!r})")


@dataclass(frozen=True)
class Perturbation:
    """What starts the motion away from the initial state.

    A transverse dead load per length ``amplitude * (EI/L^3) * (s/L) * sin(pi t/duration)``
    along +y, acting for ``0 <= t < duration`` and then removed: a smooth kick with components
    on symmetric and antisymmetric modes alike. ``amplitude = 0`` starts the run unperturbed.
    ``direction`` (3D model only; the planar model always kicks along +y): "in-plane" (+y),
    "out-of-plane" (+z) or "both" ((y + z)/sqrt 2).
    """

    amplitude: float = 0.0
    duration: float = 0.5   # s
    direction: str = "both"

    def __post_init__(self):
        if not math.isfinite(self.amplitude):
            raise ValueError(f"perturbation amplitude must be finite (got {self.amplitude!r})")
        _positive("perturbation duration", self.duration)
        if self.direction not in KICK_DIRECTIONS:
            raise ValueError(f"perturbation direction must be one of {tuple(KICK_DIRECTIONS)} "
                             f"(got {self.direction!r})")

    @property
    def vector(self) -> tuple[float, float, float]:
        """Unit direction of the kick in 3D."""
        return KICK_DIRECTIONS[self.direction]


@dataclass(frozen=True)
class Scene:
    """A planar rod scene: rod, ends, follower force, drag and perturbation."""

    rod: Rod = field(default_factory=Rod)
    end0: End = field(default_factory=lambda: End("clamped"))
    endL: End = field(default_factory=lambda: End("free", x=8.0))
    F: float = 0.0               # N/m, follower force density magnitude
    direction: str = "to0"       # the end the force points towards
    drag: str = "none"
    perturbation: Perturbation = field(default_factory=Perturbation)

    def __post_init__(self):
        if not (math.isfinite(self.F) and self.F >= 0.0):
            raise ValueError(f"F must be a finite force density >= 0 N/m (got {self.F!r})")
        if self.direction not in DIRECTIONS:
            raise ValueError(f"direction must be one of {DIRECTIONS} (got {self.direction!r})")
        if self.drag not in DRAG_LAWS:
            raise ValueError(f"drag must be one of {sorted(DRAG_LAWS)} (got {self.drag!r})")
        if self.end0.kind == "free" and self.endL.kind == "free":
            raise ValueError("at least one end must be pinned or clamped (free-free rods drift)")
        if self.end0.kind != "free" and self.endL.kind != "free":
            gap = math.hypot(self.endL.x - self.end0.x, self.endL.y - self.end0.y)
            if gap > self.rod.L * (1 + 1e-12):
                raise ValueError(
                    f"ends {gap:.6g} m apart cannot be held by an inextensible rod of length "
                    f"{self.rod.L:.6g} m")

    @property
    def sigma(self) -> float:
        """+1 when the follower force points towards end 0, -1 towards end L."""
        return 1.0 if self.direction == "to0" else -1.0

    @property
    def slack(self) -> float:
        """1 - L_ee/L for a rod held at both ends; NaN when one end is free."""
        if "free" in (self.end0.kind, self.endL.kind):
            return float("nan")
        gap = math.hypot(self.endL.x - self.end0.x, self.endL.y - self.end0.y)
        return 1.0 - gap / self.rod.L

    def with_(self, **changes) -> "Scene":
        """A copy with some fields replaced (``F``, ``drag``, ``perturbation`` ...)."""
        return replace(self, **changes)


def paper_scene(bc: str, *, slack: float = 0.0, F: float = 0.0, direction: str = "towards-fixed",
                drag: str = "none", rod: Rod | None = None,
                perturbation: Perturbation | None = None, pin: str = "spherical") -> Scene:
    """One of the paper's scenes: cantilever, FF or PF (aliases accepted), end 0 clamped at the
    origin, end L at ``(L (1 - slack), 0)``; ``slack`` is ignored for the cantilever.

    ``direction``: towards-fixed (P-to-F) | away-from-fixed (F-to-P); ``pin``: what the pin of
    PF is in 3D (spherical | hinge).
    """
    rod = rod or Rod()
    if bc not in BC_ALIASES:
        raise ValueError(f"bc must be one of {sorted(BC_ALIASES)} (got {bc!r})")
    if direction not in DIRECTION_ALIASES:
        raise ValueError(f"direction must be one of {sorted(DIRECTION_ALIASES)} (got {direction!r})")
    kind0, kindL = BC_SCENES[BC_ALIASES[bc]]
    slack = float(slack)
    if kindL == "free":
        slack = 0.0
    elif not (0.0 <= slack <= SLACK_MAX):
        raise ValueError(f"slack must lie in [0, {SLACK_MAX}] (got {slack!r})")
    return Scene(rod=rod, end0=End(kind0), endL=End(kindL, x=rod.L * (1.0 - slack), pin=pin), F=float(F),
                 direction=DIRECTION_TO_END[direction], drag=drag,
                 perturbation=perturbation or Perturbation())
