#!/usr/bin/env python
"""PyElastica reference run for rodsweep: cantilever under a distributed follower force.

Scene (SI, the paper's Table 1; see /work/shared/physics.md and docs/pyelastica.md):
  L = 8 m, d = 0.0096 m, m = 0.2019 kg/m, E = 68.95e9 Pa, G = 27.58e9 Pa,
  tabulated I = 4.24e-10 m^4 (EI = 29.2348 N m^2), I3 = 8.48e-10 m^4 (GJ = 23.388 N m^2).
  Clamped at s = 0 (along +x), free at s = L, motion in the x-y plane, gravity off.
  Loads: follower force per length -F t (towards the clamp), Stokes-like linear drag
  -(c_n v_n + c_t v_t) with c_n = 0.48, c_t = 0.1508 N s/m^2, and a transverse dead-load
  pulse eps (EI/L^3) (s/L) sin(pi t / 0.5) along +y for 0 <= t < 0.5 s.

Run with the PyElastica virtual environment (never a rodsweep dependency):
  /work/venv-elastica/bin/python scripts/pyelastica/cantilever_follower.py \
      --F 5 --t-end 30 --dt 1.5e-6 --n 50 --out scripts/pyelastica/results_F5.json
  /work/venv-elastica/bin/python scripts/pyelastica/cantilever_follower.py \
      --stability-probe --n 50 --out scripts/pyelastica/stability_probe.json
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time as _time

# One core each for numba / BLAS: the machine is shared.
for _var in ("OMP_NUM_THREADS", "NUMBA_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
from numba import njit  # noqa: E402

import elastica as ea  # noqa: E402

try:
    from importlib.metadata import version as _pkg_version

    PYELASTICA_VERSION = _pkg_version("pyelastica")
except Exception:  # pragma: no cover
    PYELASTICA_VERSION = "unknown"

# ---------------------------------------------------------------------------
# Table 1 parameters
# ---------------------------------------------------------------------------
L = 8.0
D = 0.0096
M_PER_LEN = 0.2019
E_MOD = 68.95e9
G_MOD = 27.58e9
I_TAB = 4.24e-10
I3_TAB = 8.48e-10
EI = E_MOD * I_TAB  # 29.2348 N m^2
GJ = G_MOD * I3_TAB  # 23.388 N m^2
AREA = math.pi * D * D / 4.0
RHO = M_PER_LEN / AREA  # rod density, kg/m^3
RHO_F = 1000.0
CN, CT = 0.1, 0.01
C_N = RHO_F * D * CN / 2.0  # 0.48 N s/m^2
C_T = RHO_F * D * math.pi * CT / 2.0  # 0.1508 N s/m^2
EI_L3 = EI / L**3  # 0.05710 N/m
PULSE_T = 0.5


# ---------------------------------------------------------------------------
# Custom forcing classes (own code; numba kernels keep the per-step cost low)
# ---------------------------------------------------------------------------
@njit(cache=True)
def _follower_kernel(external_forces, tangents, rest_lengths, F):
    # element force -F * t_e * l_e (reference length), half to each of its two nodes
    n_el = tangents.shape[1]
    for e in range(n_el):
        w = 0.5 * F * rest_lengths[e]
        for k in range(3):
            f = w * tangents[k, e]
            external_forces[k, e] -= f
            external_forces[k, e + 1] -= f


class FollowerForce(ea.NoForces):
    """Uniform distributed follower force of magnitude F per unit length, directed along
    -t (t = unit tangent from the clamp towards the free end), i.e. compressive."""

    def __init__(self, F: float):
        super().__init__()
        self.F = float(F)

    def apply_forces(self, system, time=np.float64(0.0)):
        # system.tangents is current: the stepper calls compute_internal_forces_and_torques
        # (which updates lengths/tangents from positions) right before synchronize().
        _follower_kernel(system.external_forces, system.tangents, system.rest_lengths, self.F)


@njit(cache=True)
def _drag_kernel(external_forces, velocities, tangents, rest_lengths, c_n, c_t):
    n_el = tangents.shape[1]
    n_nodes = n_el + 1
    for i in range(n_nodes):
        # node tangent: normalised mean of the adjacent element tangents
        if i == 0:
            tx, ty, tz = tangents[0, 0], tangents[1, 0], tangents[2, 0]
            ds = 0.5 * rest_lengths[0]
        elif i == n_nodes - 1:
            tx, ty, tz = tangents[0, n_el - 1], tangents[1, n_el - 1], tangents[2, n_el - 1]
            ds = 0.5 * rest_lengths[n_el - 1]
        else:
            tx = tangents[0, i - 1] + tangents[0, i]
            ty = tangents[1, i - 1] + tangents[1, i]
            tz = tangents[2, i - 1] + tangents[2, i]
            ds = 0.5 * (rest_lengths[i - 1] + rest_lengths[i])
        nrm = math.sqrt(tx * tx + ty * ty + tz * tz)
        tx /= nrm
        ty /= nrm
        tz /= nrm
        vx, vy, vz = velocities[0, i], velocities[1, i], velocities[2, i]
        vt = vx * tx + vy * ty + vz * tz
        vtx, vty, vtz = vt * tx, vt * ty, vt * tz
        vnx, vny, vnz = vx - vtx, vy - vty, vz - vtz
        external_forces[0, i] -= ds * (c_n * vnx + c_t * vtx)
        external_forces[1, i] -= ds * (c_n * vny + c_t * vty)
        external_forces[2, i] -= ds * (c_n * vnz + c_t * vtz)


class LinearDrag(ea.NoForces):
    """Stokes-like linear drag per unit length f = -(c_n v_n + c_t v_t), v_n / v_t the parts
    of the node velocity normal / tangential to the local (node) tangent, lumped over the
    node's Voronoi length (half an element at the two ends)."""

    def __init__(self, c_n: float, c_t: float):
        super().__init__()
        self.c_n = float(c_n)
        self.c_t = float(c_t)

    def apply_forces(self, system, time=np.float64(0.0)):
        _drag_kernel(
            system.external_forces,
            system.velocity_collection,
            system.tangents,
            system.rest_lengths,
            self.c_n,
            self.c_t,
        )


