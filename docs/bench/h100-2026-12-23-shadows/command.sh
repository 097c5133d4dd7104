set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null; done; ldconfig; export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
R=$OUT/r; mkdir -p $R; nvidia-smi --query-gpu=name,driver_version --format=csv > $R/gpu.txt
git log --oneline -1 > $R/commit.txt 2>/dev/null || true
( while sleep 60; do tar czf $OUT/all.tar.gz -C $OUT r 2>/dev/null; done ) &
SECTIONS=shadows FRAMES=${FRAMES:-200} bash scripts/gpu-bench.sh $R > $R/log.txt 2>&1
tar czf $OUT/all.tar.gz -C $OUT r
grep -h "frame GPU\|shadow\|—" $R/shadows.txt | head -60
