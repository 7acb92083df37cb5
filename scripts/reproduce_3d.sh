#!/usr/bin/env bash
# The 3D questions of docs/3d.md: run every study file of configs/3d/ (model: auto), write one
# HDF5 file each into OUT (default out/3d) and print the run time of each. Then
# `python scripts/report_3d.py OUT` prints the tables that docs/3d.md quotes.
set -uo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-out/3d}; JOBS=${JOBS:-2}
mkdir -p "$OUT"
T0=$(date +%s)
for cfg in configs/3d/critical.yaml configs/3d/critical-hinge.yaml configs/3d/fig3-reverse.yaml \
           configs/3d/cantilever-onset.yaml configs/3d/cantilever-I1-0.8.yaml \
           configs/3d/cantilever-I1-1.25.yaml configs/3d/prestressed.yaml \
           configs/3d/prestressed-hinge.yaml; do
  name=$(basename "$cfg" .yaml)
  t1=$(date +%s)
  rodsweep run "$cfg" -o "$OUT/$name.h5" -j "$JOBS" --quiet --force
  rc=$?
  if [ "$rc" != 0 ] && [ "$rc" != 3 ]; then echo "$cfg: rodsweep exited with $rc" >&2; exit "$rc"; fi
  echo "$name: $(( $(date +%s) - t1 )) s"
done
echo "total: $(( $(date +%s) - T0 )) s"