@njit(cache=True)
def _pulse_kernel(external_forces, rest_lengths, amp):
    # dead load q(s) = amp * s / L along +y; element value at its midpoint times its length,
    # half to each node
    n_el = rest_lengths.shape[0]
    s = 0.0
    total = 0.0
    for e in range(n_el):
        total += rest_lengths[e]
    for e in range(n_el):
        smid = s + 0.5 * rest_lengths[e]
        f = 0.5 * amp * (smid / total) * rest_lengths[e]
        external_forces[1, e] += f
        external_forces[1, e + 1] += f
        s += rest_lengths[e]


class TransversePulse(ea.NoForces):
    """Dead load per length eps*(EI/L^3)*(s/L)*sin(pi t/T) along +y for 0 <= t < T."""

    def __init__(self, eps: float, T: float = PULSE_T):
        super().__init__()
        self.eps = float(eps)
        self.T = float(T)

    def apply_forces(self, system, time=np.float64(0.0)):
        t = float(time)
        if 0.0 <= t < self.T and self.eps != 0.0:
            amp = self.eps * EI_L3 * math.sin(math.pi * t / self.T)
            _pulse_kernel(system.external_forces, system.rest_lengths, amp)


class TipRecorder(ea.CallBackBaseClass):
    def __init__(self, every: int, store: dict):
        super().__init__()
        self.every = int(every)
        self.store = store

    def make_callback(self, system, time, current_step):
        if current_step % self.every:
            return
        self.store["t"].append(float(time))
        self.store["x_tip"].append(float(system.position_collection[0, -1]))
        self.store["y_tip"].append(float(system.position_collection[1, -1]))
        self.store["max_strain"].append(float(np.max(np.abs(system.sigma))))


class Simulator(ea.BaseSystemCollection, ea.Constraints, ea.Forcing, ea.CallBacks):
    pass


