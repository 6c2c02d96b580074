#!/usr/bin/env bash
# The controlled experiments on the paper case's modulus (docs/validation/paper_modulus.md,
# issue 17): each row is one setting run as replicas, read from the top platen, the bottom wall
# and their mean over the row's window, and paired by seed with its sample's baseline
# (`fdem ensemble --paired-with`, docs/replicas.md §3.2).
#
# Usage: examples/paper_modulus_study.sh [ROW ...]      (no ROW: every row)
#   FDEM=path/to/fdem   the binary (default target/release/fdem)
#   OUT=folder          where the rows go (default out/paper_modulus), one subfolder per row
#   N=5                 replicas per row; JOBS=2, THREADS=1 as for `fdem run --jobs --threads`
# Rows on the paper sample cost about 15 min of both cores of a 2-core machine per replica, rows
# on the smaller held-out sample 2-5 min of one core. Every run resumes where it stopped.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
fdem="${FDEM:-$here/target/release/fdem}"
out="${OUT:-$here/out/paper_modulus}"
n="${N:-5}"
jobs="${JOBS:-2}"
threads="${THREADS:-1}"
paper="$here/configs/paper_confined_compression.toml"
small="$here/configs/held_out_148.toml"

# row | config | window | baseline row | --set arguments
# (the paper config has frictionless walls since 2026-12-20: `paper` is the page's "0° walls"
# column, `paper_wf45` its former baseline with the grains' 45° on the walls)
rows=(
  "paper|$paper|0.01,0.025|paper|"
  "paper_wf45|$paper|0.01,0.025|paper|contact.wall_friction_angle=45"
  "paper_r300|$paper|0.01,0.025|paper|stage.relax.max_steps=300000"
  "small|$small|0.005,0.01|small|"
  "small_wf0|$small|0.005,0.01|small|contact.wall_friction_angle=0"
  "small_pstress|$small|0.005,0.01|small|materials.rock.plane=stress"
  "small_pt1|$small|0.005,0.01|small|contact.tangential_penalty=1e9"
  "small_y2d|$small|0.005,0.01|small|contact.tangential_model=y2d"
  "small_pn40|$small|0.005,0.01|small|contact.normal_penalty=40e9"
  "small_eta0|$small|0.005,0.01|small|materials.rock.damping=0"
  "small_es02|$small|0.005,0.01|small|mesh.element_size=0.2"
)

field() { # field ROW K: the K-th field (1-based) of the row named ROW
  local r
  for r in "${rows[@]}"; do
    if [[ "${r%%|*}" == "$1" ]]; then
      cut -d'|' -f"$2" <<<"$r"
      return
    fi
  done
  echo "unknown row '$1'; rows: $(printf '%s ' "${rows[@]%%|*}")" >&2
  exit 2
}

run_row() {
  local row="$1" config window sets
  config="$(field "$row" 2)"
  sets=()
  for s in $(field "$row" 5 | tr ',' ' '); do sets+=(--set "$s"); done
  echo "== $row: $n replicas of $(basename "$config") ${sets[*]:-}"
  "$fdem" run "$config" --replicas "$n" --jobs "$jobs" --threads "$threads" \
    --output "$out/$row" --set output.checkpoint_every=100000 --resume --quiet "${sets[@]}"
}

read_row() {
  local row="$1" window base wall
  window="$(field "$row" 3)"
  base="$(field "$row" 4)"
  for wall in top bottom mean; do
    local pair=()
    [[ "$base" != "$row" ]] && pair=(--paired-with "$out/$base")
    echo "== $row, $wall, window $window"
    "$fdem" ensemble "$out/$row" --modulus-window "$window" --modulus-from "$wall" \
      --name "window_$wall" "${pair[@]}"
  done
}

wanted=("$@")
[[ ${#wanted[@]} -eq 0 ]] && wanted=("${rows[@]%%|*}")
for row in "${wanted[@]}"; do
  base="$(field "$row" 4)"
  [[ "$base" != "$row" ]] && run_row "$base"
  run_row "$row"
done
for row in "${wanted[@]}"; do
  base="$(field "$row" 4)"
  [[ "$base" != "$row" ]] && read_row "$base"
  read_row "$row"
done
