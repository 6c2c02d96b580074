#!/usr/bin/env bash
# The paper's confined-compression case as replicas, read under several modulus protocols
# (docs/validation/paper_case.md): the replicas run once, every protocol is a refit of the same
# curves (`fdem ensemble --modulus-window --modulus-from`, docs/replicas.md §3.1), so each
# difference between two protocols is paired by packing.
#
# Usage: examples/paper_protocols.sh [fdem binary] [replicas] [output folder]
#   WALL_FRICTION=45 (default): the walls' friction angle of the page's runs, the config's before
#   2026-12-20; WALL_FRICTION=0 reads the config as it is now (frictionless walls).
# Each replica takes about 20 minutes of both cores of a 2-core machine (docs/validation/paper_case.md);
# an interrupted study continues where it stopped (--resume, checkpoints every 100,000 steps).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
fdem="${1:-$here/target/release/fdem}"
n="${2:-5}"
out="${3:-$here/out/paper_replicas}"
"$fdem" run "$here/configs/paper_confined_compression.toml" --replicas "$n" --output "$out" \
  --set output.checkpoint_every=100000 --set contact.wall_friction_angle="${WALL_FRICTION:-45}" \
  --resume
# name  window  wall
protocols=(
  "ensemble_paper 0.01,0.025 top"       # the paper's convention: straight part above 1 %, top platen
  "ensemble_bottom 0.01,0.025 bottom"   # the same window read from the bottom wall
  "ensemble_mean 0.01,0.025 mean"       # ... from the mean of top and bottom
  "tangent_1.0_1.5 0.01,0.015 top"      # the tangent along the curve: does it stay straight?
  "tangent_1.5_2.0 0.015,0.02 top"
  "tangent_2.0_2.5 0.02,0.025 top"
)
for p in "${protocols[@]}"; do
  read -r name window wall <<<"$p"
  echo "== $name: window $window, from $wall"
  "$fdem" ensemble "$out" --modulus-window "$window" --modulus-from "$wall" --name "$name"
done
# Paired differences against the paper's convention, replica by replica (python3, standard
# library only): mean ± SE of (protocol − paper) over the replicas that have both.
python3 - "$out" "${protocols[@]}" <<'PY'
import csv, math, sys
out, names = sys.argv[1], [p.split()[0] for p in sys.argv[2:]]
def moduli(name):
    rows = csv.DictReader(open(f"{out}/{name}.csv"))
    return {r["seed"]: float(r["constrained_modulus"]) for r in rows
            if r["seed"] not in ("mean", "sd", "se", "n") and r["constrained_modulus"]}
def stat(xs):
    n = len(xs); m = sum(xs) / n
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / (n - 1)) if n > 1 else float("nan")
    return m, sd / math.sqrt(n), n
base = moduli("ensemble_paper")
print(f"{'protocol':<18} {'modulus GPa':>18} {'minus paper GPa':>18}")
for name in ["ensemble"] + names:
    m = moduli(name)
    seeds = sorted(set(m) & set(base))
    a, se_a, n = stat([m[s] / 1e9 for s in seeds])
    d, se_d, _ = stat([(m[s] - base[s]) / 1e9 for s in seeds])
    print(f"{name:<18} {a:>10.3f} ± {se_a:<5.3f} {d:>+10.3f} ± {se_d:<5.3f} (n = {n})")
PY
