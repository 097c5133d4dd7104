# Soak on the H100 (compute paths: composite, shadow maps, visibility buffer; timestamps inside the pass): tests/soak.rs, both sizes.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null; done; ldconfig; export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
R=$OUT/r; mkdir -p $R; nvidia-smi --query-gpu=name,driver_version --format=csv | tail -1 | tee $R/card.txt; cat .gl/commit.txt | tee -a $R/card.txt
cp .gl/soak-test /tmp/soak-test; chmod +x /tmp/soak-test
cd /tmp && XDG_RUNTIME_DIR=/tmp /tmp/soak-test --include-ignored --nocapture --test-threads 1 2>&1 | grep -v XDG_RUNTIME | tee $R/soak.txt
