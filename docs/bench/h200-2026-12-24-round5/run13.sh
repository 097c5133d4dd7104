set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null; done; ldconfig; export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
R=$OUT/r; mkdir -p $R; nvidia-smi --query-gpu=name,driver_version --format=csv | tail -1 | tee $R/card.txt; cat .gl/commit.txt | tee -a $R/card.txt
xz -dc .gl/dermis-old.xz > /tmp/dermis-old; chmod +x /tmp/dermis-old
NEW=target/release/dermis; OLD=/tmp/dermis-old; L=.gl/lps
LPS=(--model $L/LeePerrySmith.glb --albedo $L/Map-COL.jpg --normal-map $L/Infinite-Level_02_Tangent_SmoothUV.jpg --specular-map $L/Map-SPEC.jpg --flip-v --mm-per-unit 50.35)
HD=(--width 1920 --height 1080 --irradiance-size 2048)
T=(--aa none --env none)
start=$(date +%s)
$NEW bench --ceilings --frames 30 --json $R/ceilings.json > $R/ceilings.txt 2>&1; cat $R/ceilings.txt
run() { # name binary blur half args...
  local name=$1 bin=$2 blur=$3 half=$4; shift 4
  env ${blur:+DERMIS_BLUR=$blur} ${half:+DERMIS_HALF=$half} $bin "$@" > $R/$name.txt 2>&1; echo "$name rc=$? t=$(( $(date +%s)-start ))" >> $R/log.txt
}
V="old:$OLD:: new:$NEW:: loads:$NEW:auto:textures wide64:$NEW:linear%64:"
for rep in 1 2; do
  for v in $V; do IFS=: read n b bl h <<< "$v"; bl=${bl/\%/:}
    run tgt-$n-$rep $b "$bl" "$h" bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --frames 200 --compare-methods --json $R/tgt-$n-$rep.json
  done
done
for v in $V; do IFS=: read n b bl h <<< "$v"; bl=${bl/\%/:}
  DERMIS_TIME_STEPS=1 run steps-$n $b "$bl" "$h" bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --frames 100 --json $R/steps-$n.json
done
for v in old:$OLD:: new:$NEW::; do IFS=: read n b bl h <<< "$v"
  run builtin-$n $b "$bl" "$h" bench "${HD[@]}" "${T[@]}" --frames 150 --compare-methods --json $R/builtin-$n.json
  run still-$n $b "$bl" "$h" bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --frames 150 --compare-methods --static-light --json $R/still-$n.json
  run readme-$n $b "$bl" "$h" bench "${LPS[@]}" "${HD[@]}" --frames 150 --compare-methods --json $R/readme-$n.json
  run img-$n $b "$bl" "$h" render "${LPS[@]}" --width 960 --height 540 --out $R/img-$n.png
  run imgss-$n $b "$bl" "$h" render "${LPS[@]}" --width 960 --height 540 --method ssss --out $R/imgss-$n.png
  run imgbi-$n $b "$bl" "$h" render --width 960 --height 540 --out $R/imgbi-$n.png
  run imgpt-$n $b "$bl" "$h" render --width 960 --height 540 --light "point pos=0.4,1.6,1.8 intensity=2" --out $R/imgpt-$n.png
  run mp-$n $b "$bl" "$h" measure-profile --out $R/mp-$n.csv
  DERMIS_WIDE=full run mpfull-$n $b "$bl" "$h" measure-profile --out $R/mpfull-$n.csv
  run mpss-$n $b "$bl" "$h" measure-profile --method ssss --out $R/mpss-$n.csv
  run mt-$n $b "$bl" "$h" measure-transmission --thickness 0.5,1,2,4 --out $R/mt-$n.csv
done
echo "total t=$(( $(date +%s)-start ))" | tee -a $R/card.txt
grep -H -E "energy-weighted|total energy" $R/mp*.txt | sed 's/ \{2,\}/ /g'
grep -H -E "frame GPU" $R/tgt-*.txt $R/still-*.txt | sed 's/ \{2,\}/ /g' | cut -c1-220
tar czf $OUT/all.tar.gz -C $OUT r
