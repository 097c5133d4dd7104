# Round 10, fifth call: the images and measurements of e97c63a (dermis-new) against 2456782 (dermis-base), byte for byte.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null; done; ldconfig; export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
R=$OUT/r; mkdir -p $R; nvidia-smi --query-gpu=name,driver_version --format=csv | tail -1 | tee $R/card.txt; cat .gl/commit.txt | tee -a $R/card.txt
for b in base new; do xz -dc .gl/dermis-$b.xz > /tmp/dermis-$b; chmod +x /tmp/dermis-$b; done
L=.gl/lps
LPS=(--model $L/LeePerrySmith.glb --albedo $L/Map-COL.jpg --normal-map $L/Infinite-Level_02_Tangent_SmoothUV.jpg --specular-map $L/Map-SPEC.jpg --flip-v --mm-per-unit 50.35)
for n in base new; do
  /tmp/dermis-$n render "${LPS[@]}" --width 1920 --height 1080 --method ssss --out /tmp/imgss-$n.png > $R/imgss-$n.txt 2>&1
  /tmp/dermis-$n render "${LPS[@]}" --width 960 --height 540 --out /tmp/img-$n.png > $R/img-$n.txt 2>&1
  /tmp/dermis-$n render --width 960 --height 540 --out /tmp/imgb-$n.png > $R/imgb-$n.txt 2>&1
  /tmp/dermis-$n render --width 960 --height 540 --env studio --background env --method ssss --out /tmp/imge-$n.png > $R/imge-$n.txt 2>&1
  /tmp/dermis-$n measure-profile --out $R/mp-$n.csv > $R/mp-$n.txt 2>&1
  /tmp/dermis-$n measure-profile --method ssss --out $R/mpss-$n.csv > $R/mpss-$n.txt 2>&1
  /tmp/dermis-$n measure-transmission --thickness 0.5,1,2,4 --out $R/mt-$n.csv > $R/mt-$n.txt 2>&1
done
for i in imgss img imgb imge; do cmp /tmp/$i-base.png /tmp/$i-new.png && echo "$i identical" || echo "$i DIFFERS"; done | tee $R/cmp.txt
for m in mp mpss mt; do cmp $R/$m-base.csv $R/$m-new.csv && echo "$m identical" || echo "$m DIFFERS"; done | tee -a $R/cmp.txt
tail -n 3 $R/imge-new.txt