# ---------------------------------------------------------------------------
# Scene
# ---------------------------------------------------------------------------
def make_rod(n: int) -> ea.CosseratRod:
    rod = ea.CosseratRod.straight_rod(
        n_elements=n,
        start=np.zeros(3),
        direction=np.array([1.0, 0.0, 0.0]),
        normal=np.array([0.0, 0.0, 1.0]),  # d1 = e_z: bending in the x-y plane is about d1
        base_length=L,
        base_radius=D / 2.0,
        density=RHO,
        youngs_modulus=E_MOD,
        shear_modulus=G_MOD,
    )
    # PyElastica derives I = pi r^4/4 = 4.17e-10 from the radius; impose the tabulated
    # values: EI = 29.2348 on both bending axes, GJ = 23.388 for twist.
    rod.bend_matrix[0, 0, :] = EI
    rod.bend_matrix[1, 1, :] = EI
    rod.bend_matrix[2, 2, :] = GJ
    # Rotary inertia consistent with the tabulated I (rho*I*l per element; tiny anyway).
    rl = rod.rest_lengths
    J = np.array([I_TAB, I_TAB, I3_TAB])
    for e in range(n):
        rod.mass_second_moment_of_inertia[..., e] = np.diag(RHO * J * rl[e])
        rod.inv_mass_second_moment_of_inertia[..., e] = np.diag(1.0 / (RHO * J * rl[e]))
    # Shear/stretch matrix is left at PyElastica's values from the physical moduli:
    # EA = 4.99e6 N (stretch), (27/28) G A = 1.93e6 N (shear). With loads of O(40 N) the
    # strains are O(1e-5), i.e. effectively inextensible/unshearable; a stiffer matrix would
    # only lower the stable dt further (the limit is the shear/rotary-inertia mode).
    return rod


def build(F: float, n: int, eps: float, record_every: int):
    sim = Simulator()
    rod = make_rod(n)
    sim.append(rod)
    sim.constrain(rod).using(
        ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,)
    )
    if F != 0.0:
        sim.add_forcing_to(rod).using(FollowerForce, F=F)
    sim.add_forcing_to(rod).using(LinearDrag, c_n=C_N, c_t=C_T)
    if eps != 0.0:
        sim.add_forcing_to(rod).using(TransversePulse, eps=eps)
    store = {"t": [], "x_tip": [], "y_tip": [], "max_strain": []}
    sim.collect_diagnostics(rod).using(TipRecorder, every=record_every, store=store)
    sim.finalize()
    return sim, rod, store


def run(F, n, dt, t_end, eps=1e-3, record_dt=0.01, max_wall=None, blowup_strain=1e-2, quiet=False):
    record_every = max(1, int(round(record_dt / dt)))
    sim, rod, store = build(F, n, eps, record_every)
    stepper = ea.PositionVerlet()
    n_steps = int(round(t_end / dt))
    # record the initial state
    store["t"].append(0.0)
    store["x_tip"].append(float(rod.position_collection[0, -1]))
    store["y_tip"].append(float(rod.position_collection[1, -1]))
    store["max_strain"].append(0.0)
    # warm up numba (JIT compile) outside the timed loop: one step on a throw-away copy
    sim_w, _, _ = build(F, n, eps, record_every)
    stepper_w = ea.PositionVerlet()
    tw = np.float64(0.0)
    for _ in range(3):
        tw = stepper_w.step(sim_w, tw, np.float64(dt))
    del sim_w

    t = np.float64(0.0)
    dtn = np.float64(dt)
    status = "ok"
    wall0 = _time.perf_counter()
    cpu0 = _time.process_time()
    check = record_every
    last_print = wall0
    k = 0
    for k in range(1, n_steps + 1):
        t = stepper.step(sim, t, dtn)
        if k % check == 0:
            yt = store["y_tip"][-1]
            ms = store["max_strain"][-1]
            if not (math.isfinite(yt) and math.isfinite(ms)) or ms > blowup_strain or abs(yt) > L:
                status = "blow-up"
                break
            now = _time.perf_counter()
            if max_wall is not None and now - wall0 > max_wall:
                status = "stopped-wall-limit"
                break
            if not quiet and now - last_print > 30.0:
                last_print = now
                print(
                    f"  t={float(t):8.3f} s  y_tip={yt: .4e}  max_strain={ms:.2e}  "
                    f"wall={now - wall0:7.1f} s",
                    flush=True,
                )
    wall = _time.perf_counter() - wall0
    cpu = _time.process_time() - cpu0
    t_reached = k * dt
    return dict(store=store, wall_s=wall, cpu_s=cpu, t_reached=t_reached, steps=k, status=status, rod=rod)


