# Round 10: where the frame's CPU time goes on the H100's host: encode_probe3 (the bench's frame,
# the scan at the bench's sizes, every pass in compute) with renderer B recording the frame less
# one part (HACK bits: 1 tone map, 2 visibility raster, 4 shadow, 8 irradiance, 32 the chain's
# half-resolution steps, 64 the shadow's clears, 128 the shadow's rasterise dispatch; nosss: no
# chain), A the whole frame, interleaved; back to back and each submitted and waited for.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null; done; ldconfig; export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
R=$OUT/r; mkdir -p $R; nvidia-smi --query-gpu=name,driver_version --format=csv | tail -1 | tee $R/card.txt; cat .gl/commit.txt | tee -a $R/card.txt
xz -dc .gl/encode_probe3.xz > /tmp/p3; chmod +x /tmp/p3; export MODEL=.gl/lps
for h in 1 2 4 8 32 64 128 1035; do HACK=$h /tmp/p3 2000 > $R/h$h.txt 2>&1; SUBMIT=1 HACK=$h /tmp/p3 400 > $R/s$h.txt 2>&1; done
VARIANT=nosss /tmp/p3 2000 > $R/hnosss.txt 2>&1; SUBMIT=1 VARIANT=nosss /tmp/p3 400 > $R/snosss.txt 2>&1
NOTIMER=1 /tmp/p3 2000 > $R/hnotimer.txt 2>&1
for f in $R/h*.txt $R/s*.txt; do echo "$(basename $f): $(grep -E '^[AB]:' $f | sed 's/encode median/enc/; s/finish median/fin/' | tr '\n' ' ')"; done
