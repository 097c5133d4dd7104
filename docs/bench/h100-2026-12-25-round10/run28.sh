# Round 10, the CPU side on the H100's host: wgpu's cost a dispatch by what it binds (texprobe),
# the bench's frame recorded by encode_probe2 (the scan, every pass in compute; A/B renderers
# interleaved: none, the chain off, screen space), and the bench itself for its CPU figure.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null; done; ldconfig; export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
R=$OUT/r; mkdir -p $R; nvidia-smi --query-gpu=name,driver_version --format=csv | tail -1 | tee $R/card.txt; cat .gl/commit.txt | tee -a $R/card.txt; lscpu | grep -E "Model name|MHz" | tee -a $R/card.txt
for b in encode_probe2 texprobe dermis-new; do xz -dc .gl/$b.xz > /tmp/$b; chmod +x /tmp/$b; done
L=.gl/lps; export MODEL=$L
/tmp/texprobe 20 > $R/texprobe.txt 2>&1
for v in none nosss ssss; do VARIANT=$v /tmp/encode_probe2 2000 > $R/probe-$v.txt 2>&1; SUBMIT=1 VARIANT=$v /tmp/encode_probe2 500 > $R/probe-submit-$v.txt 2>&1; done
LPS=(--model $L/LeePerrySmith.glb --albedo $L/Map-COL.jpg --normal-map $L/Infinite-Level_02_Tangent_SmoothUV.jpg --specular-map $L/Map-SPEC.jpg --flip-v --mm-per-unit 50.35)
/tmp/dermis-new bench "${LPS[@]}" --width 1920 --height 1080 --irradiance-size 2048 --aa none --env none --frames 200 > $R/bench-tgt.txt 2>&1
/tmp/dermis-new bench "${LPS[@]}" --width 1920 --height 1080 --irradiance-size 2048 --aa none --env none --frames 200 --method ssss > $R/bench-ss.txt 2>&1
cat $R/texprobe.txt; tail -n 2 $R/probe-*.txt; grep -h "frame GPU" $R/bench-*.txt
