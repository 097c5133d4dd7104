set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null; done; ldconfig; export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
R=$OUT/r; mkdir -p $R
nvidia-smi --query-gpu=name,driver_version --format=csv > $R/gpu.txt
B=target/release/dermis; L=.gl/lps
LPS=(--model $L/LeePerrySmith.glb --albedo $L/Map-COL.jpg --normal-map $L/Infinite-Level_02_Tangent_SmoothUV.jpg --specular-map $L/Map-SPEC.jpg --flip-v --mm-per-unit 50.35)
HD=(--width 1920 --height 1080 --irradiance-size 2048)
T0=$(date +%s); t() { echo "$1 $(( $(date +%s) - T0 )) s"; }
for rep in 1 2; do for c in raster compute; do for aa in none fxaa; do
  $B bench "${LPS[@]}" "${HD[@]}" --frames 300 --compare-methods --aa $aa --env none --composite $c --json $R/a-$c-$aa-$rep.json > $R/a-$c-$aa-$rep.txt 2>&1
done; done; done; t aa
for rep in 1 2; do for blur in tiled tiled-everywhere texel; do
  DERMIS_BLUR=$blur $B bench "${LPS[@]}" "${HD[@]}" --frames 300 --aa none --env none --json $R/b-lps-$blur-$rep.json > $R/b-lps-$blur-$rep.txt 2>&1
  DERMIS_BLUR=$blur $B bench "${HD[@]}" --frames 200 --aa none --env none --json $R/b-head-$blur-$rep.json > $R/b-head-$blur-$rep.txt 2>&1
done; done; t blur
for c in raster compute; do
  $B bench "${LPS[@]}" "${HD[@]}" --frames 300 --compare-methods --static-light --aa none --env none --composite $c --json $R/s-$c.json > $R/s-$c.txt 2>&1
  $B bench "${LPS[@]}" "${HD[@]}" --frames 300 --compare-methods --static-light --env studio --composite $c --json $R/sd-$c.json > $R/sd-$c.txt 2>&1
  $B bench "${LPS[@]}" "${HD[@]}" --frames 300 --compare-methods --env studio --composite $c --json $R/d-$c.json > $R/d-$c.txt 2>&1
  $B bench "${HD[@]}" --frames 200 --compare-methods --aa none --env none --composite $c --json $R/h-$c.json > $R/h-$c.txt 2>&1
done; t rest
for c in raster compute; do for m in tsd ssss; do
  $B render "${LPS[@]}" --width 960 --height 540 --irradiance-size 2048 --method $m --composite $c --out $R/img-lps-$m-$c.png > /dev/null 2>&1
  $B render --width 960 --height 540 --irradiance-size 2048 --method $m --composite $c --out $R/img-head-$m-$c.png > /dev/null 2>&1
done; done; t img
$B measure-profile > $R/measure.txt 2>&1; $B measure-profile --method ssss >> $R/measure.txt 2>&1; $B measure-profile --method ssss --tilt 60 >> $R/measure.txt 2>&1; $B measure-transmission --thickness 0.5,1,2,4 >> $R/measure.txt 2>&1; t measure
tar czf $OUT/all.tar.gz -C $OUT r
grep -h "—\|frame GPU" $R/a-*-1.txt | head -40; grep -h "gaussian chain" $R/b-*.txt
