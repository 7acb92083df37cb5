"""The ``basestate`` study: the F = 0 pre-stressed base state at each slack, continued in F to
the point's F, with its reactions, bending energy and linear stability."""

from __future__ import annotations

import numpy as np

from rodsweep.schema import StudyFile
from rodsweep.solve.branches import state_at_force, static_branch
from rodsweep.solve.planarity import oop_static
from rodsweep.solve.stability import spectrum
from rodsweep.solve.statics import BaseStateError, base_state, describe
from rodsweep.studies._scene import scene_for

COLUMNS = (
    ("E_B", "f8", "J", "bending energy of the base state"),
    ("P_norm", "f8", "1", "axial end load -R_Lx L^2 / EI (compression > 0)"),
    ("max_deflection", "f8", "m", "largest |y| of the centerline"),
    ("R0x", "f8", "N", "force of the support on the rod at s = 0, x"),
    ("R0y", "f8", "N", "force of the support on the rod at s = 0, y"),
    ("M0", "f8", "N m", "bending moment EI theta_s at s = 0"),
    ("RLx", "f8", "N", "force of the support on the rod at s = L, x"),
    ("RLy", "f8", "N", "force of the support on the rod at s = L, y"),
    ("ML", "f8", "N m", "bending moment EI theta_s at s = L"),
    ("fold_F", "f8", "N/m", "first fold of the static branch below the point's F (NaN: none)"),
    ("growth_rate", "f8", "1/s", "largest real part of the linearized eigenvalues"),
    ("stability", "str", "", "stable | neutral (undamped, on the imaginary axis) | unstable"),
    ("oop_growth", "f8", "1/s", "largest real part of the out-of-plane block (model: auto | 3d; "
                                "the rigid turn about the chord removed)"),
    ("oop_omega", "f8", "rad/s", "imaginary part of that eigenvalue"),
    ("planar_stable", "i8", "1", "stable to out-of-plane perturbations: 1 yes, 0 no, -1 not checked"),
)


def run_point(point: dict, study: StudyFile) -> dict:
    """One row. Arrays: s, s_mid, x, y, theta, kappa, tension, shear."""
    scene = scene_for(point, study)
    N = study.solver.n_elements
    eq = base_state(scene, N)
    u, fold = eq.u, float("nan")
    if scene.F > 0:
        br = static_branch(scene, eq.u, F_max=scene.F, stop_at_fold=True)
        fold = br.folds[0] if br.folds else float("nan")
        u = state_at_force(scene, eq.u, scene.F, branch=br)
        if u is None:
            raise BaseStateError(f"no static state at F = {scene.F:g} N/m: the branch folds at "
                                 f"F = {fold:.6g} N/m")
    d = describe(scene, u)
    row = {k: d[k] for k in ("E_B", "max_deflection", "R0x", "R0y", "M0", "RLx", "RLy", "ML")}
    row["P_norm"] = -d["RLx"] * scene.rod.L**2 / scene.rod.EI
    row["fold_F"] = fold
    rate = spectrum(scene, u).growth_rate()
    tol = 1e-7 / scene.rod.time_scale
    row["growth_rate"] = rate
    row["stability"] = "unstable" if rate > tol else "neutral" if rate > -tol else "stable"
    row["planar_stable"] = -1
    if study.model != "planar":
        oop = oop_static(scene, u)
        row.update(oop_growth=oop.growth, oop_omega=oop.omega, planar_stable=int(oop.stable))
    h = scene.rod.L / N
    row["_arrays"] = {"s": np.linspace(0, scene.rod.L, N + 1), "s_mid": (np.arange(N) + 0.5) * h,
                      **{k: d[k] for k in ("x", "y", "theta", "kappa", "tension", "shear")}}
    return row
