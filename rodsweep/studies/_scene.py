"""From a validated study file and one sweep point to the objects the solve layer takes."""

from __future__ import annotations

from rodsweep.model.scene import Scene, paper_scene
from rodsweep.schema import StudyFile


def scene_for(point: dict, study: StudyFile, **changes) -> Scene:
    """The scene of one sweep point (keys bc, direction, slack, drag, F as the study resolves
    them; None where an axis does not apply) with the study's rod and perturbation; ``changes``
    override point values (e.g. ``F=0.0``)."""
    point = {**point, **changes}
    return paper_scene(point["bc"], slack=point.get("slack") or 0.0,
                       F=float(point.get("F") or 0.0),
                       direction=point.get("direction") or "towards-fixed",
                       drag=point.get("drag") or "none", rod=study.rod.build(),
                       perturbation=study.perturbation.build(), pin=study.ends.pin)
