# Round 10 (issue 17, the CPU side): the frame's compute work in one compute pass (render::recorder,
# timestamps inside it), the compute rasteriser binding mask groups, the visibility words zeroed by
# their resolve. dermis-new (this round) against dermis-base (2456782, round 9's default), one warm
# card: bench both methods, lights still, the built-in head, the chain's steps, images,
# measure-*; then the frame's CPU recording alone (probe-base against probe-new).
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null; done; ldconfig; export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
R=$OUT/r; mkdir -p $R; nvidia-smi --query-gpu=name,driver_version --format=csv | tail -1 | tee $R/card.txt; cat .gl/commit.txt | tee -a $R/card.txt; lscpu | grep -E "Model name" | tee -a $R/card.txt
for b in dermis-base dermis-new probe-base probe-new; do xz -dc .gl/$b.xz > /tmp/$b; chmod +x /tmp/$b; done
L=.gl/lps
LPS=(--model $L/LeePerrySmith.glb --albedo $L/Map-COL.jpg --normal-map $L/Infinite-Level_02_Tangent_SmoothUV.jpg --specular-map $L/Map-SPEC.jpg --flip-v --mm-per-unit 50.35)
HD=(--width 1920 --height 1080 --irradiance-size 2048)
T=(--aa none --env none)
start=$(date +%s)
run() { local name=$1; shift; "$@" > $R/$name.txt 2>&1; echo "$name rc=$? t=$(( $(date +%s)-start ))" >> $R/log.txt; }
for rep in 1 2; do for n in base new; do
  run tgt-$n-$rep /tmp/dermis-$n bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --frames 300 --json $R/tgt-$n-$rep.json
  run ss-$n-$rep /tmp/dermis-$n bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --method ssss --frames 300 --json $R/ss-$n-$rep.json
done; done
for n in base new; do
  run still-$n /tmp/dermis-$n bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --static-light --frames 200 --json $R/still-$n.json
  run bi-$n /tmp/dermis-$n bench "${HD[@]}" "${T[@]}" --frames 150 --json $R/bi-$n.json
  DERMIS_TIME_STEPS=1 run steps-$n /tmp/dermis-$n bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --frames 100 --json $R/steps-$n.json
  run imgss-$n /tmp/dermis-$n render "${LPS[@]}" --width 1920 --height 1080 --method ssss --out $R/imgss-$n.png
  run img-$n /tmp/dermis-$n render "${LPS[@]}" --width 960 --height 540 --out $R/img-$n.png
  run imgb-$n /tmp/dermis-$n render --width 960 --height 540 --out $R/imgb-$n.png
  run mp-$n /tmp/dermis-$n measure-profile --out $R/mp-$n.csv
  run mpss-$n /tmp/dermis-$n measure-profile --method ssss --out $R/mpss-$n.csv
  run mt-$n /tmp/dermis-$n measure-transmission --thickness 0.5,1,2,4 --out $R/mt-$n.csv
done
export MODEL=$L
for i in 1 2 3; do for b in base new; do echo "$b $(/tmp/probe-$b 2000 2>&1 | head -1)"; echo "$b submit $(SUBMIT=1 /tmp/probe-$b 400 2>&1 | head -1)"; done; done > $R/probe.txt
echo "total t=$(( $(date +%s)-start ))" | tee -a $R/card.txt
for f in $R/tgt-*.txt $R/ss-*.txt $R/still-*.txt $R/bi-*.txt; do echo "$(basename $f) $(grep -E 'gaussian chain|blur' $f | sed 's/ \{2,\}/ /g' | cut -c1-40) $(grep -E 'frame GPU' $f | sed 's/ \{2,\}/ /g' | cut -c1-150)"; done
grep -H -E "chain|downsample" $R/steps-*.txt | sed 's/ \{2,\}/ /g'
grep -h -E "energy-weighted" $R/mp-*.txt $R/mpss-*.txt
cat $R/probe.txt; cat $R/log.txt | tr '\n' ' '
