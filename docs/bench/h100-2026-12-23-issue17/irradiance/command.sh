set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null; done; ldconfig; export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
R=$OUT/r; mkdir -p $R; nvidia-smi --query-gpu=name,driver_version --format=csv > $R/gpu.txt
B=target/release/dermis-exp; L=.gl/lps
LPS=(--model $L/LeePerrySmith.glb --albedo $L/Map-COL.jpg --normal-map $L/Infinite-Level_02_Tangent_SmoothUV.jpg --specular-map $L/Map-SPEC.jpg --flip-v --mm-per-unit 50.35)
HD=(--width 1920 --height 1080 --irradiance-size 2048)
for rep in 1 2; do for e in none unrolled envfirst unrolled-envfirst noenv; do
  DERMIS_IRR_EXP=$e $B bench "${LPS[@]}" "${HD[@]}" --frames 200 --aa none --env none > $R/irr-$e-$rep.txt 2>&1
done; done
for e in none unrolled envfirst unrolled-envfirst noenv; do echo "$e: $(grep -h ' irradiance ' $R/irr-$e-1.txt) | $(grep -h ' irradiance ' $R/irr-$e-2.txt)"; done
tar czf $OUT/all.tar.gz -C $OUT r
B2=target/release/dermis
for rep in 1 2; do $B2 bench "${LPS[@]}" "${HD[@]}" --frames 200 --aa none --env none > $R/main-$rep.txt 2>&1; DERMIS_IRR_EXP=none $B bench "${LPS[@]}" "${HD[@]}" --frames 200 --aa none --env none > $R/exp-none-$rep.txt 2>&1; done
for f in $R/main-*.txt $R/exp-none-*.txt; do echo "$(basename $f): $(grep -h ' irradiance \|frame GPU' $f | tr -s ' ' | tr '\n' ' ')"; done
tar czf $OUT/all.tar.gz -C $OUT r
