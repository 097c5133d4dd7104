set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null; done; ldconfig; export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
R=$OUT/r; mkdir -p $R; nvidia-smi --query-gpu=name,driver_version --format=csv | tail -1 | tee $R/card.txt; cat .gl/commit.txt | tee -a $R/card.txt
xz -dc .gl/dermis-new.xz > /tmp/dermis-new; chmod +x /tmp/dermis-new; NEW=/tmp/dermis-new; L=.gl/lps
LPS=(--model $L/LeePerrySmith.glb --albedo $L/Map-COL.jpg --normal-map $L/Infinite-Level_02_Tangent_SmoothUV.jpg --specular-map $L/Map-SPEC.jpg --flip-v --mm-per-unit 50.35)
HD=(--width 1920 --height 1080 --irradiance-size 2048)
T=(--aa none --env none)
start=$(date +%s)
run() { local name=$1; shift; "$@" > $R/$name.txt 2>&1; echo "$name rc=$? t=$(( $(date +%s)-start ))" >> $R/log.txt; }
for rep in 1 2; do for b in columns strided; do
  DERMIS_BLUR=$b run tgt-$b-$rep $NEW bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --frames 200 --json $R/tgt-$b-$rep.json
  DERMIS_BLUR=$b run ss-$b-$rep $NEW bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --method ssss --frames 200 --json $R/ss-$b-$rep.json
done; done
for b in columns strided; do DERMIS_BLUR=$b DERMIS_TIME_STEPS=1 run steps-$b $NEW bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --frames 100 --json $R/steps-$b.json; done
run ceil-1024 $NEW bench --ceilings --frames 50 --irradiance-size 1024 --json $R/ceil-1024.json
echo "total t=$(( $(date +%s)-start ))" | tee -a $R/card.txt
for f in $R/tgt-*.txt $R/ss-*.txt; do echo "$(basename $f) $(grep -E 'gaussian chain|blur' $f | sed 's/ \{2,\}/ /g' | cut -c1-40) $(grep -E 'frame GPU' $f | sed 's/ \{2,\}/ /g' | cut -c1-60)"; done
grep -H -E "chain [3456]|downsample" $R/steps-*.txt | sed 's/ \{2,\}/ /g'
grep -h -E "word|pass|Rgba16Float" $R/ceil-*.txt | head -20
