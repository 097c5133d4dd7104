#!/usr/bin/env bash
# The runs behind docs/ACCURACY.md: both heads, 1024² and 2048² atlases, both stretch settings and
# both methods against one object-space reference each (20 000 points), under the key light and the
# hemisphere ambient of scripts/lights-only.toml (the environment's own figures: ENVIRONMENT.md).
#   scripts/accuracy.sh OUTDIR [LPS_DIR]
set -euo pipefail
OUT=${1:?output folder}
L=${2:-../shared/assets/lee-perry-smith}
B=${DERMIS_BIN:-target/release/dermis}
mkdir -p "$OUT"
LPS=(--model "$L/LeePerrySmith.glb" --mm-per-unit 50.35 --flip-v --albedo "$L/Map-COL.jpg"
     --normal-map "$L/Infinite-Level_02_Tangent_SmoothUV.jpg" --specular-map "$L/Map-SPEC.jpg")
for n in 1024 2048; do
  for m in head lps; do
    args=(); [[ $m == lps ]] && args=("${LPS[@]}")
    $B reference --scene scripts/lights-only.toml "${args[@]}" --irradiance-size $n --samples 20000 --compare-stretch --compare-methods \
      --out "$OUT/$m-$n.json" --error-image "$OUT/$m-$n.png" \
      --diffusion-error-image "$OUT/$m-$n-diffusion.png" > "$OUT/$m-$n.txt" 2>&1
  done
done
