#!/bin/sh
# Regenerate the AUTO-07p reference data of this folder.
#
#   sh run.sh [RUN ...]     (default: every run in RUNS, in order)
#
# Needs the Debian packages auto-07p and gfortran; the starting orbits starts/*.dat.gz
# are committed (make_start.py --all rewrites them, with numpy/scipy). AUTO runs in
# ./build (scratch, not committed); its b. and d. files are copied, gzipped, to raw/
# (s. files only for the runs listed in S_KEEP),
# its screen output to raw/<run>.log and the wall time of each run to raw/times.txt.
# Then parse_auto.py writes parsed/. Plain /bin/sh + AUTO's compiled library: no
# AUTO python (which breaks with numpy 2).
set -e
HERE=$(cd "$(dirname "$0")" && pwd)
AUTO_DIR=${AUTO_DIR:-/usr/lib/auto-07p}
B="$HERE/build"
mkdir -p "$B" "$HERE/raw"
cp "$HERE/sleigh.f90" "$HERE"/c.* "$B/"
for f in "$HERE"/starts/*.dat.gz; do gzip -dc "$f" > "$B/$(basename "$f" .gz)"; done
cd "$B"
# compile as AUTO's cmds.make does (FFLAGS of the Debian build)
gfortran -g -O2 -fPIC -std=legacy -fopenmp -c sleigh.f90 -o sleigh.o
gfortran -g -O2 -fopenmp sleigh.o "$AUTO_DIR"/lib/*.o -o sleigh.exe
RUNS=${*:-$(cat "$HERE/RUNS")}
for r in $RUNS; do
    s=$(date +%s.%N)
    OMP_NUM_THREADS=1 ./sleigh.exe < "c.$r" > "$r.log" 2>&1
    e=$(date +%s.%N)
    t=$(awk "BEGIN{printf \"%.3f\", $e - $s}")
    npts=$(grep -cE '^ +-?[0-9]+ +-?[0-9]+ +-?[0-9]+ +[0-9]+ ' "b.$r" || true)
    echo "$r wall_s=$t points=$npts" | tee -a "$HERE/raw/times.txt"
    grep -E '^ +[0-9]+ +[0-9]+ +(BP|LP|PD|TR|EP|UZ|MX) ' "$r.log" || true
    for f in b d; do gzip -9 -n -c "$f.$r" > "$HERE/raw/$f.$r.gz"; done
    # solution files (orbits at the labels) only for the runs that end at a BP, to stay small
    if grep -qx "$r" "$HERE/S_KEEP"; then gzip -9 -n -c "s.$r" > "$HERE/raw/s.$r.gz"; fi
    cp "$r.log" "$HERE/raw/$r.log"
done
cd "$HERE"
python3 parse_auto.py
