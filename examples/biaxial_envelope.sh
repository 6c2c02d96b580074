#!/usr/bin/env bash
# Runs configs/biaxial.toml at three confining stresses (--set), side by side with one thread
# each, and fits a Mohr–Coulomb envelope to the peaks: in s = (σ1 + σ3)/2, t = (σ1 − σ3)/2 the
# envelope is t = c cos φ + s sin φ, so the least-squares line t(s) gives φ = asin(slope) and
# c = intercept / cos φ (docs/theory.md §9.3). Prints c and φ, each run's peak, servo error and
# run time, and draws the Mohr circles at the peaks with the envelope into
# out/biaxial_envelope/mohr_coulomb.png (examples/mohr_coulomb.rs).
#
# Usage: examples/biaxial_envelope.sh [fdem binary] [stress1 stress2 stress3]   (Pa)
# Each run takes about 1–2 minutes of one core (docs/validation/biaxial.md).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
fdem="${1:-$here/target/release/fdem}"
shift || true
stresses=("${@:-1e5 2e5 4e5}")
read -r -a stresses <<<"${stresses[*]}"
out="$here/out/biaxial_envelope"
mkdir -p "$out"
pids=()
for s3 in "${stresses[@]}"; do
  "$fdem" run "$here/configs/biaxial.toml" --quiet --threads 1 --output "$out/s3_$s3" \
    --set "stage.shear.confining_stress=$s3" &
  pids+=("$!")
done
for p in "${pids[@]}"; do wait "$p"; done
python3 - "$out" "${stresses[@]}" <<'PY'
import json, sys
out, stresses = sys.argv[1], sys.argv[2:]
for s3 in stresses:
    stages = json.load(open(f"{out}/s3_{s3}/summary.json"))["stages"]
    st = [x for x in stages if x["kind"] == "biaxial"][0]
    wall = sum(x["wall_seconds"] for x in stages)
    print(f"sigma3 = {float(s3):.4g} Pa: peak q = {st['peak_q']:.4g} Pa at axial strain "
          f"{st['axial_strain_at_peak']:.4f}, phi_peak = {st['phi_peak']:.2f} deg, "
          f"phi_residual = {st['phi_residual']:.2f} deg, max servo error = {st['max_servo_error']:.3g}, "
          f"run {wall:.0f} s ({st['steps']} biaxial steps)")
PY
mc="$here/target/release/examples/mohr_coulomb"
if [[ ! -x "$mc" ]]; then
  (cd "$here" && cargo build --release --quiet --example mohr_coulomb)
fi
dirs=()
for s3 in "${stresses[@]}"; do dirs+=("$out/s3_$s3"); done
"$mc" "$out/mohr_coulomb.png" "${dirs[@]}"
