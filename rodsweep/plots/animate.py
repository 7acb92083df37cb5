"""Animation of one simulated run from its stored arrays (``x``, ``y`` per node over ``t`` and
the tracked ``points``): the rod over time with the paths of its material points, written as
a GIF (pillow) or an MP4 (ffmpeg, when present).

Frames are decimated evenly to at most ``max_frames`` and drawn at a low dpi, so that a 50 s
run makes a GIF of a few hundred kB.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np

from rodsweep import store
from rodsweep.plots.common import (NothingToPlot, colors, figure, point_labels, run_label,
                                   run_slug, s_points)


class AnimationError(ValueError):
    """An animation that cannot be made as asked (unknown point, unknown format, no ffmpeg)."""


def pick_run(path, point: str | int | None = None, study: str = "simulate"):
    """(label, slug, trajectory) of one run of ``path`` with stored x, y over t: ``point`` is a
    run id, a row index (``"2"`` or ``2``) or None for the first run that has them.
    AnimationError for a file without that study or an unknown point; NothingToPlot when no
    run (or not the one asked for) has a stored trajectory, e.g. all failed."""
    studies = store.studies_in(path)
    if study not in studies:
        raise AnimationError(f"{path}: no '{study}' study to animate (present: {', '.join(studies) or 'none'})")
    table, _ = store.read_table(path, study)
    ids = list(table["run_id"])
    flat = store.read_arrays(path, study)

    def trajectory(i):
        traj = flat if ("t" in flat and i == 0 and len(ids) == 1) else store.read_arrays(path, study, ids[i])
        return traj if all(k in traj for k in ("t", "x", "y")) else None

    if point is None:
        rows = range(len(ids))
    else:
        text = str(point)
        if text in ids:
            rows = [ids.index(text)]
        elif text.lstrip("-").isdigit() and -len(ids) <= int(text) < len(ids):
            rows = [int(text) % len(ids)]
        else:
            raise AnimationError(f"{path}: no run '{point}' (run ids: {', '.join(ids[:6])}"
                                 f"{' ...' if len(ids) > 6 else ''}; or an index 0..{len(ids) - 1})")
    for i in rows:
        traj = trajectory(i)
        if traj is not None:
            return run_label(table, i), run_slug(table, i), traj
    which = f"run {ids[rows[0]]} ({table['status'][rows[0]]})" if point is not None else "no run"
    raise NothingToPlot(f"{path}: {which} has a stored trajectory (x, y over t) to animate")


def frame_indices(n: int, max_frames: int) -> np.ndarray:
    """At most ``max_frames`` evenly spaced indices of 0..n-1, first and last included."""
    if n <= max_frames:
        return np.arange(n)
    return np.unique(np.linspace(0, n - 1, max(2, max_frames)).round().astype(int))


def animate_run(path, out: str | Path | None = None, *, point: str | int | None = None,
                fps: int = 20, max_frames: int = 200, dpi: int = 80, trail: float | None = None) -> Path:
    """Write the animation of one run of ``path`` (see :func:`pick_run`) to ``out`` (.gif or
    .mp4; default ``<results stem>-<run>.gif`` beside the results file); returns its path.

    Each frame shows the rod at t (black), the clamped end, and the tracked material points
    (labelled s/L) with their paths over the last ``trail`` seconds (default: the whole run so
    far). Axis limits are fixed to the whole run, equal aspect.
    """
    path = Path(path)
    label, slug, traj = pick_run(path, point)
    if "z" in traj:                 # a 3D run (model: 3d): what is drawn is its x-y projection
        label += " (x-y projection)"
    out = Path(out) if out is not None else path.with_name(f"{path.stem}-{slug}.gif")
    suffix = out.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise AnimationError(f"{out}: choose a .gif or .mp4 file name")
    if fps < 1 or max_frames < 2:
        raise AnimationError("fps must be >= 1 and max_frames >= 2")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise AnimationError("writing .mp4 needs ffmpeg on PATH; write a .gif instead (pillow)")
    t = np.asarray(traj["t"], float)
    x, y = np.asarray(traj["x"], float), np.asarray(traj["y"], float)
    P = np.asarray(traj["points"], float) if np.ndim(traj.get("points")) == 3 else np.zeros((len(t), 0, 2))
    frames = frame_indices(len(t), max_frames)
    fig, (ax,) = figure(width=6.0, height=4.2)
    pad = 0.05 * max(np.ptp(x), np.ptp(y), 1e-9)
    ax.set(xlim=(x.min() - pad, x.max() + pad), ylim=(y.min() - pad, y.max() + pad), aspect="equal",
           xlabel="x (m)", ylabel="y (m)")
    ax.plot([x[0, 0]], [y[0, 0]], "ks", ms=5, label="clamped end")
    rod, = ax.plot(x[0], y[0], "k-", lw=2.0, label="rod")
    moving = [rod]
    for j, (name, c) in enumerate(zip(point_labels(P.shape[1], s_points(path)), colors(P.shape[1]))):
        moving.append(ax.plot(P[:1, j, 0], P[:1, j, 1], "-", color=c, lw=0.9, label=name)[0])
        moving.append(ax.plot(P[:1, j, 0], P[:1, j, 1], "o", color=c, ms=5)[0])
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize="small",
              frameon=False)
    ax.set_title(f"{label}\nt = {t[-1]:6.2f} s of {t[-1]:g} s", fontsize="medium")
    moving.append(ax.title)
    images = _frames(fig, moving, frames, lambda k: _update(k, t, x, y, P, moving, label, trail), dpi)
    out.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".gif":
        first, *rest = images
        first.save(out, save_all=True, append_images=rest, duration=int(round(1000 / fps)), loop=0,
                   optimize=True)
    else:
        _write_mp4(out, images, fps)
    return out


def _update(k, t, x, y, P, moving, label, trail):
    """Move the rod, the point paths (over the last ``trail`` s) and the clock to frame k."""
    rod, *lines, title = moving
    rod.set_data(x[k], y[k])
    k0 = 0 if trail is None else int(np.searchsorted(t, t[k] - trail))
    for j in range(P.shape[1]):
        lines[2 * j].set_data(P[k0:k + 1, j, 0], P[k0:k + 1, j, 1])
        lines[2 * j + 1].set_data(P[k:k + 1, j, 0], P[k:k + 1, j, 1])
    title.set_text(f"{label}\nt = {t[k]:6.2f} s of {t[-1]:g} s")


def _frames(fig, moving, frames, update, dpi):
    """Pillow images of the frames, by blitting: the static part (axes, ticks, legend) is drawn
    once on an Agg canvas, then each frame restores it and draws only the moving artists
    (a full draw per frame costs ~0.2 s; this ~10 ms)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: PLC0415 - lazy, see figure()
    from PIL import Image  # noqa: PLC0415 - pillow comes with matplotlib; only for animations
    fig.set_dpi(dpi)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()                   # lay out once, then freeze: no layout per frame
    fig.set_layout_engine("none")
    for artist in moving:
        artist.set_animated(True)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    rgb = []
    for k in frames:
        update(k)
        canvas.restore_region(background)
        for artist in moving:
            fig.draw_artist(artist)
        rgb.append(Image.frombuffer("RGBA", canvas.get_width_height(), bytes(canvas.buffer_rgba()),
                                    "raw", "RGBA", 0, 1).convert("RGB"))
    # one palette for all frames (from the last, which holds every colour): unchanged pixels
    # keep their index, so the GIF stores only what moved
    palette = rgb[-1].quantize(colors=32, method=Image.Quantize.MEDIANCUT)
    return [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in rgb]


def _write_mp4(out: Path, images, fps: int) -> None:
    """Pipe the frames to ffmpeg (H.264, yuv420p; even frame size)."""
    w, h = images[0].size
    cmd = ["ffmpeg", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24",
           "-s", f"{w}x{h}", "-r", str(fps), "-i", "-", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2",
           "-pix_fmt", "yuv420p", "-vcodec", "libx264", str(out)]
    data = b"".join(im.convert("RGB").tobytes() for im in images)
    done = subprocess.run(cmd, input=data, capture_output=True, check=False)
    if done.returncode != 0:
        raise AnimationError(f"ffmpeg failed: {done.stderr.decode(errors='replace').strip()[-300:]}")
