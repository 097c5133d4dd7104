# Round 9, the card: run25.sh (the strided default against b02dfb7, both methods, steps,
# images, measure-*), then the CPU side: wgpu alone (passprobe: N trivial dispatches as N passes or
# one, with 0/5/20 write_buffer calls) and the frame's recording (encode_probe: back to back, and
# submitted and waited for).
set -u
NO_TAR=1 bash .gl/run25.sh
R=$OUT/r
xz -dc .gl/passprobe.xz > /tmp/passprobe; xz -dc .gl/encode_probe.xz > /tmp/encode_probe; chmod +x /tmp/passprobe /tmp/encode_probe
for n in 21 13; do /tmp/passprobe $n > $R/passprobe-$n.txt 2>&1; done
/tmp/encode_probe 1000 > $R/encode-warm.txt 2>&1; SUBMIT=1 /tmp/encode_probe 600 > $R/encode-submit.txt 2>&1; SUBMIT=1 SCOPE=1 /tmp/encode_probe 600 > $R/encode-scope.txt 2>&1
tail -n 8 $R/passprobe-*.txt; tail -n 1 $R/encode-*.txt
tar czf $OUT/all.tar.gz -C $OUT r
