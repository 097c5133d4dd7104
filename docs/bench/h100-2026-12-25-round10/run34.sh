# Round 10, fourth call: the CPU encode of dermis-new (e97c63a: unchanged uniforms not rewritten) against dermis-r2 (644699a) and dermis-base (2456782) on
# whatever host this call gets, alternated three times, both methods.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null; done; ldconfig; export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
R=$OUT/r; mkdir -p $R; nvidia-smi --query-gpu=name,driver_version --format=csv | tail -1 | tee $R/card.txt; cat .gl/commit.txt | tee -a $R/card.txt; lscpu | grep -E "Model name|^CPU\(s\)" | tee -a $R/card.txt; uptime | tee -a $R/card.txt
for b in base r2 new; do xz -dc .gl/dermis-$b.xz > /tmp/dermis-$b; chmod +x /tmp/dermis-$b; done
L=.gl/lps
LPS=(--model $L/LeePerrySmith.glb --albedo $L/Map-COL.jpg --normal-map $L/Infinite-Level_02_Tangent_SmoothUV.jpg --specular-map $L/Map-SPEC.jpg --flip-v --mm-per-unit 50.35)
HD=(--width 1920 --height 1080 --irradiance-size 2048)
T=(--aa none --env none)
for rep in 1 2 3; do for n in base r2 new; do
  /tmp/dermis-$n bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --frames 300 --json $R/tgt-$n-$rep.json > $R/tgt-$n-$rep.txt 2>&1
  /tmp/dermis-$n bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --method ssss --frames 300 --json $R/ss-$n-$rep.json > $R/ss-$n-$rep.txt 2>&1
done; done
for n in base r2 new; do /tmp/dermis-$n bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --static-light --frames 300 > $R/still-$n.txt 2>&1; done
for f in $R/still-*.txt $R/tgt-*.txt $R/ss-*.txt; do echo "$(basename $f) $(grep -E 'gaussian chain|blur' $f | sed 's/ \{2,\}/ /g' | cut -c1-40) $(grep -E 'frame GPU' $f | sed 's/ \{2,\}/ /g' | cut -c1-150)"; done
tar czf $OUT/r34.tar.gz -C $OUT r
