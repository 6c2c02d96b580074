#!/usr/bin/env bash
# Quasi-static check: runs a case's compress stage at the platen speeds v, v/2 and v/4 and reports
# the constrained modulus at each. The speed used by default should change the modulus by less
# than 3 % when halved.
#
#   examples/quasi_static.sh CASE.toml STAGE_NAME V [OUT_DIR]
#
# A granular packing under load is chaotic: a change of the platen speed by one part in a million
# moves the modulus of a single run by several per cent (`docs/validation/quasi_static.md`). Two kinds of
# ensemble sample that scatter:
#   REPLICAS=N  N replicas per speed of the same packing, replica k at speed x (1 + k 1e-6) (a
#               change far below any rate effect, which only samples the chaos of one packing);
#   SEEDS="S…"  one run per seed and speed (--set run.seed=S): independent packings, each run at
#               every speed, so the change when the speed is halved is also reported paired (per
#               seed), which removes the packing-to-packing scatter from the comparison.
# JOBS=J runs J of them at a time (one thread each). The script prints, per speed, the mean modulus
# with its standard deviation and standard error, and the change when the speed is halved with its
# standard error.
#
#   REPLICAS=16 JOBS=2 examples/quasi_static.sh configs/small_compression.toml load 0.1 out/qs
#   SEEDS="1 2 3 4 5 6 7 8" JOBS=2 examples/quasi_static.sh configs/small_compression.toml load 0.1
#
# SET="KEY=VALUE" adds one more --set to every run (e.g. SET=stage.load.mass_scaling=1.0 to see what
# the mass scaling changes) and SPEEDS="1" runs only some of the speed divisors (default "1 2 4").
# Every run writes OUT_DIR/v{1,2,4}_r{k}/ (or v{f}_s{seed}/); runs.csv and the report go to OUT_DIR.
set -euo pipefail
case_file=${1:?usage: quasi_static.sh CASE.toml STAGE_NAME V [OUT_DIR]}
stage=${2:?stage name}
v=${3:?platen velocity}
out=${4:-out/quasi_static}
replicas=${REPLICAS:-1}
seeds=${SEEDS:-}
jobs=${JOBS:-1}
extra=${SET:-}
speeds=${SPEEDS:-1 2 4}
fdem=${FDEM:-fdem}
command -v "$fdem" >/dev/null 2>&1 || fdem="$(cd "$(dirname "$0")/.." && pwd)/target/release/fdem"
threads=$([ "$jobs" -gt 1 ] && echo 1 || echo 2)
mkdir -p "$out"
# one line per run: speed divisor, run label, platen speed, seed ("-" keeps the case's)
for f in $speeds; do
  if [ -n "$seeds" ]; then
    for s in $seeds; do echo "$f s$s $(python3 -c "print(repr($v / $f))") $s"; done
  else
    for ((k = 0; k < replicas; k++)); do
      echo "$f r$k $(python3 -c "print(repr($v / $f * (1 + $k * 1e-6)))") -"
    done
  fi
done | xargs -P "$jobs" -L 1 bash -c '
  d="$0/v$6_$7"
  if [ ! -f "$d/summary.json" ]; then
    seed=(); [ "$9" != "-" ] && seed=(--set "run.seed=$9")
    "$1" run "$2" --set "stage.$3.platen_velocity=$8" --set output.frame_every=0 ${5:+--set "$5"} \
      "${seed[@]}" --output "$d" --threads "$4" --quiet || echo "run $d failed (exit $?)" >&2
  fi' "$out" "$fdem" "$case_file" "$stage" "$threads" "$extra"
labels=$(if [ -n "$seeds" ]; then for s in $seeds; do echo -n "s$s "; done
  else for ((k = 0; k < replicas; k++)); do echo -n "r$k "; done; fi)
python3 - "$out" "$v" "$labels" $speeds <<'PY'
import json, math, pathlib, statistics as stat, sys
out, v, labels = pathlib.Path(sys.argv[1]), float(sys.argv[2]), sys.argv[3].split()
speeds = [int(f) for f in sys.argv[4:]]
rows, by = ["speed_factor,run,platen_velocity,constrained_modulus,k0,wall_seconds"], {}
for f in speeds:
    for lab in labels:
        p = out / f"v{f}_{lab}" / "summary.json"
        if not p.exists():
            continue
        d = json.loads(p.read_text())
        st = [s for s in d["stages"] if s["kind"] == "compress"][-1]
        speed = v / f * (1 + int(lab[1:]) * 1e-6) if lab.startswith("r") else v / f
        rows.append(f"{f},{lab},{speed!r},{st['constrained_modulus']},{st['k0']},{st['wall_seconds']:.1f}")
        by.setdefault(f, {})[lab] = st["constrained_modulus"]
(out / "runs.csv").write_text("\n".join(rows) + "\n")
print("speed      runs  mean modulus (GPa)  sd (%)  standard error (%)")
stats = {}
for f, runs in sorted(by.items()):
    e = list(runs.values())
    m = stat.mean(e)
    sd = stat.stdev(e) if len(e) > 1 else float("nan")
    se = sd / math.sqrt(len(e))
    stats[f] = (m, se)
    print(f"v/{f:<8} {len(e):4d}  {m / 1e9:18.3f}  {100 * sd / abs(m):6.1f}  {100 * se / abs(m):18.1f}")
for a, b in zip(speeds, speeds[1:]):
    if a in stats and b in stats:
        (ma, sa), (mb, sb) = stats[a], stats[b]
        ch = (mb - ma) / ma
        print(f"v/{a} -> v/{b}: modulus change {100 * ch:+.1f} % +- {100 * math.hypot(sa, sb) / ma:.1f} % (one standard error)")
        if labels[0].startswith("s"):
            r = [by[b][k] / by[a][k] - 1 for k in labels if k in by[a] and k in by[b]]
            if len(r) > 1:
                se = stat.stdev(r) / math.sqrt(len(r))
                print(f"  paired over {len(r)} seeds: {100 * stat.mean(r):+.1f} % +- {100 * se:.1f} %"
                      f" (per seed {', '.join(f'{100 * x:+.1f}' for x in r)})")
PY
