# Round 10, second call: dermis-new (644699a: the chain in a pass of its own when timed) against
# dermis-r1 (f3a921a: everything in one pass) and dermis-base (2456782), one warm card; the
# ceilings for the chain's floors at 2048² and 1024².
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null; done; ldconfig; export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
R=$OUT/r; mkdir -p $R; nvidia-smi --query-gpu=name,driver_version --format=csv | tail -1 | tee $R/card.txt; cat .gl/commit.txt | tee -a $R/card.txt; lscpu | grep -E "Model name" | tee -a $R/card.txt
for b in base r1 new; do xz -dc .gl/dermis-$b.xz > /tmp/dermis-$b; chmod +x /tmp/dermis-$b; done
L=.gl/lps
LPS=(--model $L/LeePerrySmith.glb --albedo $L/Map-COL.jpg --normal-map $L/Infinite-Level_02_Tangent_SmoothUV.jpg --specular-map $L/Map-SPEC.jpg --flip-v --mm-per-unit 50.35)
HD=(--width 1920 --height 1080 --irradiance-size 2048)
T=(--aa none --env none)
start=$(date +%s)
run() { local name=$1; shift; "$@" > $R/$name.txt 2>&1; echo "$name rc=$? t=$(( $(date +%s)-start ))" >> $R/log.txt; }
for rep in 1 2 3; do for n in base r1 new; do
  run tgt-$n-$rep /tmp/dermis-$n bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --frames 300 --json $R/tgt-$n-$rep.json
done; done
for n in base new; do
  run ss-$n /tmp/dermis-$n bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --method ssss --frames 300 --json $R/ss-$n.json
  run still-$n /tmp/dermis-$n bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --static-light --frames 200 --json $R/still-$n.json
  DERMIS_TIME_STEPS=1 run steps-$n /tmp/dermis-$n bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --frames 100 --json $R/steps-$n.json
done
for s in 2048 1024; do run ceil-$s /tmp/dermis-new bench --ceilings --frames 50 --irradiance-size $s --json $R/ceil-$s.json; done
echo "total t=$(( $(date +%s)-start ))" | tee -a $R/card.txt
for f in $R/tgt-*.txt $R/ss-*.txt $R/still-*.txt; do echo "$(basename $f) $(grep -E 'gaussian chain|blur' $f | sed 's/ \{2,\}/ /g' | cut -c1-40) $(grep -E 'frame GPU' $f | sed 's/ \{2,\}/ /g' | cut -c1-150)"; done
grep -H -E "chain|downsample" $R/steps-*.txt | sed 's/ \{2,\}/ /g'
grep -h -E "Rgba16Float storage texture|word|storage buffer " $R/ceil-*.txt
tar czf $OUT/r32.tar.gz -C $OUT r
