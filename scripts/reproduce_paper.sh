#!/usr/bin/env bash
# Reproduce every figure of the seed paper (docs/paper.md).
#
#   scripts/reproduce_paper.sh            # default resolution, configs/paper/*.yaml   (< 30 min, 2 cores)
#   scripts/reproduce_paper.sh --quick    # small variants, configs/paper/quick/*.yaml (< 5 min)
#   options: --jobs N (default 2), --out DIR (HDF5 files; default out/paper or out/paper-quick),
#            --figs DIR (PNG/CSV; default docs/paper or docs/paper/quick), --plots-only,
#            --per-process (one `rodsweep run` process per study, as before: for comparison)
#
# Runs one study at a time (each with --jobs workers), writes one HDF5 file per study file,
# then draws the figures from those files alone (rodsweep.plots.paper.paper_figures) and writes the
# numbers of the report (scripts/paper_report.py). Prints the run time of each study and the total.
# All studies run in one Python process (rodsweep.sweep.run_study): rodsweep is imported, the
# kernels are warmed and the loky workers are started once, not once per study; the workers
# keep their loaded kernels and their cache of base states and branches from study to study.
# The figures and the report are written by two processes at once.
set -uo pipefail
cd "$(dirname "$0")/.."

QUICK=0; JOBS=2; OUT=""; FIGS=""; PLOTS_ONLY=0; PER_PROCESS=0
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) QUICK=1 ;;
    --jobs|-j) JOBS="$2"; shift ;;
    --out) OUT="$2"; shift ;;
    --figs) FIGS="$2"; shift ;;
    --plots-only) PLOTS_ONLY=1 ;;
    --per-process) PER_PROCESS=1 ;;
    -h|--help) sed -n 2,17p "$0"; exit 0 ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
if [ "$QUICK" = 1 ]; then
  CFG=configs/paper/quick; OUT=${OUT:-out/paper-quick}; FIGS=${FIGS:-docs/paper/quick}
else
  CFG=configs/paper; OUT=${OUT:-out/paper}; FIGS=${FIGS:-docs/paper}
fi
mkdir -p "$OUT" "$FIGS"

# order: cheap figures first, then the critical-force studies, then the frequency sweeps
STUDIES="fig1 fig2 fig3 fig3-reverse-sim fig4 fig5b fig5a fig5a-cantilever fig5a-drag fig5a-reverse
         fig5a-hysteresis fig5a-n25 fig5a-n100 fig6 fig6-high fig6-cantilever fig6-dtcheck fig6-onset
         fig6-n100 fig6-n200"
T0=$(date +%s)
status=0
if [ "$PLOTS_ONLY" = 0 ] && [ "$PER_PROCESS" = 1 ]; then
  for name in $STUDIES; do
    cfg="$CFG/$name.yaml"
    [ -f "$cfg" ] || continue
    t1=$(date +%s)
    rodsweep run "$cfg" -o "$OUT/$name.h5" -j "$JOBS" --quiet
    rc=$?
    # 3 = some points failed (recorded in the table): keep going; anything else is fatal
    if [ "$rc" != 0 ] && [ "$rc" != 3 ]; then echo "$cfg: rodsweep exited with $rc" >&2; exit "$rc"; fi
    [ "$rc" = 3 ] && status=3
    printf '%-20s %5d s\n' "$name" $(( $(date +%s) - t1 ))
  done
elif [ "$PLOTS_ONLY" = 0 ]; then
  # shellcheck disable=SC2086
  python - "$CFG" "$OUT" "$JOBS" $STUDIES <<'PY'
import sys, time
from pathlib import Path
from rodsweep.config import ConfigError, load_study
from rodsweep.store import StoreError
from rodsweep.sweep import SweepError, run_study
cfg, out, jobs, names = Path(sys.argv[1]), Path(sys.argv[2]), int(sys.argv[3]), sys.argv[4:]
status = 0
for name in names:
    path = cfg / f"{name}.yaml"
    if not path.is_file():
        continue
    t1 = time.perf_counter()
    try:
        # fresh results (force: replace the file, under the writer lock, so that a second run
        # of this script on the same folder stops with "a running sweep is writing this file"
        # instead of deleting a file the first one is writing); auto: a study too small to pay
        # for the workers' first tasks runs in this process
        summary = run_study(load_study(path), out=out / f"{name}.h5", jobs=jobs, quiet=True,
                            backend="auto", force=True,
                            argv=["scripts/reproduce_paper.sh", str(path)])
    except (ConfigError, SweepError, StoreError) as exc:
        print(f"{path}: {exc}", file=sys.stderr)
        sys.exit(2)
    # 3 = some points failed (recorded in the table): keep going; anything else is fatal
    if summary.exit_code not in (0, 3):
        print(f"{path}: the sweep ended with exit code {summary.exit_code}", file=sys.stderr)
        sys.exit(summary.exit_code)
    status = max(status, summary.exit_code)
    print(f"{name:<20} {time.perf_counter() - t1:5.0f} s", flush=True)
sys.exit(status)
PY
  rc=$?
  if [ "$rc" != 0 ] && [ "$rc" != 3 ]; then exit "$rc"; fi
  [ "$rc" = 3 ] && status=3
fi
t1=$(date +%s)
python - "$OUT" "$FIGS" <<'PY' &
import sys
from rodsweep.plots.paper import paper_figures
for p in paper_figures(sys.argv[1], sys.argv[2]):
    print("wrote", p)
PY
figs_pid=$!
python scripts/paper_report.py "$OUT" --csv "$FIGS" --md "$FIGS/report.md" > /dev/null
report_rc=$?
wait "$figs_pid" || { echo "paper figures failed" >&2; exit 1; }
[ "$report_rc" = 0 ] || { echo "scripts/paper_report.py failed" >&2; exit 1; }
echo "wrote $FIGS/report.md and CSV tables"
printf '%-20s %5d s\n' "figures+report" $(( $(date +%s) - t1 ))
TOTAL=$(( $(date +%s) - T0 ))
printf 'total run time: %d s (%d min %02d s)%s\n' "$TOTAL" $((TOTAL / 60)) $((TOTAL % 60)) "$([ "$QUICK" = 1 ] && echo ' [--quick]')"
exit "$status"
