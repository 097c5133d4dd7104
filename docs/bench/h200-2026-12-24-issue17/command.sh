set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null; done; ldconfig; export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
R=$OUT/r; mkdir -p $R; nvidia-smi --query-gpu=name,driver_version --format=csv | tail -1 | tee $R/card.txt; cat .gl/commit.txt | tee -a $R/card.txt
start=$(date +%s)
FRAMES=${FRAMES:-150} SECTIONS="visibility fused shadows wide" timeout ${INNER:-500} bash scripts/gpu-bench.sh $R > $R/log.txt 2>&1; echo "rc=$? t=$(( $(date +%s)-start ))s" | tee -a $R/card.txt
grep -E "frame GPU|shadow depth|shadow tsm|gaussian chain|visibility  |energy-weighted" $R/visibility.txt $R/fused.txt $R/shadows.txt $R/wide.txt | sed 's/ \{2,\}/ /g' | head -90
tar czf $OUT/all.tar.gz -C $OUT r
