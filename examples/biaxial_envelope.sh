#!/usr/bin/env bash
# Runs configs/biaxial.toml at three confining stresses (--set) and fits a Mohr–Coulomb envelope
# to the peaks: in s = (σ1 + σ3)/2, t = (σ1 − σ3)/2 the envelope is t = c cos φ + s sin φ, so the
# least-squares line t(s) gives φ = asin(slope) and c = intercept / cos φ (docs/theory.md §9).
#
# Usage: examples/biaxial_envelope.sh [fdem binary] [stress1 stress2 stress3]   (Pa)
# Each run takes a few minutes on one core (see docs/theory.md §9.1 on the servo's lag).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
fdem="${1:-$here/target/release/fdem}"
shift || true
stresses=("${@:-1e5 2e5 4e5}")
read -r -a stresses <<<"${stresses[*]}"
out="$here/out/biaxial_envelope"
mkdir -p "$out"
for s3 in "${stresses[@]}"; do
  "$fdem" run "$here/configs/biaxial.toml" --quiet --output "$out/s3_$s3" \
    --set "stage.shear.confining_stress=$s3"
done
python3 - "$out" "${stresses[@]}" <<'PY'
import json, math, sys
out, stresses = sys.argv[1], sys.argv[2:]
pts = []
for s3 in stresses:
    st = [x for x in json.load(open(f"{out}/s3_{s3}/summary.json"))["stages"] if x["kind"] == "biaxial"][0]
    q = st["peak_q"]
    sigma3 = float(s3)
    # the stresses held at the peak (the side walls may lag their target): sin φ = t/s there
    t = q / 2
    s = t / math.sin(math.radians(st["phi_peak"]))
    pts.append((s, t))
    print(f"sigma3 = {sigma3:.4g} Pa: peak q = {q:.4g} Pa, phi_peak = {st['phi_peak']:.2f} deg, max servo error = {st['max_servo_error']:.3g}")
n = len(pts)
ms = sum(p[0] for p in pts) / n
mt = sum(p[1] for p in pts) / n
slope = sum((s - ms) * (t - mt) for s, t in pts) / sum((s - ms) ** 2 for s, _ in pts)
phi = math.asin(max(-1.0, min(1.0, slope)))
c = (mt - slope * ms) / math.cos(phi)
print(f"Mohr-Coulomb envelope: c = {c:.4g} Pa, phi = {math.degrees(phi):.2f} deg")
PY
