# Round 9: where the frame's CPU recording goes on the GPU's host: encode_probe (the built-in head,
# light turning, compute composite/shadow maps/visibility, 64² targets, each frame submitted and
# waited for) under perf, the main thread's samples by symbol.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null; done; ldconfig; export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
R=$OUT/r; mkdir -p $R; nvidia-smi --query-gpu=name,driver_version --format=csv | tail -1 | tee $R/card.txt; cat .gl/commit.txt | tee -a $R/card.txt
xz -dc .gl/encode_probe.xz > /tmp/encode_probe; chmod +x /tmp/encode_probe
P=$PWD/.gl/perf/perf; export LD_LIBRARY_PATH=$PWD/.gl/perf/lib
$P --version > $R/perf.txt 2>&1; cat /proc/sys/kernel/perf_event_paranoid >> $R/perf.txt 2>&1
SUBMIT=1 /tmp/encode_probe 600 > $R/e-plain.txt 2>&1
SUBMIT=1 $P record -F 20000 -o /tmp/p.data /tmp/encode_probe 2000 > $R/e-perf.txt 2>&1
PID=$($P report -i /tmp/p.data --sort pid --stdio 2>/dev/null | grep -m1 encode_probe | awk '{print $2}' | cut -d: -f1)
echo "pid $PID" >> $R/perf.txt
$P report -i /tmp/p.data --sort pid,tid --stdio 2>&1 | head -30 > $R/report-tid.txt
$P report -i /tmp/p.data --tid $PID --no-children --sort dso --stdio 2>&1 | head -40 > $R/report-dso.txt
$P report -i /tmp/p.data --tid $PID --no-children --sort dso,symbol --stdio 2>&1 | head -200 > $R/report-sym.txt
SUBMIT=1 $P record -F 10000 --call-graph dwarf,8192 -o /tmp/g.data /tmp/encode_probe 300 > $R/e-perfg.txt 2>&1
PID2=$($P report -i /tmp/g.data --sort pid --stdio 2>/dev/null | grep -m1 encode_probe | awk '{print $2}' | cut -d: -f1)
$P report -i /tmp/g.data --tid $PID2 --children --sort symbol --stdio -g none 2>&1 | head -250 > $R/report-children.txt
$P report -i /tmp/g.data --children --sort pid,symbol --stdio -g none 2>&1 | grep -m1 -B2 -A150 encode_probe > $R/report-children-all.txt
tail -n 2 $R/e-*.txt; head -30 $R/report-dso.txt; head -60 $R/report-sym.txt
tar czf $OUT/all.tar.gz -C $OUT r
