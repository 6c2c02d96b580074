#!/usr/bin/env bash
# An ensemble on a Slurm cluster: one replica per array task, then `fdem ensemble` in a job that
# waits for the whole array (see docs/replicas.md). Submit it from a login node:
#
#   examples/slurm_replicas.sh CASE.toml OUT_DIR [N_REPLICAS] [BASE_SEED]
#
# Task i runs seed BASE_SEED+i into OUT_DIR/seed_NNNN/ (the seed zero-padded to 4 digits, as
# `fdem run --replicas` names its folders), so `fdem run CASE --replicas N --output OUT_DIR
# --resume` on a workstation would keep every finished one. A task that fails leaves its folder
# without a finished summary.json; the ensemble skips it (and lists it under "skipped"), and
# resubmitting only that task (sbatch --array=I ...) fills it in.
# Adjust the #SBATCH resources to your cluster (fdem's results do not depend on the thread count).
set -euo pipefail
case_file=$(realpath "${1:?usage: slurm_replicas.sh CASE.toml OUT_DIR [N_REPLICAS] [BASE_SEED]}")
out=$(realpath -m "${2:?usage: slurm_replicas.sh CASE.toml OUT_DIR [N_REPLICAS] [BASE_SEED]}")
n=${3:-5}
base=${4:-1}
fdem=${FDEM:-fdem}
mkdir -p "$out/slurm"

array=$(sbatch --parsable --job-name=fdem-replica --array="0-$((n - 1))" \
  --cpus-per-task=4 --time=04:00:00 --output="$out/slurm/replica_%a.log" \
  --export=ALL,CASE="$case_file",OUT="$out",BASE="$base",FDEM="$fdem" <<'TASK'
#!/usr/bin/env bash
set -euo pipefail
seed=$((BASE + SLURM_ARRAY_TASK_ID))
"$FDEM" run "$CASE" --set "run.seed=$seed" --output "$OUT/$(printf 'seed_%04d' "$seed")" \
  --threads "${SLURM_CPUS_PER_TASK:-1}" --quiet
TASK
)
echo "submitted replicas: job $array (seeds $base … $((base + n - 1)))"

# afterany: collect whatever finished, even when some tasks failed
collect=$(sbatch --parsable --job-name=fdem-ensemble --dependency="afterany:$array" \
  --cpus-per-task=1 --time=00:10:00 --output="$out/slurm/ensemble.log" \
  --export=ALL,OUT="$out",FDEM="$fdem" <<'COLLECT'
#!/usr/bin/env bash
"$FDEM" ensemble "$OUT"
COLLECT
)
echo "submitted ensemble: job $collect (writes $out/ensemble.json and ensemble.csv)"
