#!/usr/bin/env bash
# The controlled experiments on the paper case's modulus (docs/validation/paper_modulus.md,
# issue 17): each row is one setting run as replicas, read from the top platen, the bottom wall
# and their mean over the row's window, and paired by seed with its sample's baseline
# (`fdem ensemble --paired-with`, docs/replicas.md §3.2).
#
# Usage: examples/paper_modulus_study.sh [ROW ... | pareto | bands | paper_bands]
#        (nothing: every row and every chart)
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

# row | config | window | baseline row | --set arguments, separated by ';'
wf0="contact.wall_friction_angle=0"
# the Fuller curve (percent passing (d/20.5 mm)^0.5, re-based to 0 % at 6.8 mm) in three classes
fuller="[{d=[0.0135,0.0205],fraction=0.444},{d=[0.010,0.0135],fraction=0.267},{d=[0.0068,0.010],fraction=0.289}]"
# Fuller's curve P = ((d/60)^0.5 - (5/60)^0.5) / (1 - (5/60)^0.5) between the paper's 5 and 60 mm
fuller60="{d=[0.005,0.0075,0.010,0.015,0.020,0.030,0.040,0.050,0.060],passing=[0,9.1,16.8,29.7,40.6,58.8,74.2,87.8,100]}"
# the paper config's load stage (mass scaling 4, selective mass scaling 0.1, 0.2 m/s, safety 0.6)
paperload="stage.load.mass_scaling=4;stage.load.selective_mass_scaling=0.1;stage.load.platen_velocity=0.2;stage.load.safety=0.6"
# the load to 2.5 % (the paper's strain)
L="stage.load.until_strain=0.025"
# the paper's packing procedure as far as it runs (docs/validation/paper_modulus.md, factor i)
pack="stage.settle.inflation_steps=200;stage.settle.velocity_reset_every=10;stage.settle.local_damping=0"
# (the paper config has frictionless walls since 2026-12-20: `paper` is the page's "0° walls"
# column, `paper_wf45` its former baseline with the grains' 45° on the walls)
rows=(
  "paper|$paper|0.01,0.025|paper|"
  "paper_wf45|$paper|0.01,0.025|paper|contact.wall_friction_angle=45"
  "paper_r300|$paper|0.01,0.025|paper|stage.relax.max_steps=300000"
  "paper_pstress|$paper|0.01,0.025|paper|materials.rock.plane=stress"
  "paper_pt1|$paper|0.01,0.025|paper|contact.tangential_penalty=1e9"
  "paper_pt01|$paper|0.01,0.025|paper|contact.tangential_penalty=1e8"
  # factor h on the paper sample: no viscous damping, at the automatic step (which grows to
  # 1.64 x the baseline's without the viscous limit) and at the baseline's step (safety 0.366)
  "paper_eta0|$paper|0.01,0.025|paper|materials.rock.damping=0"
  "paper_eta0s|$paper|0.01,0.025|paper|materials.rock.damping=0;solver.safety=0.366"
  # factor g on the paper sample: element size 0.2 of the diameter (about 3 x the cost)
  "paper_es02|$paper|0.01,0.025|paper|mesh.element_size=0.2"
  # factor h again, at the default safety 0.2 (paper_eta0s created energy, docs/stability.md)
  "paper_eta0_02|$paper|0.01,0.025|paper|materials.rock.damping=0;solver.safety=0.2"
  # factor f on the paper sample: Fuller's curve (n = 0.5) between the config's 5 and 60 mm
  # (more fines: 1,551 particles with seed 2015, about 1.7 x the cost)
  "paper_fuller|$paper|0.01,0.025|paper|sample.grading_curve=$fuller60"
  # factor e on the paper sample: a box twice as wide at the same height (about 2 x the cost)
  "paper_box60|$paper|0.01,0.025|paper|sample.box=[0.60,0.60]"
  "small|$small|0.005,0.01|small|"
  "small_wf0|$small|0.005,0.01|small|contact.wall_friction_angle=0"
  "small_pstress|$small|0.005,0.01|small|materials.rock.plane=stress"
  "small_pt1|$small|0.005,0.01|small|contact.tangential_penalty=1e9"
  "small_y2d|$small|0.005,0.01|small|contact.tangential_model=y2d"
  "small_pn40|$small|0.005,0.01|small|contact.normal_penalty=40e9"
  "small_eta0|$small|0.005,0.01|small|materials.rock.damping=0"
  "small_es02|$small|0.005,0.01|small|mesh.element_size=0.2"
  # the smaller sample with frictionless walls, as the paper config has them: factors e, f, h,
  # i, and the run time against error (j) against the slow-platen reference small0_ref
  "small0_es02|$small|0.005,0.01|small_wf0|$wf0;mesh.element_size=0.2"
  "small0_box24|$small|0.005,0.01|small_wf0|$wf0;sample.box=[0.24,0.12]"
  "small0_fuller|$small|0.005,0.01|small_wf0|$wf0;sample.grading=$fuller"
  "small0_uniform|$small|0.005,0.01|small_wf0|$wf0;sample.grading=[{d=[0.0102,0.0205],fraction=1.0}]"
  "small0_pack|$small|0.005,0.01|small_wf0|$wf0;$pack"
  "small0_ref|$small|0.005,0.01|small_wf0|$wf0;stage.load.platen_velocity=0.025"
  "small0_v005|$small|0.005,0.01|small0_ref|$wf0;stage.load.platen_velocity=0.05"
  "small0_v02|$small|0.005,0.01|small0_ref|$wf0;stage.load.platen_velocity=0.2"
  "small0_v04|$small|0.005,0.01|small0_ref|$wf0;stage.load.platen_velocity=0.4"
  "small0_k10|$small|0.005,0.01|small0_ref|$wf0;stage.load.mass_scaling=10"
  "small0_q01|$small|0.005,0.01|small0_ref|$wf0;stage.load.selective_mass_scaling=0.1"
  # run time against error under the paper's protocol: to 2.5 %, read over 1-2.5 % (after the
  # seating), against the reference at 0.05 m/s
  "small0_L_ref|$small|0.01,0.025|small0_L_ref|$wf0;$L;stage.load.platen_velocity=0.05"
  "small0_L_v01|$small|0.01,0.025|small0_L_ref|$wf0;$L"
  "small0_L_v02|$small|0.01,0.025|small0_L_ref|$wf0;$L;stage.load.platen_velocity=0.2"
  "small0_L_v04|$small|0.01,0.025|small0_L_ref|$wf0;$L;stage.load.platen_velocity=0.4"
  "small0_L_s09|$small|0.01,0.025|small0_L_ref|$wf0;$L;stage.load.platen_velocity=0.2;stage.load.safety=0.9"
  "small0_L_paperload|$small|0.01,0.025|small0_L_ref|$wf0;$L;$paperload"
)
# `pareto`: the run-time-against-error rows and their chart; `bands`: the factor rows of the
# frictionless smaller sample and their mean curves on one chart (examples/study_plots.rs)
pareto_rows=(small0_L_ref small0_L_v01 small0_L_v02 small0_L_v04 small0_L_s09 small0_L_paperload)
band_rows=(small_wf0 small0_box24 small0_fuller small0_uniform small0_pack small0_es02)
# `paper_bands`: the paper sample's cells (frictionless walls, as the config) on one chart
paper_band_rows=(paper paper_pstress paper_pt1)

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
  local row="$1" config sets s
  config="$(field "$row" 2)"
  sets=()
  local list
  IFS=';' read -r -a list <<<"$(field "$row" 5)"
  for s in "${list[@]}"; do [[ -n "$s" ]] && sets+=(--set "$s"); done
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