# ---------------------------------------------------------------------------
# Analysis of the tip trace
# ---------------------------------------------------------------------------
def _peaks_abs(t, y):
    """Local maxima of |y| (one per half cycle), refined by a parabola through 3 samples."""
    a = np.abs(y)
    tp, ap = [], []
    for i in range(1, len(a) - 1):
        if a[i] >= a[i - 1] and a[i] > a[i + 1]:
            y0, y1, y2 = a[i - 1], a[i], a[i + 1]
            den = y0 - 2 * y1 + y2
            off = 0.5 * (y0 - y2) / den if den != 0 else 0.0
            h = t[i + 1] - t[i]
            tp.append(t[i] + off * h)
            ap.append(y1 - 0.25 * (y0 - y2) * off)
    return np.array(tp), np.array(ap)


def _zero_crossings(t, y):
    s = np.sign(y)
    idx = np.where(s[:-1] * s[1:] < 0)[0]
    return np.array([t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i]) for i in idx])


def _linfit(x, z):
    A = np.vstack([x, np.ones_like(x)]).T
    coef, res, *_ = np.linalg.lstsq(A, z, rcond=None)
    if len(x) > 2:
        r = z - A @ coef
        s2 = float(r @ r) / (len(x) - 2)
        cov = s2 * np.linalg.inv(A.T @ A)
        se = float(math.sqrt(cov[0, 0]))
    else:
        se = float("nan")
    return float(coef[0]), float(coef[1]), se


