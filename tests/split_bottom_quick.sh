#!/usr/bin/env bash
# The split-bottom example end to end: `--quick` leaves the promised outputs, keeps total liquid
# constant to 1e-12 once liquid is added, and a run resumed from its mid-shear checkpoint ends
# bitwise identical to the uninterrupted run.
set -euo pipefail
exe=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$exe" --quick --checkpoint-interval 0.45 --output "$work/a" > "$work/a.log"
for f in particles.pvd particles_00000.vtp series.csv config.ini final.ckpt checkpoint.ckpt; do
  [[ -s "$work/a/$f" ]] || { echo "missing output $f"; exit 1; }
done
# Total liquid (column 9) in the rows after wetting: constant to 1e-12 relative.
awk -F, 'NR > 1 && $3 != "pour" { if (t0 == "") t0 = $9; d = ($9 - t0) / t0; if (d < 0) d = -d;
         if (d > m) m = d } END { printf "liquid drift %.3g\n", m; exit (t0 == "" || m > 1e-12) }' \
  "$work/a/series.csv"
cp -r "$work/a" "$work/b"
"$exe" --config "$work/b/config.ini" --resume --output "$work/b" > "$work/b.log"
grep -q "resumed at t = 0.45" "$work/b.log" || { echo "did not resume mid-shear"; cat "$work/b.log"; exit 1; }
cmp "$work/a/final.ckpt" "$work/b/final.ckpt"
cmp "$work/a/series.csv" "$work/b/series.csv"
echo "resumed run is bitwise identical"