plots() { # the two charts, from whichever of their rows have been read
  cargo build --quiet --release --manifest-path "$here/Cargo.toml" --example study_plots
  local tool="$here/target/release/examples/study_plots" r args=()
  if [[ "$1" == pareto ]]; then
    for r in "${pareto_rows[@]:1}"; do args+=("$r=$out/$r"); done
    "$tool" pareto "$out/pareto.png" "$out/pareto.csv" window_top "$out/${pareto_rows[0]}" "${args[@]}"
  elif [[ "$1" == bands ]]; then
    for r in "${band_rows[@]}"; do args+=("$r=$out/$r/window_top_curve.csv"); done
    "$tool" bands "$out/bands.png" "Frictionless walls, 148 particles: top platen" "${args[@]}"
  else
    args=("paper config (p_t = 10 GPa, plane strain)=$out/paper/window_top_curve.csv"
      "plane stress=$out/paper_pstress/window_top_curve.csv"
      "p_t = 1 GPa=$out/paper_pt1/window_top_curve.csv")
    "$tool" bands "$out/paper_bands.png" "The paper sample, frictionless walls: top platen" "${args[@]}"
  fi
}

wanted=()
charts=()
for w in "$@"; do
  case "$w" in
    pareto) wanted+=("${pareto_rows[@]}"); charts+=(pareto) ;;
    bands) wanted+=("${band_rows[@]}"); charts+=(bands) ;;
    paper_bands) wanted+=("${paper_band_rows[@]}"); charts+=(paper_bands) ;;
    *) wanted+=("$w") ;;
  esac
done
[[ $# -eq 0 ]] && wanted=("${rows[@]%%|*}") && charts=(pareto bands paper_bands)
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
for c in "${charts[@]}"; do plots "$c"; done
