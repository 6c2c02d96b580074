#!/usr/bin/env bash
# Runs one case at several porosities and collects porosity -> constrained modulus into one CSV.
#
#   examples/sweep_porosity.sh CASE.toml OUT_DIR [POROSITY ...]
#
# Each run is independent (its own output folder), so on a cluster give one porosity to each task:
#   Slurm job array:  #SBATCH --array=0-4
#                     P=(0.15 0.18 0.21 0.24 0.27); fdem run case.toml --set sample.porosity=${P[$SLURM_ARRAY_TASK_ID]} \
#                         --output out/n${P[$SLURM_ARRAY_TASK_ID]} --threads $SLURM_CPUS_PER_TASK --quiet
#   GNU parallel:     parallel -j4 fdem run case.toml --set sample.porosity={} --output out/n{} --threads 1 --quiet ::: 0.15 0.18 0.21
# then run this script with no porosities to only collect: it reads every OUT_DIR/n*/summary.json.
set -euo pipefail
case_file=${1:?usage: sweep_porosity.sh CASE.toml OUT_DIR [POROSITY ...]}
out=${2:?usage: sweep_porosity.sh CASE.toml OUT_DIR [POROSITY ...]}
shift 2
fdem=${FDEM:-fdem}
command -v "$fdem" >/dev/null 2>&1 || fdem="$(dirname "$0")/../target/release/fdem"
mkdir -p "$out"
for n in "$@"; do
  echo "porosity $n" >&2
  "$fdem" run "$case_file" --set "sample.porosity=$n" --output "$out/n$n" --quiet || echo "porosity $n failed (exit $?)" >&2
done
python3 - "$out" > "$out/sweep.csv" <<'PY'
import json, pathlib, sys
out = pathlib.Path(sys.argv[1])
print("porosity_target,porosity_achieved,constrained_modulus,k0")
rows = []
for s in sorted(out.glob("n*/summary.json")):
    d = json.loads(s.read_text())
    smp = d.get("sample") or {}
    rows.append((smp.get("porosity_target"), smp.get("porosity_achieved"), d.get("constrained_modulus"), d.get("k0")))
for r in sorted(rows, key=lambda r: r[0] or 0):
    print(",".join("" if v is None else repr(v) for v in r))
PY
echo "wrote $out/sweep.csv" >&2
