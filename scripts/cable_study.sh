#!/usr/bin/env bash
# Where the cable starts to matter for tracking (docs/model.md §2d, "What it changes"): the
# paper's scenario under computed torque on the cable-driven device of data/cable.json, its cable
# as a torsional stiffness k from 3 to 1e5 N*m/rad, the encoder on the arm or on the motor
# (examples/cable-tracking.json, 34 runs), beside the same device with an ideal gear (no cable,
# the rotor as armature). Prints the settled error (after 2 s, the true platform's) per k and
# side and draws docs/figures/cable-tracking.png.
#   bash scripts/cable_study.sh [PATH/TO/delta-sim]      (after a release build; needs jq, gnuplot)
set -euo pipefail
cd "$(dirname "$0")/.."
exe=${1:-build/release/apps/delta-sim}
out=out/cable-study
rm -rf "$out"
mkdir -p "$out" docs/figures
"$exe" sweep examples/cable-tracking.json --out "$out/sweep" --quiet
"$exe" run data/cable.json --set plant.transmission=null --out "$out/gear" --quiet
gear_rms=$(jq '.tracking_error_m.settled_rms * 1000' "$out/gear/summary.json")
gear_max=$(jq '.tracking_error_m.settled_max * 1000' "$out/gear/summary.json")
# results.csv -> "side k status settled_rms_mm settled_max_mm"
awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) c[$i] = i; next } {
  print $c["sensors.encoder_side"], $c["plant.transmission.stiffness"], $2, $c["settled_rms_m"] * 1000, $c["settled_max_m"] * 1000 }' \
  "$out/sweep/results.csv" > "$out/tracking.dat"
printf "ideal gear: settled rms %.4f mm, max %.4f mm\n" "$gear_rms" "$gear_max"
echo "k[N*m/rad]  arm encoder: rms [mm]  max [mm]   motor encoder: rms [mm]  max [mm]"
awk '$1 == "joint" { a[$2] = ($3 == "ok" ? sprintf("%-22.4f %-10.4f", $4, $5) : sprintf("%-33s", "run failed (" $3 ")")) }
     $1 == "motor" { m[$2] = ($3 == "ok" ? sprintf("%-24.4f %.4f", $4, $5) : "run failed (" $3 ")"); k[$2] = 1 }
     END { for (x in k) printf "%-11s %s %s\n", x, a[x], m[x] }' "$out/tracking.dat" | sort -g

# The lost runs are drawn at the top of the axis.
top=40
gnuplot <<GNUPLOT
set terminal pngcairo size 1200,560 font "DejaVu Sans,11"
set output "docs/figures/cable-tracking.png"
set multiplot layout 1,2 title "Paper scenario, computed torque (K_p = 1900, K_d = 10, 1 ms), on the cable-driven device of data/cable.json (cable damping 0.1 N·m·s/rad)"
set grid
set logscale xy
set xrange [2:1.5e5]
set format x "10^{%T}"
set format y "%g"
set yrange [0.3:$top]
set xlabel "cable stiffness k [N·m/rad, at the joint]"
set key top right spacing 1.1 box opaque
set title "Settled error (rms after 2 s)"
set ylabel "|X − X_d| rms [mm]"
plot "$out/tracking.dat" using (stringcolumn(1) eq "joint" && stringcolumn(3) eq "ok" ? \$2 : 1/0):4 with linespoints lw 2 pt 7 lc rgb "#1f77b4" title "encoder on the arm", \
     "" using (stringcolumn(1) eq "motor" && stringcolumn(3) eq "ok" ? \$2 : 1/0):4 with linespoints lw 2 pt 5 lc rgb "#d62728" title "encoder on the motor", \
     "" using (stringcolumn(1) eq "joint" && stringcolumn(3) ne "ok" ? \$2 : 1/0):($top * 0.9) with points pt 2 ps 2 lw 2 lc rgb "#1f77b4" title "encoder on the arm: run lost (unstable)", \
     $gear_rms with lines lw 1.5 dt 2 lc "black" title "ideal gear"
set title "Settled error (max after 2 s)"
set ylabel "|X − X_d| max [mm]"
plot "$out/tracking.dat" using (stringcolumn(1) eq "joint" && stringcolumn(3) eq "ok" ? \$2 : 1/0):5 with linespoints lw 2 pt 7 lc rgb "#1f77b4" title "encoder on the arm", \
     "" using (stringcolumn(1) eq "motor" && stringcolumn(3) eq "ok" ? \$2 : 1/0):5 with linespoints lw 2 pt 5 lc rgb "#d62728" title "encoder on the motor", \
     "" using (stringcolumn(1) eq "joint" && stringcolumn(3) ne "ok" ? \$2 : 1/0):($top * 0.9) with points pt 2 ps 2 lw 2 lc rgb "#1f77b4" title "encoder on the arm: run lost (unstable)", \
     $gear_max with lines lw 1.5 dt 2 lc "black" title "ideal gear", \
     3 with lines lw 1.5 dt 3 lc rgb "#7f7f7f" title "the paper's bound, 3 mm"
unset multiplot
GNUPLOT
echo "wrote docs/figures/cable-tracking.png"
