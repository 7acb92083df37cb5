"""The steady 3D motion of a scene: integrate the 3D rod until what the material point s = 0.75 L
does stops changing, then classify it (:func:`rodsweep.observables.classify_motion`: static,
planar flapping, whirling, periodic 3D, quasi-periodic, chaotic) and measure its frequencies,
amplitude and energy budget.

A run is extended by ``t_end`` at a time (up to ``t_max``) until two consecutive windows of
``window`` seconds give the same class and frequencies within 0.5 % and amplitudes within 2 %.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rodsweep import observables as obs
from rodsweep.model import rod3d as R3
from rodsweep.model.scene import Scene
from rodsweep.model.solver import Solver
from rodsweep.solve.model3d import integrate3d, material_point

SIGNAL_S = 0.75
#: half range of the signal point below which the rod is at rest (fraction of L), as the
#: planar frequency study's amplitude floor
MIN_AMPLITUDE = 1e-3


@dataclass
class Motion3D:
    """A measured 3D steady state: ``motion`` (class), ``freq_hz``, ``freq2_hz`` (Hz),
    ``amplitude`` (m, largest transverse half range of s = 0.75 L), ``z_amplitude`` (m, half
    range of its out-of-plane coordinate), ``settled`` (two windows agreed), ``P_follower``,
    ``P_drag`` (W, averaged over the last window), ``t_total`` (s integrated), ``final`` (the
    last State3D) and ``channels`` (t, path of the signal point, E_B, E_K, W_F, D)."""

    motion: str
    freq_hz: float
    freq2_hz: float
    amplitude: float
    z_amplitude: float
    settled: bool
    P_follower: float
    P_drag: float
    t_total: float
    final: R3.State3D
    channels: dict


def _same(a: obs.Motion, b: obs.Motion) -> bool:
    if a.motion != b.motion:
        return False
    if a.motion == "static":
        return True
    close = [abs(x / y - 1) < 5e-3 for x, y in ((a.freq_hz, b.freq_hz), (a.freq2_hz, b.freq2_hz))
             if math.isfinite(x) and math.isfinite(y) and y != 0]
    return all(close) and abs(a.amplitude / b.amplitude - 1) < 0.02


def measure3d(scene: Scene, state: R3.State3D, *, solver: Solver, t_end: float, t_max: float,
              save_dt: float, window: float = 40.0) -> Motion3D:
    """Integrate ``scene`` in 3D from ``state`` to a steady motion and classify it."""
    L = scene.rod.L
    parts = []
    st, init = state, True
    t0 = state.t
    while True:
        tr = integrate3d(scene, st, solver=solver, t_end=st.t + t_end, save_dt=save_dt, init=init)
        if not tr.ok:
            raise RuntimeError(tr.message)
        init = False
        parts.append(tr)
        st = tr.final
        t = np.concatenate([p.t if i == 0 else p.t[1:] for i, p in enumerate(parts)])
        path = np.concatenate([material_point(p, SIGNAL_S) if i == 0 else material_point(p, SIGNAL_S)[1:]
                               for i, p in enumerate(parts)])
        span = t[-1] - t0
        w = min(window, span / 3)
        b = t >= t[-1] - w
        a = (t >= t[-1] - 2 * w) & ~b
        atol = MIN_AMPLITUDE * L
        mb = obs.classify_motion(t[b], path[b], atol=atol)
        ma = obs.classify_motion(t[a], path[a], atol=atol)
        settled = _same(ma, mb)
        if settled or st.t - t0 >= t_max - 1e-9:
            break
    chan = {k: np.concatenate([getattr(p, k) if i == 0 else getattr(p, k)[1:]
                               for i, p in enumerate(parts)]) for k in ("E_B", "E_K", "W_F", "D")}
    tb = t[b]
    P_F = (np.interp(tb[-1], t, chan["W_F"]) - np.interp(tb[0], t, chan["W_F"])) / (tb[-1] - tb[0])
    P_D = (np.interp(tb[-1], t, chan["D"]) - np.interp(tb[0], t, chan["D"])) / (tb[-1] - tb[0])
    z = path[b, 2]
    return Motion3D(mb.motion, mb.freq_hz, mb.freq2_hz, mb.amplitude, 0.5 * float(np.ptp(z)),
                    settled, float(P_F), float(P_D), float(st.t - t0), st,
                    {"t": t, "path": path, **chan})
