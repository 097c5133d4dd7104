# Round 9: the strided default (10^-4) on the card, against b02dfb7 (before round 8) and the
# same binary's columns / strided:8:6, one warm card. Carry .gl with the Debian GL/Vulkan .debs, lps/
# (the scan, its maps), commit.txt, dermis-prev.xz (xz of b02dfb7's release binary) and
# dermis-new.xz (xz of this round's release binary); run as `bash .gl/run25.sh`.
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
# name → (binary, DERMIS_BLUR); "default" leaves DERMIS_BLUR unset.
blur() { case $1 in columns) echo columns;; strided6) echo strided:8:6;; *) echo "";; esac; }
bin() { case $1 in prev) echo $PREV;; *) echo $NEW;; esac; }
go() { local n=$1 name=$2; shift 2; DERMIS_BLUR=$(blur $n) run $name $(bin $n) "$@"; }  # empty: the default
for rep in 1 2; do for n in prev default columns strided6; do
  go $n tgt-$n-$rep bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --frames 200 --json $R/tgt-$n-$rep.json
  go $n ss-$n-$rep bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --method ssss --frames 200 --json $R/ss-$n-$rep.json
done; done
for n in prev default; do
  go $n still-$n bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --static-light --frames 200 --json $R/still-$n.json
  go $n bi-$n bench "${HD[@]}" "${T[@]}" --frames 150 --json $R/bi-$n.json
  DERMIS_TIME_STEPS=1 go $n steps-$n bench "${LPS[@]}" "${HD[@]}" "${T[@]}" --frames 100 --json $R/steps-$n.json
  go $n imgss-$n render "${LPS[@]}" --width 1920 --height 1080 --method ssss --out $R/imgss-$n.png
  go $n img-$n render "${LPS[@]}" --width 960 --height 540 --out $R/img-$n.png
  go $n imgb-$n render --width 960 --height 540 --out $R/imgb-$n.png
  go $n mp-$n measure-profile --out $R/mp-$n.csv
  go $n mpss-$n measure-profile --method ssss --out $R/mpss-$n.csv
  go $n mt-$n measure-transmission --thickness 0.5,1,2,4 --out $R/mt-$n.csv
done
for s in 2048 1024; do run ceil-$s $NEW bench --ceilings --frames 50 --irradiance-size $s --json $R/ceil-$s.json; done
echo "total t=$(( $(date +%s)-start ))" | tee -a $R/card.txt
for f in $R/tgt-*.txt $R/ss-*.txt $R/still-*.txt $R/bi-*.txt; do echo "$(basename $f) $(grep -E 'gaussian chain|blur' $f | sed 's/ \{2,\}/ /g' | cut -c1-40) $(grep -E 'frame GPU' $f | sed 's/ \{2,\}/ /g' | cut -c1-150)"; done
grep -H -E "chain|downsample" $R/steps-*.txt | sed 's/ \{2,\}/ /g'
grep -h -E "energy-weighted" $R/mp-*.txt $R/mpss-*.txt
grep -h -E "Rgba16Float storage texture|word|storage buffer " $R/ceil-*.txt
[ -n "${NO_TAR:-}" ] || tar czf $OUT/all.tar.gz -C $OUT r
