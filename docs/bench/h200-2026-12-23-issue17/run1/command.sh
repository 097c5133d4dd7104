set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null; done; ldconfig; export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
nvidia-smi --query-gpu=name,driver_version --format=csv > $OUT/gpu.txt
B=target/release/dermis; L=.gl/lps
LPS=(--model $L/LeePerrySmith.glb --albedo $L/Map-COL.jpg --normal-map $L/Infinite-Level_02_Tangent_SmoothUV.jpg --specular-map $L/Map-SPEC.jpg --flip-v --mm-per-unit 50.35)
HD=(--width 1920 --height 1080 --irradiance-size 2048)
git log --oneline -1 > $OUT/commit.txt 2>/dev/null
T0=$(date +%s)
for rep in 1 2; do for c in raster compute; do for env in none studio; do
  $B bench "${LPS[@]}" "${HD[@]}" --frames 300 --compare-methods --aa none --env $env --composite $c --json $OUT/c-$c-$env-$rep.json > $OUT/c-$c-$env-$rep.txt 2>&1
done; done; echo "rep $rep $(( $(date +%s) - T0 )) s"; done
for c in raster compute; do
  $B bench "${LPS[@]}" "${HD[@]}" --frames 300 --compare-methods --static-light --aa none --env none --composite $c --json $OUT/s-$c.json > $OUT/s-$c.txt 2>&1
  $B bench "${HD[@]}" --frames 200 --compare-methods --aa none --env none --composite $c --json $OUT/h-$c.json > $OUT/h-$c.txt 2>&1
done; echo "benches $(( $(date +%s) - T0 )) s"
for c in raster compute; do for m in tsd ssss; do
  $B render "${LPS[@]}" --width 960 --height 540 --irradiance-size 2048 --method $m --composite $c --out $OUT/img-lps-$m-$c.png > /dev/null 2>&1
  $B render --width 960 --height 540 --irradiance-size 2048 --method $m --composite $c --out $OUT/img-head-$m-$c.png > /dev/null 2>&1
done; done
$B measure-profile --method ssss > $OUT/measure-ssss.txt 2>&1
echo "all $(( $(date +%s) - T0 )) s"
grep -h "—\|frame GPU\|composite\|visibility\|depth prepass\|tonemap\|CPU encode" $OUT/c-*-none-1.txt | head -60