def analyse(t, y, t_start, amp_max=1e-2 * L):
    """Growth rate sigma from log(peak |y_tip|) vs time (peaks after t_start with
    |y| < amp_max), and angular frequency omega from the mean zero-crossing spacing.
    If the signal does not oscillate (too few zero crossings), sigma comes from a linear
    fit of log|y| over the window and omega is reported as 0 (non-oscillatory)."""
    t = np.asarray(t)
    y = np.asarray(y)
    out = {"fit_t_start": t_start, "fit_amp_max": amp_max}
    sel = t >= t_start
    # linear regime window: up to the first sample whose |y| exceeds amp_max
    big = np.where(sel & (np.abs(y) >= amp_max))[0]
    t_stop = t[big[0]] if len(big) else t[-1]
    win = sel & (t <= t_stop)
    out["fit_t_stop"] = float(t_stop)
    tw, yw = t[win], y[win]
    zc = _zero_crossings(tw, yw)
    out["n_zero_crossings"] = int(len(zc))
    if len(zc) >= 3:
        half = np.diff(zc)
        out["omega"] = float(math.pi / np.mean(half))
        out["omega_from_zero_crossings_std"] = float(math.pi * np.std(half) / np.mean(half) ** 2)
        tp, ap = _peaks_abs(tw, yw)
        keep = ap > 0
        tp, ap = tp[keep], ap[keep]
        out["peaks_t"] = tp.tolist()
        out["peaks_abs_y"] = ap.tolist()
        if len(tp) >= 2:
            sig, _, se = _linfit(tp, np.log(ap))
            out["sigma"], out["sigma_stderr"] = sig, se
            out["method"] = "log(peak |y_tip|) per half cycle vs t; omega = pi / mean zero-crossing spacing"
        else:
            out["sigma"], out["sigma_stderr"] = float("nan"), float("nan")
            out["method"] = "too few peaks"
    else:
        # non-oscillatory (e.g. over-damped first mode): exponential fit of |y| itself
        ok = np.abs(yw) > 0
        sig, _, se = _linfit(tw[ok], np.log(np.abs(yw[ok])))
        out["sigma"], out["sigma_stderr"] = sig, se
        out["omega"] = 0.0
        out["method"] = "non-oscillatory: linear fit of log|y_tip| vs t; omega = 0"
    # cross-check: least-squares fit y = A exp(sigma t) cos(omega t + phi) on the window
    try:
        from scipy.optimize import curve_fit

        if out.get("omega", 0.0) > 0 and np.isfinite(out.get("sigma", np.nan)):
            def model(tt, A, s, w, ph):
                return A * np.exp(s * (tt - tw[0])) * np.cos(w * (tt - tw[0]) + ph)

            A0 = float(np.max(np.abs(yw[: max(5, len(yw) // 10)])))
            best = None
            for ph0 in (0.0, 1.57, 3.14, -1.57):
                try:
                    p, cov = curve_fit(model, tw, yw, p0=[A0, out["sigma"], out["omega"], ph0], maxfev=20000)
                    r = float(np.sum((model(tw, *p) - yw) ** 2))
                    if best is None or r < best[0]:
                        best = (r, p, cov)
                except Exception:
                    pass
            if best is not None:
                _, p, cov = best
                out["curve_fit_sigma"] = float(p[1])
                out["curve_fit_sigma_stderr"] = float(math.sqrt(abs(cov[1, 1])))
                out["curve_fit_omega"] = float(abs(p[2]))
                out["curve_fit_omega_stderr"] = float(math.sqrt(abs(cov[2, 2])))
                out["curve_fit_rel_rms_residual"] = float(
                    math.sqrt(best[0] / len(tw)) / max(1e-300, float(np.sqrt(np.mean(yw**2))))
                )
    except ImportError:
        pass
    return out


def late_time(t, y, t_lin_stop, amp_min=1e-2 * L):
    """Nonlinear (saturated) regime, if reached: samples after the linear window whose
    envelope is large; frequency from zero crossings over the last half of that stretch and
    the peak |y_tip| there. Empty if the amplitude never left the linear regime."""
    t = np.asarray(t)
    y = np.asarray(y)
    if not np.any(np.abs(y) >= amp_min):
        return {}
    t0 = t_lin_stop + 0.5 * (t[-1] - t_lin_stop)
    sel = t >= t0
    zc = _zero_crossings(t[sel], y[sel])
    out = {"late_window": [float(t0), float(t[-1])], "late_max_abs_y_tip": float(np.max(np.abs(y[sel])))}
    if len(zc) >= 3:
        out["late_omega"] = float(math.pi / np.mean(np.diff(zc)))
        out["late_n_zero_crossings"] = int(len(zc))
    return out


# ---------------------------------------------------------------------------
# Modes
# ---------------------------------------------------------------------------
def stability_probe(args):
    dts = [float(x) for x in args.probe_dts.split(",")]
    rows = []
    for dt in dts:
        r = run(args.F, args.n, dt, args.probe_t, eps=args.eps, record_dt=1e-3, quiet=True)
        st = r["store"]
        row = {
            "dt": dt,
            "t_sim": args.probe_t,
            "t_reached": r["t_reached"],
            "steps": r["steps"],
            "status": r["status"],
            "stable": r["status"] == "ok",
            "wall_s": r["wall_s"],
            "cpu_s": r["cpu_s"],
            "steps_per_wall_s": r["steps"] / r["wall_s"] if r["wall_s"] > 0 else None,
            "max_strain": float(np.nanmax(st["max_strain"])) if st["max_strain"] else None,
            "final_y_tip": st["y_tip"][-1],
        }
        rows.append(row)
        print(json.dumps(row), flush=True)
    stable = [r["dt"] for r in rows if r["stable"]]
    res = {
        "mode": "stability-probe",
        "pyelastica_version": PYELASTICA_VERSION,
        "F": args.F,
        "n": args.n,
        "eps": args.eps,
        "blowup_criterion": "non-finite state, |sigma| strain > 1e-2 or |y_tip| > L (checked every 1e-3 s)",
        "largest_stable_dt": max(stable) if stable else None,
        "rows": rows,
    }
    if args.out:
        with open(args.out, "w") as fh:
            json.dump(res, fh, indent=1)
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--F", type=float, default=5.0, help="follower force per length, N/m")
    ap.add_argument("--n", type=int, default=50, help="number of elements")
    ap.add_argument("--dt", type=float, default=1.5e-6, help="time step, s")
    ap.add_argument("--t-end", type=float, default=30.0, help="simulated time, s")
    ap.add_argument("--eps", type=float, default=1e-3, help="pulse amplitude (units of EI/L^3)")
    ap.add_argument("--record-dt", type=float, default=0.01, help="tip sampling interval, s")
    ap.add_argument("--fit-start", type=float, default=None,
                    help="start of the fit window, s (default: 0.5 s pulse + 2.5 s settling)")
    ap.add_argument("--max-wall", type=float, default=None,
                    help="stop (and still write results) after this many wall seconds")
    ap.add_argument("--out", type=str, default=None, help="JSON output path")
    ap.add_argument("--stability-probe", action="store_true", help="run the dt stability probe")
    ap.add_argument("--probe-dts", type=str, default="1e-5,5e-6,2e-6,1.6e-6,1.5e-6,1.25e-6,1e-6")
    ap.add_argument("--probe-t", type=float, default=0.1, help="simulated time per probe run, s")
    ap.add_argument("--reanalyse", type=str, default=None, metavar="JSON",
                    help="recompute the fit of a saved result (in place) without re-running")
    args = ap.parse_args(argv)

    if args.reanalyse:
        with open(args.reanalyse) as fh:
            res = json.load(fh)
        t = np.array(res["trace"]["t"])
        y = np.array(res["trace"]["y_tip"])
        fit_start = args.fit_start if args.fit_start is not None else PULSE_T + 2.5
        ana = analyse(t, y, fit_start)
        ana.update(late_time(t, y, ana["fit_t_stop"]))
        res["analysis"] = ana
        res["sigma"], res["sigma_stderr"], res["omega"] = ana["sigma"], ana["sigma_stderr"], ana["omega"]
        with open(args.reanalyse, "w") as fh:
            json.dump(res, fh, indent=1)
        print(json.dumps({k: v for k, v in ana.items() if not k.startswith("peaks")}, indent=1))
        return 0

    if args.stability_probe:
        stability_probe(args)
        return 0

    print(f"PyElastica {PYELASTICA_VERSION}: F={args.F} n={args.n} dt={args.dt} t_end={args.t_end}", flush=True)
    r = run(args.F, args.n, args.dt, args.t_end, eps=args.eps, record_dt=args.record_dt, max_wall=args.max_wall)
    st = r["store"]
    t = np.array(st["t"])
    y = np.array(st["y_tip"])
    t_sim = r["t_reached"]
    fit_start = args.fit_start if args.fit_start is not None else PULSE_T + 2.5
    ana = analyse(t, y, fit_start) if r["status"] == "ok" or r["status"] == "stopped-wall-limit" else {}
    if ana:
        ana.update(late_time(t, y, ana["fit_t_stop"]))
    res = {
        "F": args.F,
        "n": args.n,
        "dt": args.dt,
        "t_end": args.t_end,
        "t_simulated": t_sim,
        "status": r["status"],
        "steps": r["steps"],
        "wall_s": r["wall_s"],
        "wall_per_sim_s": r["wall_s"] / t_sim if t_sim > 0 else None,
        "cpu_s": r["cpu_s"],
        "cpu_per_sim_s": r["cpu_s"] / t_sim if t_sim > 0 else None,
        "load_average_at_end": list(os.getloadavg()),
        "steps_per_wall_s": r["steps"] / r["wall_s"] if r["wall_s"] > 0 else None,
        "sigma": ana.get("sigma"),
        "sigma_stderr": ana.get("sigma_stderr"),
        "omega": ana.get("omega"),
        "max_strain": float(np.nanmax(st["max_strain"])),
        "max_strain_note": "max over samples (every record_dt) of max |sigma| (shear + stretch strain) over elements",
        "pyelastica_version": PYELASTICA_VERSION,
        "numpy_version": np.__version__,
        "analysis": ana,
        "parameters": {
            "L": L, "d": D, "m": M_PER_LEN, "rho": RHO, "E": E_MOD, "G": G_MOD,
            "EI": EI, "GJ": GJ, "c_n": C_N, "c_t": C_T, "EI_over_L3": EI_L3,
            "eps": args.eps, "pulse_T": PULSE_T, "record_dt": args.record_dt,
            "stretch_stiffness_EA": E_MOD * AREA, "shear_stiffness_kGA": 27.0 / 28.0 * G_MOD * AREA,
        },
        "trace": {"t": st["t"], "y_tip": st["y_tip"]},
    }
    print(json.dumps({k: v for k, v in res.items() if k not in ("trace", "analysis")}, indent=1))
    print("sigma (curve_fit) =", ana.get("curve_fit_sigma"), " omega (curve_fit) =", ana.get("curve_fit_omega"))
    if args.out:
        with open(args.out, "w") as fh:
            json.dump(res, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
