#!/usr/bin/env bash
# Runs one case at several porosities, each as an ensemble of replicas (seeds run.seed ...
# run.seed+R-1), and collects porosity -> constrained modulus and K0, mean +- standard error,
# into one CSV (see docs/replicas.md).
#
#   REPLICAS=5 JOBS=2 examples/sweep_porosity.sh CASE.toml OUT_DIR [POROSITY ...]
#
# REPLICAS (default 3): seeds per porosity. JOBS (default 1): replicas run at once, the threads
# split between them. Each porosity goes into OUT_DIR/nPOROSITY/seed_NNNN/, with its
# ensemble.json beside. An interrupted sweep continues where it stopped: RESUME=1.
# On a cluster, give one replica to each task instead (examples/slurm_replicas.sh), then run
# `fdem ensemble OUT_DIR/nPOROSITY` and this script with no porosities to only collect: it reads
# every OUT_DIR/n*/ensemble.json.
set -euo pipefail
case_file=${1:?usage: sweep_porosity.sh CASE.toml OUT_DIR [POROSITY ...]}
out=${2:?usage: sweep_porosity.sh CASE.toml OUT_DIR [POROSITY ...]}
shift 2
replicas=${REPLICAS:-3}
jobs=${JOBS:-1}
resume=()
[ "${RESUME:-0}" = 1 ] && resume=(--resume)
fdem=${FDEM:-fdem}
command -v "$fdem" >/dev/null 2>&1 || fdem="$(dirname "$0")/../target/release/fdem"
mkdir -p "$out"
for n in "$@"; do
  echo "porosity $n: $replicas replicas" >&2
  rc=0
  "$fdem" run "$case_file" --set "sample.porosity=$n" --output "$out/n$n" \
    --replicas "$replicas" --jobs "$jobs" --quiet "${resume[@]}" || rc=$?
  # 1: some replicas failed (named above; the ensemble holds the others); 130: Ctrl-C
  [ "$rc" = 130 ] && { echo "interrupted: rerun with RESUME=1" >&2; exit 130; }
  [ "$rc" != 0 ] && echo "porosity $n: exit $rc" >&2
done
python3 - "$out" > "$out/sweep.csv" <<'PY'
import json, pathlib, sys
out = pathlib.Path(sys.argv[1])
cols = ["porosity", "constrained_modulus", "k0"]
print("porosity_target,replicas," + ",".join(f"{c}_mean,{c}_se" for c in cols))
rows = []
for e in out.glob("n*/ensemble.json"):
    d = json.loads(e.read_text())
    target = float(e.parent.name[1:])
    st = d["statistics"]
    vals = [v for c in cols for v in (st[c]["mean"], st[c]["se"])]
    rows.append((target, d["count"], *vals))
for r in sorted(rows):
    print(",".join("" if v is None else repr(v) for v in r))
PY
echo "wrote $out/sweep.csv" >&2
