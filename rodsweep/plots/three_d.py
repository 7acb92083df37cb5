"""Figures of a 3D run (``model: 3d`` simulate arrays x, y, z, twist, t): the centreline in 3D
over the last period, the path of the tip (or, for a rod held at both ends, of s = 0.75 L) seen
along the clamp axis x (a whirl is a circle, planar flapping a line), and the twist along s."""

from __future__ import annotations

import numpy as np

from rodsweep import observables as obs


def _signal_index(y: np.ndarray, z: np.ndarray) -> int:
    """The free tip when it moves, else the node at s = 0.75 L."""
    N = y.shape[1] - 1
    tip_moves = np.ptp(y[:, -1]) + np.ptp(z[:, -1]) > 0
    return N if tip_moves else int(round(0.75 * N))


def simulate3d_figure(traj: dict, title: str = ""):
    """Three panels: 3D centreline snapshots over the last period, the transverse (y, z) path of
    the signal point, the twist angle along s at the same snapshots."""
    from matplotlib.figure import Figure  # noqa: PLC0415 - lazy: ~1.5 s, only when drawing
    t, x, y, z, tw = (np.asarray(traj[k]) for k in ("t", "x", "y", "z", "twist"))
    j = _signal_index(y, z)
    sig = y[:, j] if np.ptp(y[:, j]) >= np.ptp(z[:, j]) else z[:, j]
    try:
        ta, tb = obs.last_periods(t, sig, 1)
    except ValueError:
        ta, tb = t[0], t[-1]
    snaps = np.flatnonzero((t >= ta) & (t <= tb))
    snaps = snaps[np.linspace(0, len(snaps) - 1, min(8, len(snaps))).astype(int)] if len(snaps) else [len(t) - 1]
    fig = Figure(figsize=(13.5, 4.2), layout="constrained")
    ax3 = fig.add_subplot(1, 3, 1, projection="3d")
    path = fig.add_subplot(1, 3, 2)
    twist = fig.add_subplot(1, 3, 3)
    N = x.shape[1] - 1
    s = np.linspace(0.0, 1.0, N + 1)
    colors = [f"C{i % 10}" for i in range(len(snaps))]
    for c, k in zip(colors, snaps):
        ax3.plot(x[k], y[k], z[k], color=c, lw=1.2)
        twist.plot(s, tw[k], color=c, lw=1.0, label=f"t = {t[k]:.2f} s")
    ax3.set(xlabel="x (m)", ylabel="y (m)", zlabel="z (m)", title=title or "centreline over one period")
    late = t >= t[0] + 2.0 / 3.0 * (t[-1] - t[0])
    path.plot(y[late, j], z[late, j], color="C0", lw=0.8)
    lim = 1.05 * max(np.abs(y[late, j]).max(), np.abs(z[late, j]).max(), 1e-9)
    path.set(xlim=(-lim, lim), ylim=(-lim, lim), aspect="equal", xlabel="y (m)", ylabel="z (m)",
             title=f"path of s = {s[j]:.2f} L seen along x (last third of the run)")
    twist.set(xlabel="s / L", ylabel="twist (rad)", title="twist along s")
    twist.legend(fontsize="x-small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig
