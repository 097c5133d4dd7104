set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null; done; ldconfig; export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
R=$OUT/r; mkdir -p $R
nvidia-smi --query-gpu=name,driver_version --format=csv > $R/gpu.txt
B=target/release/dermis; L=.gl/lps
LPS=(--model $L/LeePerrySmith.glb --albedo $L/Map-COL.jpg --normal-map $L/Infinite-Level_02_Tangent_SmoothUV.jpg --specular-map $L/Map-SPEC.jpg --flip-v --mm-per-unit 50.35)
HD=(--width 1920 --height 1080 --irradiance-size 2048)
T0=$(date +%s); t() { echo "$1 $(( $(date +%s) - T0 )) s"; }
# per-step chain timings, both kernels
for blur in texel tiled; do
  DERMIS_TIME_STEPS=1 DERMIS_BLUR=$blur $B bench "${LPS[@]}" "${HD[@]}" --frames 200 --aa none --env none --json $R/steps-lps-$blur.json > $R/steps-lps-$blur.txt 2>&1
  DERMIS_TIME_STEPS=1 DERMIS_BLUR=$blur $B bench "${HD[@]}" --frames 150 --aa none --env none --json $R/steps-head-$blur.json > $R/steps-head-$blur.txt 2>&1
done; t steps
for rep in 1 2; do for blur in texel tiled auto:8 auto:16 auto:32; do
  DERMIS_BLUR=$blur $B bench "${LPS[@]}" "${HD[@]}" --frames 200 --aa none --env none --json $R/k-lps-$blur-$rep.json > $R/k-lps-$blur-$rep.txt 2>&1
  DERMIS_BLUR=$blur $B bench "${HD[@]}" --frames 150 --aa none --env none --json $R/k-head-$blur-$rep.json > $R/k-head-$blur-$rep.txt 2>&1
done; done; t kernels
# the configurations, raster against compute, default settings (studio, fxaa) and the (no env, aa none)
for rep in 1 2; do for c in raster compute; do
  $B bench "${LPS[@]}" "${HD[@]}" --frames 300 --compare-methods --aa none --env none --composite $c --json $R/t-$c-$rep.json > $R/t-$c-$rep.txt 2>&1
  $B bench "${LPS[@]}" "${HD[@]}" --frames 300 --compare-methods --static-light --aa none --env none --composite $c --json $R/ts-$c-$rep.json > $R/ts-$c-$rep.txt 2>&1
done; done; t target
for c in raster compute; do
  $B bench "${LPS[@]}" "${HD[@]}" --frames 300 --compare-methods --composite $c --json $R/def-$c.json > $R/def-$c.txt 2>&1
  $B bench "${HD[@]}" --frames 150 --animate --composite $c --json $R/anim-$c.json > $R/anim-$c.txt 2>&1
done; t defaults
mkdir -p $R/m; $B measure-profile --out $R/m/profile.csv > $R/measure.txt 2>&1; $B measure-profile --method ssss --out $R/m/profile-ssss.csv >> $R/measure.txt 2>&1; $B measure-profile --method ssss --tilt 60 --out $R/m/tilt.csv >> $R/measure.txt 2>&1; $B measure-transmission --thickness 0.5,1,2,4 --out $R/m/tr.csv >> $R/measure.txt 2>&1; t measure
tar czf $OUT/all.tar.gz -C $OUT r
for f in $R/k-*-1.txt; do echo "$f $(grep -h 'gaussian chain' $f)"; done; grep -h "frame GPU" $R/t-*-1.txt $R/ts-*-1.txt
