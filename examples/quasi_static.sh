#!/usr/bin/env bash
# Quasi-static check: runs a case's compress stage at the platen speeds v, v/2 and v/4 and reports
# the constrained modulus at each. The speed used by default should change the modulus by less
# than 3 % when halved.
#
#   examples/quasi_static.sh CASE.toml STAGE_NAME V [OUT_DIR]
#
# A granular packing under load is chaotic: a change of the platen speed by one part in a million
# moves the modulus of a single run by several per cent (README, quasi-static check). Set
# REPLICAS=N to run N replicas per speed, replica k at speed x (1 + k 1e-6) (a change far below any
# rate effect, which only samples that scatter), and JOBS=J to run J of them at a time (one thread
# each). The script then prints, per speed, the mean modulus with its standard deviation and
# standard error, and the change when the speed is halved with its standard error.
#
#   REPLICAS=16 JOBS=2 examples/quasi_static.sh configs/small_compression.toml load 0.1 out/qs
#
# SET="KEY=VALUE" adds one more --set to every run (e.g. SET=stage.load.mass_scaling=1.0 to see what
# the mass scaling changes) and SPEEDS="1" runs only some of the speed divisors (default "1 2 4").
# Every run writes OUT_DIR/v{1,2,4}_r{k}/; runs.csv and the report go to OUT_DIR.
set -euo pipefail
case_file=${1:?usage: quasi_static.sh CASE.toml STAGE_NAME V [OUT_DIR]}
stage=${2:?stage name}
v=${3:?platen velocity}
out=${4:-out/quasi_static}
replicas=${REPLICAS:-1}
jobs=${JOBS:-1}
extra=${SET:-}
speeds=${SPEEDS:-1 2 4}
fdem=${FDEM:-fdem}
command -v "$fdem" >/dev/null 2>&1 || fdem="$(cd "$(dirname "$0")/.." && pwd)/target/release/fdem"
threads=$([ "$jobs" -gt 1 ] && echo 1 || echo 2)
mkdir -p "$out"
for f in $speeds; do
  for ((k = 0; k < replicas; k++)); do
    echo "$f $k $(python3 -c "print(repr($v / $f * (1 + $k * 1e-6)))")"
  done
done | xargs -P "$jobs" -L 1 bash -c '
  d="$0/v$6_r$7"
  if [ ! -f "$d/summary.json" ]; then
    "$1" run "$2" --set "stage.$3.platen_velocity=$8" --set output.frame_every=0 ${5:+--set "$5"} \
      --output "$d" --threads "$4" --quiet || echo "run $d failed (exit $?)" >&2
  fi' "$out" "$fdem" "$case_file" "$stage" "$threads" "$extra"
python3 - "$out" "$replicas" "$v" $speeds <<'PY'
import json, math, pathlib, statistics as stat, sys
out, n, v = pathlib.Path(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
speeds = [int(f) for f in sys.argv[4:]]
rows, by = ["speed_factor,replica,platen_velocity,constrained_modulus,k0,wall_seconds"], {}
for f in speeds:
    for k in range(n):
        p = out / f"v{f}_r{k}" / "summary.json"
        if not p.exists():
            continue
        d = json.loads(p.read_text())
        st = [s for s in d["stages"] if s["kind"] == "compress"][-1]
        rows.append(f"{f},{k},{v / f * (1 + k * 1e-6)!r},{st['constrained_modulus']},{st['k0']},{st['wall_seconds']:.1f}")
        by.setdefault(f, []).append(st["constrained_modulus"])
(out / "runs.csv").write_text("\n".join(rows) + "\n")
print("speed      runs  mean modulus (GPa)  sd (%)  standard error (%)")
stats = {}
for f, e in sorted(by.items()):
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
PY
