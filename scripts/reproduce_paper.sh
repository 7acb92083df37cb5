#!/usr/bin/env bash
# Reproduce every figure of the seed paper (docs/paper.md).
#
#   scripts/reproduce_paper.sh            # default resolution, configs/paper/*.yaml   (< 30 min, 2 cores)
#   scripts/reproduce_paper.sh --quick    # small variants, configs/paper/quick/*.yaml (< 5 min)
#   options: --jobs N (default 2), --out DIR (HDF5 files; default out/paper or out/paper-quick),
#            --figs DIR (PNG/CSV; default docs/paper or docs/paper/quick), --plots-only
#
# Runs one study at a time (each with --jobs workers), writes one HDF5 file per study file,
# then draws the figures from those files alone (rodsweep.paper_figures.paper_figures) and writes the
# numbers of the report (scripts/paper_report.py). Prints the run time of each study and the total.
set -uo pipefail
cd "$(dirname "$0")/.."

QUICK=0; JOBS=2; OUT=""; FIGS=""; PLOTS_ONLY=0
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) QUICK=1 ;;
    --jobs|-j) JOBS="$2"; shift ;;
    --out) OUT="$2"; shift ;;
    --figs) FIGS="$2"; shift ;;
    --plots-only) PLOTS_ONLY=1 ;;
    -h|--help) sed -n 2,12p "$0"; exit 0 ;;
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
if [ "$PLOTS_ONLY" = 0 ]; then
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
fi
t1=$(date +%s)
python - "$OUT" "$FIGS" <<'PY'
import sys
from rodsweep.paper_figures import paper_figures
for p in paper_figures(sys.argv[1], sys.argv[2]):
    print("wrote", p)
PY
python scripts/paper_report.py "$OUT" --csv "$FIGS" --md "$FIGS/report.md" > /dev/null
echo "wrote $FIGS/report.md and CSV tables"
printf '%-20s %5d s\n' "figures+report" $(( $(date +%s) - t1 ))
TOTAL=$(( $(date +%s) - T0 ))
printf 'total run time: %d s (%d min %02d s)%s\n' "$TOTAL" $((TOTAL / 60)) $((TOTAL % 60)) "$([ "$QUICK" = 1 ] && echo ' [--quick]')"
exit "$status"
