#!/usr/bin/env bash
# Quasi-static check: runs a case's compress stage at the platen speed v, v/2 and v/4 and prints
# the constrained modulus of each. The speed used by default should change the modulus by less
# than 3 % when halved.
#
#   examples/quasi_static.sh CASE.toml STAGE_NAME V [OUT_DIR]
set -euo pipefail
case_file=${1:?usage: quasi_static.sh CASE.toml STAGE_NAME V [OUT_DIR]}
stage=${2:?stage name}
v=${3:?platen velocity}
out=${4:-out/quasi_static}
fdem=${FDEM:-fdem}
command -v "$fdem" >/dev/null 2>&1 || fdem="$(dirname "$0")/../target/release/fdem"
echo "platen_velocity,constrained_modulus,k0,wall_seconds"
for f in 1 2 4; do
  vv=$(python3 -c "print($v / $f)")
  "$fdem" run "$case_file" --set "stage.$stage.platen_velocity=$vv" --output "$out/v$f" --quiet
  python3 - "$out/v$f/summary.json" "$vv" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
st = [s for s in d["stages"] if s["kind"] == "compress"][-1]
print(f"{sys.argv[2]},{st['constrained_modulus']},{st['k0']},{st['wall_seconds']:.1f}")
PY
done
