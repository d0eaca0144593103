#!/bin/sh
# The joint-strength scan of session 46: UCS and point load along the laminae, seeds 1 and 2,
# at 0.495 mm, the shipped calibrated model (k = 1: the shipped pipeline.toml) and its joints'
# tensile strength and cohesion times k = 3, 10, 30. The configs of k > 1 are derived from the
# checkout's pipeline.toml and calibrated.toml into OUT (pipeline-jK.toml, calibrated-jK.toml,
# their paths absolute); writes OUT/{ucs,pl}-jK-SEED/; then `python3 scan.py OUT`.
# About 25 minutes on one core. Usage: run.sh BINARY OUT (from anywhere in the checkout)
set -eu
bin=$1; mkdir -p "$2"; out=$(cd "$2" && pwd)
root=$(cd "$(dirname "$0")/../../.." && pwd)
cd "$root"
for k in 3 10 30; do
  python3 - "$k" "$root" "$out" <<'PY'
import sys
k, root, out = int(sys.argv[1]), sys.argv[2], sys.argv[3]
tensile, cohesion = 0.2050485354094614, 0.4100970708189228  # the shipped calibrated joints'
cal = open(f'{root}/calibrated.toml').read()
old = f'tensile_mpa = {tensile!r}\ncohesion_mpa = {cohesion!r}'
assert old in cal, 'calibrated.toml is not the file the scan was run on'
open(f'{out}/calibrated-j{k}.toml', 'w').write(
    cal.replace(old, f'tensile_mpa = {tensile * k!r}\ncohesion_mpa = {cohesion * k!r}'))
cfg = open(f'{root}/pipeline.toml').read()
for key, rel in (('data_dir', 'lab-data'), ('cache_dir', 'cache')):
    cfg = cfg.replace(f'{key} = "{rel}"', f'{key} = "{root}/{rel}"')
cfg = cfg.replace('file = "calibrated.toml"', f'file = "{out}/calibrated-j{k}.toml"')
open(f'{out}/pipeline-j{k}.toml', 'w').write(cfg)
PY
done
for k in 1 3 10 30; do
  if [ "$k" = 1 ]; then cfg=pipeline.toml; else cfg=$out/pipeline-j$k.toml; fi
  for s in 1 2; do
    "$bin" simulate ucs --orientation parallel --seed $s --config "$cfg" --calibrated --vtk --out "$out/ucs-j$k-$s"
    "$bin" simulate pl --orientation parallel --seed $s --config "$cfg" --calibrated --vtk --out "$out/pl-j$k-$s"
  done
done
