"""The study-file schema: frozen pydantic models, one per section, each field with its default
and its limit. This is the one home of every study default (the library objects Rod and Solver
give theirs to the schema) and ``configs/schema.md`` is tested against it. Light: no numba, no
YAML (that is :mod:`rodsweep.config`).

PyYAML reads YAML 1.1, where ``1e-3`` (no dot) is a *string*: number fields therefore accept
strings that ``float()`` understands.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal, Optional, Union

import numpy as np
from pydantic import (BaseModel, BeforeValidator, ConfigDict, Discriminator, Field, StrictBool,
                      Tag, field_validator, model_validator)

from rodsweep.limits import N_MIN, RHO_INF_MAX, RHO_INF_MIN, SLACK_MAX
from rodsweep.model.scene import Perturbation, Rod
from rodsweep.model.solver import Solver
from rodsweep.names import BC_ALIASES, DIRECTION_ALIASES, DRAG_NAMES, METHOD_NAMES

#: sweep axes of every study and their defaults where a study sets none
AXIS_DEFAULTS = {"bc": "FF", "direction": "towards-fixed", "slack": 0.3, "drag": "morrison",
                 "F": 20.0, "method": "linear"}
TAGS = ("scalar", "list", "range")


def _number(value: Any) -> Any:
    if isinstance(value, bool):
        raise ValueError("Input should be a number, not a boolean")
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            raise ValueError("Input should be a number") from None
    return value


Num = Annotated[float, BeforeValidator(_number), Field(allow_inf_nan=False)]
Pos = Annotated[Num, Field(gt=0)]
NonNeg = Annotated[Num, Field(ge=0)]
Fraction = Annotated[Num, Field(ge=0, le=1)]
Slack = Annotated[Num, Field(ge=0, le=SLACK_MAX)]
Int = Annotated[int, Field(strict=True)]
BCName = Literal[tuple(BC_ALIASES)]
DirectionName = Literal[tuple(DIRECTION_ALIASES)]
DragName = Literal[DRAG_NAMES]
MethodName = Literal[METHOD_NAMES]
StartName = Literal["rest", "static"]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Range(_Model):
    num: Annotated[Int, Field(ge=1)]
    spacing: Literal["linear", "log"] = "linear"

    @model_validator(mode="after")
    def _log_needs_positive(self):
        if self.spacing == "log" and not (self.start > 0 and self.stop > 0):
            raise ValueError("spacing: log needs start > 0 and stop > 0")
        return self

    def values(self) -> list[float]:
        space = np.geomspace if self.spacing == "log" else np.linspace
        return [float(f"{v:.12g}") for v in space(self.start, self.stop, self.num)]


class SlackRange(Range):
    start: Slack
    stop: Slack


class ForceRange(Range):
    start: NonNeg
    stop: NonNeg


def _kind(value: Any) -> str:
    return "list" if isinstance(value, list) else "range" if isinstance(value, dict) else "scalar"


def _axis(elem, rng=None):
    parts = [Annotated[elem, Tag("scalar")], Annotated[list[elem], Field(min_length=1), Tag("list")]]
    if rng is not None:
        parts.append(Annotated[rng, Tag("range")])
        return Optional[Annotated[Union[tuple(parts)], Discriminator(_kind)]]
    return Optional[Annotated[Union[tuple(parts)],
                              Discriminator(lambda v: _kind(v) if isinstance(v, list) else "scalar")]]


#: segments N where a study's default differs from Solver's: the basestate study meets 1e-4
#: against the exact elastica at 200 (docs/performance.md); dynamic studies use 50, the knee of
#: the work-precision chart
DEFAULT_N_ELEMENTS = {"basestate": 200}
_ROD, _SOLVER = Rod(), Solver()


class RodModel(_Model):
    """Overrides of the paper's Table 1, SI units (defaults: :class:`rodsweep.model.scene.Rod`)."""

    L: Pos = _ROD.L
    d: Pos = _ROD.d
    m: Pos = _ROD.m
    E: Pos = _ROD.E
    G: Pos = _ROD.G
    I: Pos = _ROD.I
    I3: Pos = _ROD.I3
    Cn: NonNeg = _ROD.Cn
    Ct: NonNeg = _ROD.Ct
    rho_f: Pos = _ROD.rho_f
    rotary_inertia: StrictBool = _ROD.rotary_inertia
    I1: Optional[Pos] = _ROD.I1
    I2: Optional[Pos] = _ROD.I2

    def build(self) -> Rod:
        return Rod(**self.model_dump())


class SweepModel(_Model):
    """Sweep axes; ``None`` means the study default. The sweep is their Cartesian product."""

    bc: _axis(BCName) = None
    direction: _axis(DirectionName) = None
    slack: _axis(Slack, SlackRange) = None
    drag: _axis(DragName) = None
    F: _axis(NonNeg, ForceRange) = None
    method: _axis(MethodName) = None


