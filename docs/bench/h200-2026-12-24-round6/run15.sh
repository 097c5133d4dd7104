set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null; done; ldconfig; export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
R=$OUT/r; mkdir -p $R; nvidia-smi --query-gpu=name,driver_version --format=csv | tail -1 | tee $R/card.txt; cat .gl/commit.txt | tee -a $R/card.txt
for b in prev; do xz -dc .gl/dermis-$b.xz > /tmp/dermis-$b; chmod +x /tmp/dermis-$b; done
NEW=target/release/dermis; PREV=/tmp/dermis-prev; L=.gl/lps
LPS=(--model $L/LeePerrySmith.glb --albedo $L/Map-COL.jpg --normal-map $L/Infinite-Level_02_Tangent_SmoothUV.jpg --specular-map $L/Map-SPEC.jpg --flip-v --mm-per-unit 50.35)
HD=(--width 1920 --height 1080 --irradiance-size 2048)
T=(--aa none --env none)
start=$(date +%s)
run() { # name binary env args...
  local name=$1 bin=$2 e=$3; shift 3
  env $e $bin "$@" > $R/$name.txt 2>&1; echo "$name rc=$? t=$(( $(date +%s)-start ))" >> $R/log.txt
}
V="prev:$PREV:X=1 new:$NEW:X=1"
for rep in 1 2; do
  for v in $V; do IFS=: read n b w <<< "$v"
    run tgt-$n-$rep $b "$w" bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --frames 200 --compare-methods --json $R/tgt-$n-$rep.json
  done
done
for v in $V; do IFS=: read n b w <<< "$v"
  DERMIS_TIME_STEPS=1 run steps-$n $b "$w" bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --frames 100 --json $R/steps-$n.json
  run still-$n $b "$w" bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --frames 150 --compare-methods --static-light --json $R/still-$n.json
  run builtin-$n $b "$w" bench "${HD[@]}" "${T[@]}" --frames 150 --compare-methods --json $R/builtin-$n.json
  run readme-$n $b "$w" bench "${LPS[@]}" "${HD[@]}" --frames 150 --compare-methods --json $R/readme-$n.json
  run img-$n $b "$w" render "${LPS[@]}" --width 960 --height 540 --out $R/img-$n.png
  run imgss-$n $b "$w" render "${LPS[@]}" --width 960 --height 540 --method ssss --out $R/imgss-$n.png
  run imgbi-$n $b "$w" render --width 960 --height 540 --out $R/imgbi-$n.png
  run mp-$n $b "$w" measure-profile --out $R/mp-$n.csv
  run mpss-$n $b "$w" measure-profile --method ssss --out $R/mpss-$n.csv
  run mt-$n $b "$w" measure-transmission --thickness 0.5,1,2,4 --out $R/mt-$n.csv
done
for m in 0.176 0.3459; do
  run mpthr-$m-full $NEW DERMIS_WIDE=full measure-profile --mm-per-texel $m --out $R/mpthr-$m-full.csv
  run mpthr-$m-half $NEW X=1 measure-profile --mm-per-texel $m --out $R/mpthr-$m-half.csv
done
echo "total t=$(( $(date +%s)-start ))" | tee -a $R/card.txt
grep -H -E "energy-weighted" $R/mp*.txt | sed 's/ \{2,\}/ /g'
grep -H -E "frame GPU" $R/tgt-*.txt $R/still-*.txt $R/builtin-*.txt | sed 's/ \{2,\}/ /g' | cut -c1-120
tar czf $OUT/all.tar.gz -C $OUT r
