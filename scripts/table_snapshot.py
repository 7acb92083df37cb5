"""Before/after check of a refactoring: run study files and compare their result tables.

    python scripts/table_snapshot.py run OUTDIR CONFIG [CONFIG ...]   # one CSV per study file
    python scripts/table_snapshot.py compare DIR_A DIR_B              # exit 1 on any difference

``run`` calls ``python -m rodsweep run CONFIG`` for each file (with the interpreter and
``PYTHONPATH`` of the caller, so a second checkout can be measured with the same environment)
and writes the table as CSV without the columns that measure time (``wall_s``). ``compare``
reports every cell that differs (strings exactly, numbers to ``--rtol``, default 0: identical).
"""

from __future__ import annotations

import argparse
import csv
import io
import math
import subprocess
import sys
import tempfile
from pathlib import Path

TIMING = {"wall_s"}


def run(outdir: Path, configs: list[Path], jobs: int) -> int:
    outdir.mkdir(parents=True, exist_ok=True)
    status = 0
    with tempfile.TemporaryDirectory() as tmp:
        for cfg in configs:
            h5 = Path(tmp) / (cfg.stem + ".h5")
            rc = subprocess.run([sys.executable, "-m", "rodsweep", "run", str(cfg), "-o", str(h5),
                                 "-j", str(jobs), "--quiet"]).returncode
            if rc not in (0, 3):
                print(f"{cfg}: exit {rc}", file=sys.stderr)
                status = 1
                continue
            out = subprocess.run([sys.executable, "-m", "rodsweep", "export", str(h5)],
                                 capture_output=True, text=True, check=True).stdout
            rows = list(csv.reader(io.StringIO(out)))
            keep = [i for i, name in enumerate(rows[0]) if name not in TIMING]
            with open(outdir / (cfg.stem + ".csv"), "w", newline="") as fh:
                csv.writer(fh, lineterminator="\n").writerows([[r[i] for i in keep] for r in rows])
            print(f"{cfg}: {len(rows) - 1} rows")
    return status


def _same(a: str, b: str, rtol: float) -> bool:
    if a == b:
        return True
    try:
        x, y = float(a), float(b)
    except ValueError:
        return False
    if math.isnan(x) and math.isnan(y):
        return True
    return abs(x - y) <= rtol * max(abs(x), abs(y))


def compare(a: Path, b: Path, rtol: float) -> int:
    bad = 0
    names = sorted({p.name for p in a.glob("*.csv")} | {p.name for p in b.glob("*.csv")})
    for name in names:
        pa, pb = a / name, b / name
        if not (pa.exists() and pb.exists()):
            print(f"{name}: missing in {'B' if pa.exists() else 'A'}")
            bad += 1
            continue
        ra, rb = (list(csv.reader(open(p))) for p in (pa, pb))
        ha, hb = ra[0], rb[0]
        common = [c for c in ha if c in hb]
        if set(ha) != set(hb):
            print(f"{name}: columns only in A {sorted(set(ha) - set(hb))}, only in B "
                  f"{sorted(set(hb) - set(ha))} (compared on the {len(common)} common ones)")
        if len(ra) != len(rb):
            print(f"{name}: {len(ra) - 1} rows in A, {len(rb) - 1} in B")
            bad += 1
            continue
        diffs = 0
        for k, (x, y) in enumerate(zip(ra[1:], rb[1:])):
            for c in common:
                va, vb = x[ha.index(c)], y[hb.index(c)]
                if not _same(va, vb, rtol):
                    diffs += 1
                    if diffs <= 10:
                        print(f"{name}: row {k} {c}: {va[:80]!r} != {vb[:80]!r}")
        print(f"{name}: {'identical' if not diffs else f'{diffs} cells differ'}")
        bad += diffs > 0
    return 1 if bad else 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("outdir", type=Path)
    r.add_argument("configs", type=Path, nargs="+")
    r.add_argument("-j", "--jobs", type=int, default=2)
    c = sub.add_parser("compare")
    c.add_argument("a", type=Path)
    c.add_argument("b", type=Path)
    c.add_argument("--rtol", type=float, default=0.0)
    args = ap.parse_args()
    if args.cmd == "run":
        return run(args.outdir, args.configs, args.jobs)
    return compare(args.a, args.b, args.rtol)


if __name__ == "__main__":
    sys.exit(main())
