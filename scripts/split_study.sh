#!/usr/bin/env bash
# How the rigid plant's effective rod splits depend on the motion (docs/identification.md, "The
# split depends on the motion"): the paper's scenario (rigid plant, computed torque, sinusoid
# y = A sin(2 pi f t + 90 deg), z = A sin(2 pi 2f t)) at 3 amplitudes A and 4 frequencies f, each
# run for 6 s and identified from t = 2 s (after the start-up transient), then all 12 logs
# identified together. Writes out/split-study/splits.csv and docs/figures/split-study.png.
#   bash scripts/split_study.sh [PATH/TO/delta-sim]      (after a release build; needs jq, gnuplot)
set -euo pipefail
cd "$(dirname "$0")/.."
exe=${1:-build/release/apps/delta-sim}
out=out/split-study
mkdir -p "$out" docs/figures
logs=()
echo "amplitude_m,frequency_hz,alpha,alpha_ci95,alpha_I,alpha_I_ci95,alpha_G,alpha_G_ci95,condition_number" > "$out/splits.csv"
for amplitude in 0.04 0.06 0.08; do
  for frequency in 0.25 0.5 0.75 1.0; do
    run="$out/A$amplitude-f$frequency"
    "$exe" run data/paper.json --quiet --out "$run" --set duration=6 \
      --set "trajectory.amplitude=[0,$amplitude,$amplitude]" \
      --set "trajectory.frequency_hz=[0,$frequency,$(echo "2 * $frequency" | bc -l | sed "s/^\./0./")]"
    "$exe" identify "$run/log.csv" --from 2 --quiet --out "$run/identify.json"
    logs+=("$run/log.csv")
    jq -r --arg a "$amplitude" --arg f "$frequency" '.rod_split as $s |
      [$a, $f, $s.joint.value, ($s.joint.ci95[1] - $s.joint.value), $s.inertial.value,
       ($s.inertial.ci95[1] - $s.inertial.value), $s.gravity.value, ($s.gravity.ci95[1] - $s.gravity.value),
       .condition_number] | @csv' "$run/identify.json" >> "$out/splits.csv"
  done
done
column -s, -t "$out/splits.csv"
# All twelve together: is each split the same on every motion?
"$exe" identify "${logs[@]}" --from 2 --config data/paper.json --out "$out/pooled.json" | grep -E "across|Pooled"

gnuplot <<GNUPLOT
set terminal pngcairo size 1000,480 font "DejaVu Sans,11"
set output "docs/figures/split-study.png"
set datafile separator ","
set multiplot layout 1,2 title "Effective rod splits of the rigid plant against the motion (paper's sinusoid, fit from t = 2 s, 95 % intervals)"
set xlabel "frequency f of the y motion [Hz] (z moves at 2f)"
set grid
set xrange [0.15:1.1]
set title "inertial split α_I"
set ylabel "α_I"
set yrange [0.65:0.79]
set key at graph 0.97, graph 0.43 right top
plot for [a in "0.04 0.06 0.08"] "$out/splits.csv" using (\$1 == a + 0 ? \$2 : 1/0):5:6 with yerrorlines lw 2 pt 7 title sprintf("A = %.0f mm", a * 1000), \
     2.0/3 with lines dt 2 lc "black" title "the paper's 2/3"
set title "gravity split α_G"
set ylabel "α_G"
set yrange [0.47:0.503]
set key default
set key left bottom
plot for [a in "0.04 0.06 0.08"] "$out/splits.csv" using (\$1 == a + 0 ? \$2 : 1/0):7:8 with yerrorlines lw 2 pt 7 title sprintf("A = %.0f mm", a * 1000), \
     0.5 with lines dt 2 lc "black" title "rod centre of mass 1/2"
unset multiplot
GNUPLOT
echo "wrote $out/splits.csv and docs/figures/split-study.png"
