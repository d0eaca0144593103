#!/bin/sh
# The joint-strength scan of session 46: UCS and point load along the laminae, seeds 1 and 2,
# at 0.495 mm, the shipped calibrated model (k = 1: the shipped pipeline.toml) and its joints'
# tensile strength and cohesion times k = 3, 10, 30 (pipeline-jK.toml, calibrated-jK.toml;
# paths absolute into /work/main). Writes OUT/{ucs,pl}-jK-SEED/; then `python3 scan.py OUT`.
# About 25 minutes on one core. Usage: run.sh BINARY OUT
set -eu
bin=$1; out=$2; here=$(cd "$(dirname "$0")" && pwd)
cd /work/main
for k in 1 3 10 30; do
  if [ "$k" = 1 ]; then cfg=pipeline.toml; else cfg=$here/pipeline-j$k.toml; fi
  for s in 1 2; do
    "$bin" simulate ucs --orientation parallel --seed $s --config "$cfg" --calibrated --vtk --out "$out/ucs-j$k-$s"
    "$bin" simulate pl --orientation parallel --seed $s --config "$cfg" --calibrated --vtk --out "$out/pl-j$k-$s"
  done
done