class ForceModel(_Model):
    bracket: tuple[NonNeg, NonNeg] = (0.5, 40.0)
    rtol: Annotated[Num, Field(gt=0, lt=0.5)] = 0.005
    F_max: Pos = 100.0
    downward: StrictBool = False
    #: bisection protocol(s): rest (F switched on at the F = 0 base state) | static (start on the
    #: continued branch); a list runs each, the first gives F_cr (rodsweep.solve.critical)
    start: Union[StartName, Annotated[list[StartName], Field(min_length=1, max_length=2)]] = "rest"
    ramp: NonNeg = 0.0
    #: bisection only: none (the wide ``bracket``) | linear (start at the point's linear onset,
    #: a bracket ~3.8 rtol wide moved by the runs while its ends agree: 4 runs when it holds; the
    #: search location then comes from the linear method; docs/accuracy.md)
    seed: Literal["none", "linear"] = "none"

    @field_validator("bracket")
    @classmethod
    def _ordered(cls, value):
        if not value[0] < value[1]:
            raise ValueError("bracket must be [lo, hi] with lo < hi (N/m)")
        return value


class SolverModel(_Model):
    #: filled in by StudyFile from DEFAULT_N_ELEMENTS (else Solver's) when the file omits it
    n_elements: Annotated[Int, Field(ge=N_MIN)] = _SOLVER.n_elements
    dt: Pos = _SOLVER.dt
    rho_inf: Annotated[Num, Field(ge=RHO_INF_MIN, le=RHO_INF_MAX)] = _SOLVER.rho_inf
    t_end: Pos = 40.0
    t_max: Pos = 400.0
    newton_tol: Pos = _SOLVER.newton_tol
    max_newton: Annotated[Int, Field(ge=1)] = _SOLVER.max_newton
    #: richardson: every measured value also at 2N (and dt / 2), extrapolated (docs/accuracy.md)
    refine: Literal["none", "richardson"] = "none"
    #: frequency study: the analysed window is at most min(40 s, window_cycles periods) and the
    #: run stops once its steady part covers it; null: the fixed 40 s window (docs/accuracy.md).
    #: Planar runs only: 3D runs stop on two agreeing windows of min(40 s, a third of the run)
    #: (solve.motion3d), which a quasi-periodic motion's slower second frequency needs
    window_cycles: Optional[Annotated[Num, Field(ge=8)]] = 30.0

    def build(self) -> Solver:
        return Solver(n_elements=self.n_elements, dt=self.dt, rho_inf=self.rho_inf,
                      newton_tol=self.newton_tol, max_newton=self.max_newton)


class PerturbationModel(_Model):
    amplitude: Num = 1e-3
    duration: Pos = 0.5
    #: 3D model only (the planar model kicks in plane): in-plane (+y), out-of-plane (+z) or
    #: both ((y + z)/sqrt 2)
    direction: Literal["in-plane", "out-of-plane", "both"] = "both"

    def build(self) -> Perturbation:
        return Perturbation(amplitude=self.amplitude, duration=self.duration,
                            direction=self.direction)


class OutputModel(_Model):
    path: Optional[str] = None
    save_dt: Pos = 0.05
    points: Annotated[list[Fraction], Field(min_length=1)] = [0.25, 0.5, 0.75]
    traces: StrictBool = False


class EndsModel(_Model):
    """3D model only: what a pinned end is. ``spherical``: position fixed, moment free about
    every axis (twist free); ``hinge``: position fixed, rotation only about the axis normal to
    the plane of the base state."""

    pin: Literal["spherical", "hinge"] = "spherical"


class ContinuationModel(_Model):
    """The ``cycles`` study: continuation of the periodic-orbit branch in F (docs/cycles.md).
    ``F_start`` None: (1 + start_margin) x the linear onset."""

    F_start: Optional[Pos] = None
    start_margin: Annotated[Num, Field(gt=0, le=1)] = 0.05
    F_min: NonNeg = 0.0
    F_max: Pos = 60.0
    ds: Pos = 0.05
    max_points: Annotated[Int, Field(ge=2)] = 40
    t_settle: Pos = 100.0
    T_max_factor: Annotated[Num, Field(gt=1)] = 4.0
    multipliers: Annotated[Int, Field(ge=2)] = 8


class StudyFile(_Model):
    """The whole study file."""

    study: str
    description: str = ""
    #: planar: the planar rod; 3d: the 3D Kirchhoff rod; auto: planar with an out-of-plane
    #: stability check per point, rerun in 3D where the planar answer is unstable
    model: Literal["planar", "3d", "auto"] = "planar"
    rod: RodModel = RodModel()
    ends: EndsModel = EndsModel()
    sweep: SweepModel = SweepModel()
    force: ForceModel = ForceModel()
    solver: SolverModel = SolverModel()
    perturbation: PerturbationModel = PerturbationModel()
    output: OutputModel = OutputModel()
    continuation: ContinuationModel = ContinuationModel()

    @model_validator(mode="before")
    @classmethod
    def _study_default_n(cls, data):
        """The study's own default number of segments, where the file gives none."""
        if isinstance(data, dict) and isinstance(data.get("study"), str):
            solver = data.get("solver")
            if solver is None or (isinstance(solver, dict) and "n_elements" not in solver):
                n = DEFAULT_N_ELEMENTS.get(data["study"], _SOLVER.n_elements)
                data = {**data, "solver": {**(solver or {}), "n_elements": n}}
        return data


#: section path -> its model (for "unknown key; allowed: ..." messages)
SECTION_MODELS = {(): StudyFile, ("rod",): RodModel, ("sweep",): SweepModel,
                  ("force",): ForceModel, ("solver",): SolverModel,
                  ("perturbation",): PerturbationModel, ("output",): OutputModel,
                  ("ends",): EndsModel, ("continuation",): ContinuationModel,
                  ("sweep", "slack"): SlackRange, ("sweep", "F"): ForceRange}
