#!/usr/bin/env bash
# The virtual wall's Z-width against the sampled-data passivity condition (docs/haptics.md,
# "Z-width"): two sweeps of data/wall.json (a hand pushes 15 mm into the wall and back), then
# docs/figures/zwidth.png:
#   left,  K against B at 1 kHz (examples/wall-zwidth.json, 13 x 24 runs);
#   right, K against the control period T with B = 0 (examples/wall-rate.json, 3 x 48 runs);
# each run marked passive or not (the device gave the hand no net energy over the contact) and
# stable or not (rebounds stop in the push's first half), with Colgate and Schenkel's line
# b > K T / 2 + |B| drawn over it (b: the joints' viscous friction felt at the wall, from a run's
# summary). Also prints, per period, the largest passive K against the line's, and draws
# docs/figures/wall-contact.png: the contact of K = 1000 N/m (passive) and 5000 N/m (buzzing).
#   bash scripts/zwidth_study.sh [PATH/TO/delta-sim]      (after a release build; needs jq, gnuplot)
set -euo pipefail
cd "$(dirname "$0")/.."
exe=${1:-build/release/apps/delta-sim}
out=out/zwidth
rm -rf "$out"
mkdir -p "$out" docs/figures
"$exe" sweep examples/wall-zwidth.json --out "$out/map" --quiet
"$exe" sweep examples/wall-rate.json --out "$out/rate" --quiet
b=$(jq '.contact.handle_damping_Ns_per_m' "$out/map/run-0000/summary.json")
# One passive wall and one that buzzes, side by side: docs/figures/wall-contact.png.
"$exe" run data/wall.json --out "$out/K1000" --quiet
"$exe" run data/wall.json --set controller.wall.stiffness=5000 --out "$out/K5000" --quiet
"$exe" plot "$out/K1000" "$out/K5000" --out "$out/contact" --size 900x675 --quiet
cp "$out/contact/fig9-contact.png" docs/figures/wall-contact.png

# results.csv -> "x y passive stable" for two named columns (the swept parameters).
columns() {  # FILE X-COLUMN Y-COLUMN
  awk -F, -v xname="$2" -v yname="$3" 'NR == 1 { for (i = 1; i <= NF; ++i) c[$i] = i; next }
    $2 == "ok" { print $c[xname], $c[yname], $c["passive"], $c["stable"] }' "$1"
}
columns "$out/map/results.csv" controller.wall.damping controller.wall.stiffness > "$out/map.dat"
columns "$out/rate/results.csv" controller.period controller.wall.stiffness > "$out/rate.dat"

echo "handle damping b = $b N*s/m (the joints' viscous friction at the wall's point, along its normal)"
echo "period_s  largest_passive_K  colgate_K  ratio"
awk -v b="$b" '$3 == 1 { if ($2 > k[$1]) k[$1] = $2 } END {
  for (t in k) printf "%-9s %-18g %-10.1f %.3f\n", t, k[t], 2 * b / t, k[t] / (2 * b / t) }' "$out/rate.dat" | sort -g

gnuplot <<GNUPLOT
set terminal pngcairo size 1200,640 font "DejaVu Sans,11"
set output "docs/figures/zwidth.png"
set multiplot layout 1,2 title "Virtual wall on the paper's device, hand pushing 15 mm in and back (b = $(printf %.3f "$b") N·s/m at the handle from joint friction)"
set grid
set key below horizontal maxcols 2 width -2 spacing 1.1
set title "Z-width at T = 1 ms: each run passive or not"
set xlabel "wall damping B [N·s/m]"
set ylabel "wall stiffness K [N/m]"
set xrange [-1.15:2.15]
set yrange [0:6400]
b = $b
T = 0.001
colgate(B) = 2 * (b - abs(B)) / T > 0 ? 2 * (b - abs(B)) / T : 0
balance(B) = B >= 0 ? 2 * (b + B) / T : 1/0
plot "$out/map.dat" using (\$3 == 1 && \$4 == 1 ? \$1 : 1/0):2 with points pt 7 ps 1.0 lc rgb "#2ca02c" title "passive, stable", \
     "" using (\$3 == 1 && \$4 == 0 ? \$1 : 1/0):2 with points pt 6 ps 1.0 lc rgb "#2ca02c" title "passive, rebounds late", \
     "" using (\$3 == 0 && \$4 == 1 ? \$1 : 1/0):2 with points pt 9 ps 1.1 lc rgb "#ff7f0e" title "generates energy, settles", \
     "" using (\$3 == 0 && \$4 == 0 ? \$1 : 1/0):2 with points pt 2 ps 1.0 lc rgb "#d62728" title "generates energy, keeps bouncing", \
     colgate(x) with lines lw 2.5 lc "black" title "Colgate–Schenkel: b = K T/2 + |B|", \
     balance(x) with lines lw 2 dt 2 lc "black" title "low-frequency balance, B > 0: b + B = K T/2"
set title "Passivity against the control period, B = 0"
set xlabel "control period T [ms]"
set ylabel "wall stiffness K [N/m]"
set logscale x
set xrange [0.4:2.5]
set xtics (0.5, 1, 2)
set yrange [0:12500]
plot "$out/rate.dat" using (\$3 == 1 && \$4 == 1 ? \$1 * 1000 : 1/0):2 with points pt 7 ps 0.9 lc rgb "#2ca02c" title "passive, stable", \
     "" using (\$3 == 1 && \$4 == 0 ? \$1 * 1000 : 1/0):2 with points pt 6 ps 0.9 lc rgb "#2ca02c" title "passive, rebounds late", \
     "" using (\$3 == 0 && \$4 == 1 ? \$1 * 1000 : 1/0):2 with points pt 9 ps 1.0 lc rgb "#ff7f0e" title "generates energy, settles", \
     "" using (\$3 == 0 && \$4 == 0 ? \$1 * 1000 : 1/0):2 with points pt 2 ps 0.9 lc rgb "#d62728" title "generates energy, keeps bouncing", \
     2 * b / (x / 1000) with lines lw 2.5 lc "black" title "Colgate–Schenkel: K = 2 b / T"
unset multiplot
GNUPLOT
echo "wrote docs/figures/zwidth.png"
