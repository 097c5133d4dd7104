set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null; done; ldconfig; export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
R=$OUT/r; mkdir -p $R; nvidia-smi --query-gpu=name,driver_version --format=csv | tail -1 | tee $R/card.txt; cat .gl/commit.txt | tee -a $R/card.txt
xz -dc .gl/dermis-head.xz > /tmp/dermis-head; chmod +x /tmp/dermis-head
NEW=target/release/dermis; HEAD=/tmp/dermis-head; L=.gl/lps
LPS=(--model $L/LeePerrySmith.glb --albedo $L/Map-COL.jpg --normal-map $L/Infinite-Level_02_Tangent_SmoothUV.jpg --specular-map $L/Map-SPEC.jpg --flip-v --mm-per-unit 50.35)
HD=(--width 1920 --height 1080 --irradiance-size 2048)
T=(--aa none --env none)
start=$(date +%s)
run() { local name=$1 bin=$2; shift 2; $bin "$@" > $R/$name.txt 2>&1; echo "$name rc=$? t=$(( $(date +%s)-start ))" >> $R/log.txt; }
for rep in 1 2; do for v in head:$HEAD new:$NEW; do n=${v%%:*}; b=${v#*:}
  run tgt-$n-$rep $b bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --frames 200 --compare-methods --json $R/tgt-$n-$rep.json
done; done
for v in head:$HEAD new:$NEW; do n=${v%%:*}; b=${v#*:}
  run still-$n $b bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --frames 150 --compare-methods --static-light --json $R/still-$n.json
  run builtin-$n $b bench "${HD[@]}" "${T[@]}" --frames 150 --compare-methods --json $R/builtin-$n.json
  run readme-$n $b bench --frames 150 --compare-methods --json $R/readme-$n.json
  DERMIS_TIME_STEPS=1 run steps-$n $b bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --frames 100 --json $R/steps-$n.json
  run img-$n $b render "${LPS[@]}" --width 960 --height 540 --out $R/img-$n.png
  run imgss-$n $b render "${LPS[@]}" --width 960 --height 540 --method ssss --out $R/imgss-$n.png
  run imgb-$n $b render --width 960 --height 540 --method ssss --out $R/imgb-$n.png
  run mp-$n $b measure-profile --out $R/mp-$n.csv
  run mpss-$n $b measure-profile --method ssss --out $R/mpss-$n.csv
  run mt-$n $b measure-transmission --thickness 0.5,1,2,4 --out $R/mt-$n.csv
done
run ceil-2048 $NEW bench --ceilings --frames 50 --json $R/ceil-2048.json
run ceil-1024 $NEW bench --ceilings --frames 50 --irradiance-size 1024 --json $R/ceil-1024.json
echo "total t=$(( $(date +%s)-start ))" | tee -a $R/card.txt
grep -H -E "frame GPU" $R/tgt-*-1.txt $R/still-*.txt | sed 's/ \{2,\}/ /g' | cut -c1-120
tar czf $OUT/all.tar.gz -C $OUT r
