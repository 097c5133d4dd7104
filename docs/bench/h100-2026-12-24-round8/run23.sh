# Round 8 (prepared, not yet run: no machine on 2026-12-24). Carry .gl with the Debian GL/Vulkan .debs,
# lps/ (the scan, its maps), commit.txt, dermis-prev.xz (xz of the release binary of b02dfb7) and
# dermis-new.xz (xz of this round's release binary); run as `bash .gl/run23.sh`.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null; done; ldconfig; export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
R=$OUT/r; mkdir -p $R; nvidia-smi --query-gpu=name,driver_version --format=csv | tail -1 | tee $R/card.txt; cat .gl/commit.txt | tee -a $R/card.txt
xz -dc .gl/dermis-prev.xz > /tmp/dermis-prev; xz -dc .gl/dermis-new.xz > /tmp/dermis-new; chmod +x /tmp/dermis-prev /tmp/dermis-new
NEW=/tmp/dermis-new; PREV=/tmp/dermis-prev; L=.gl/lps
LPS=(--model $L/LeePerrySmith.glb --albedo $L/Map-COL.jpg --normal-map $L/Infinite-Level_02_Tangent_SmoothUV.jpg --specular-map $L/Map-SPEC.jpg --flip-v --mm-per-unit 50.35)
HD=(--width 1920 --height 1080 --irradiance-size 2048)
T=(--aa none --env none)
start=$(date +%s)
run() { local name=$1; shift; "$@" > $R/$name.txt 2>&1; echo "$name rc=$? t=$(( $(date +%s)-start ))" >> $R/log.txt; }
blur() { case $1 in columns|prev) echo columns;; strided) echo strided;; strided4) echo strided:8:4;; esac; }
bin() { case $1 in prev) echo $PREV;; *) echo $NEW;; esac; }
for rep in 1 2; do for n in prev columns strided strided4; do
  DERMIS_BLUR=$(blur $n) run tgt-$n-$rep $(bin $n) bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --frames 200 --json $R/tgt-$n-$rep.json
done; done
for n in prev columns strided strided4; do b=$(blur $n); B=$(bin $n)
  DERMIS_BLUR=$b DERMIS_TIME_STEPS=1 run steps-$n $B bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --frames 100 --json $R/steps-$n.json
  DERMIS_BLUR=$b run bi-$n $B bench "${HD[@]}" "${T[@]}" --frames 150 --json $R/bi-$n.json
  DERMIS_BLUR=$b run ss-$n $B bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --method ssss --frames 200 --json $R/ss-$n.json
  DERMIS_BLUR=$b run imgss-$n $B render "${LPS[@]}" --width 1920 --height 1080 --method ssss --out $R/imgss-$n.png
  DERMIS_BLUR=$b run mpss-$n $B measure-profile --method ssss --out $R/mpss-$n.csv
  DERMIS_BLUR=$b run img-$n $B render "${LPS[@]}" --width 960 --height 540 --out $R/img-$n.png
  DERMIS_BLUR=$b run imgb-$n $B render --width 960 --height 540 --out $R/imgb-$n.png
  DERMIS_BLUR=$b run mp-$n $B measure-profile --out $R/mp-$n.csv
  DERMIS_BLUR=$b run mt-$n $B measure-transmission --thickness 0.5,1,2,4 --out $R/mt-$n.csv
done
for s in 2048 1024 512; do run ceil-$s $NEW bench --ceilings --frames 50 --irradiance-size $s --json $R/ceil-$s.json; done
echo "total t=$(( $(date +%s)-start ))" | tee -a $R/card.txt
for f in $R/tgt-*.txt $R/bi-*.txt $R/ss-*.txt; do echo "$(basename $f) $(grep -E 'gaussian chain' $f | sed 's/ \{2,\}/ /g' | cut -c1-40) $(grep -E 'frame GPU' $f | sed 's/ \{2,\}/ /g' | cut -c1-40)"; done
grep -H -E "chain [456]" $R/steps-*.txt | sed 's/ \{2,\}/ /g'
grep -h -E "energy-weighted" $R/mp-*.txt
grep -h -E "word|1024|pass" $R/ceil-*.txt | head -40
tar czf $OUT/all.tar.gz -C $OUT r
