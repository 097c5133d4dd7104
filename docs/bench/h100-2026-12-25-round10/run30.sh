# Round 10: the frame's finish() under perf on the H100's host (probe-base: the scan, every pass
# in compute, recorded back to back), stacks folded under finish(); then probe-base against
# probe-mask (the compute rasteriser binding the mask groups) alternated.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null; done; ldconfig; export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
R=$OUT/r; mkdir -p $R; nvidia-smi --query-gpu=name,driver_version --format=csv | tail -1 | tee $R/card.txt
for b in base mask; do xz -dc .gl/probe-$b.xz > /tmp/probe-$b; chmod +x /tmp/probe-$b; done
export MODEL=.gl/lps
for i in 1 2 3; do for b in base mask; do echo "$b $(/tmp/probe-$b 2000 2>&1 | head -1)"; done; done | tee $R/mask.txt
P=$PWD/.gl/perf/perf; export LD_LIBRARY_PATH=$PWD/.gl/perf/lib
$P record -e cpu-clock -F 10000 -g --call-graph dwarf,16384 -o /tmp/g.data /tmp/probe-base 3000 > $R/perf-run.txt 2>&1
$P script -i /tmp/g.data -F ip,sym > /tmp/stacks.txt 2>/dev/null
which python3 > $R/py.txt 2>&1
if which python3 >/dev/null; then python3 .gl/fold.py "CommandEncoder::finish" > $R/fold-finish.txt 2>&1; python3 .gl/fold2.py "CommandEncoder::finish" > $R/fold2-finish.txt 2>&1; python3 .gl/fold.py "encode_frame" > $R/fold-encode.txt 2>&1;
else xz -T8 -c /tmp/stacks.txt > $R/stacks.txt.xz; fi
ls -la $R; head -40 $R/fold-finish.txt; head -60 $R/fold2-finish.txt
