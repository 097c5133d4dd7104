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
for rep in 1 2; do
  run tgt-head-$rep $HEAD bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --frames 200 --compare-methods --json $R/tgt-head-$rep.json
  for b in linear runs runs:8 runs:16; do
    DERMIS_BLUR=$b run tgt-$b-$rep $NEW bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --frames 200 --compare-methods --json $R/tgt-$b-$rep.json
  done
done
for b in linear runs runs:8; do
  DERMIS_BLUR=$b DERMIS_TIME_STEPS=1 run steps-$b $NEW bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --frames 100 --json $R/steps-$b.json
  DERMIS_BLUR=$b run builtin-$b $NEW bench "${HD[@]}" "${T[@]}" --frames 150 --json $R/builtin-$b.json
  DERMIS_BLUR=$b run img-$b $NEW render "${LPS[@]}" --width 960 --height 540 --out $R/img-$b.png
  DERMIS_BLUR=$b run mp-$b $NEW measure-profile --out $R/mp-$b.csv
done
DERMIS_TIME_STEPS=1 run steps-head $HEAD bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --frames 100 --json $R/steps-head.json
run builtin-head $HEAD bench "${HD[@]}" "${T[@]}" --frames 150 --json $R/builtin-head.json
for v in head:$HEAD new:$NEW; do n=${v%%:*}; b=${v#*:}
  run img-$n $b render "${LPS[@]}" --width 960 --height 540 --out $R/img-$n.png
  run imgss-$n $b render "${LPS[@]}" --width 960 --height 540 --method ssss --out $R/imgss-$n.png
  run mpss-$n $b measure-profile --method ssss --out $R/mpss-$n.csv
done
echo "total t=$(( $(date +%s)-start ))" | tee -a $R/card.txt
grep -H -E "frame GPU" $R/tgt-*-1.txt | sed 's/ \{2,\}/ /g' | cut -c1-120
tar czf $OUT/all.tar.gz -C $OUT r
