#!/usr/bin/env bash
# The virtual wall's Z-width (docs/haptics.md, "Z-width"): two sweeps of data/wall.json (a hand
# pushes 15 mm into the wall, holds 2 s and lets go), then docs/figures/zwidth.png:
#   left,  K against B at 1 kHz (examples/wall-zwidth.json, 13 x 44 runs);
#   right, K against the control period T with B = 0 (examples/wall-rate.json, 3 x 56 runs);
# each run marked by what it did: whether it generated net energy over the contact
# (generated_net_energy) and whether its contact stopped oscillating late in the hold (stable).
# Over them: Colgate and Schenkel's passivity line b = K T / 2 + |B| (b: the joints' viscous
# friction felt at the wall, from a run's summary) and the linearised contact's stability limit
# (stability_limit_N_per_m, per B or T from results.csv). Prints, per period, the largest K that
# generated no net energy and the largest stable K against the two lines, and draws
# docs/figures/wall-contact.png: K = 1000 (passive), 5000 (settles) and 8000 N/m (keeps bouncing).
# With the cable (docs/haptics.md, "With the cable"): examples/wall-cable-zwidth.json sweeps the
# cable's stiffness k for an encoder on the arm and on the motor (data/wall-cable.json), each
# run's stability_limit_N_per_m the two-mass linearised contact's; at eight k of each, the
# largest stable K is found again from runs alone, by bisection on resting-contact runs (the
# handle starts in the wall, so it rings about its rest without an impact), and the two are
# printed side by side and drawn in docs/figures/zwidth-cable.png.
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
# Three walls side by side: docs/figures/wall-contact.png.
"$exe" run data/wall.json --out "$out/K1000" --quiet
"$exe" run data/wall.json --set controller.wall.stiffness=5000 --out "$out/K5000" --quiet
"$exe" run data/wall.json --set controller.wall.stiffness=8000 --out "$out/K8000" --quiet
"$exe" plot "$out/K1000" "$out/K5000" "$out/K8000" --out "$out/contact" --size 900x675 --quiet
cp "$out/contact/fig9-contact.png" docs/figures/wall-contact.png

# results.csv -> "x y generated_net_energy stable stability_limit" for two named columns (the
# swept parameters); an unjudged run's stable is -1.
columns() {  # FILE X-COLUMN Y-COLUMN
  awk -F, -v xname="$2" -v yname="$3" 'NR == 1 { for (i = 1; i <= NF; ++i) c[$i] = i; next }
    $2 == "ok" { s = $c["stable"]; print $c[xname], $c[yname], $c["generated_net_energy"], (s == "" ? -1 : s), $c["stability_limit_N_per_m"] }' "$1"
}
columns "$out/map/results.csv" controller.wall.damping controller.wall.stiffness > "$out/map.dat"
columns "$out/rate/results.csv" controller.period controller.wall.stiffness > "$out/rate.dat"
# One line per B (or T): its linearised stability limit.
awk '!seen[$1]++ { print $1, $5 }' "$out/map.dat" | sort -g > "$out/map-limit.dat"
awk '!seen[$1]++ { print $1, $5 }' "$out/rate.dat" | sort -g > "$out/rate-limit.dat"
unjudged=$(awk '$4 == -1' "$out/map.dat" "$out/rate.dat" | wc -l)

echo "handle damping b = $b N*s/m (the joints' viscous friction at the wall's point, along its normal)"
echo "runs whose stability could not be judged: $unjudged"
echo "period_s  no_net_energy_up_to_K  colgate_K  ratio   stable_up_to_K  linearised_K  ratio"
awk -v b="$b" '$3 == 0 && $2 > e[$1] { e[$1] = $2 } $4 == 1 && $2 > s[$1] { s[$1] = $2 } { l[$1] = $5 } END {
  for (t in l) printf "%-9s %-22g %-10.1f %-7.3f %-15g %-13.1f %.3f\n", t, e[t], 2 * b / t, e[t] / (2 * b / t), s[t], l[t], s[t] / l[t] }' \
  "$out/rate.dat" | sort -g

gnuplot <<GNUPLOT
set terminal pngcairo size 1200,680 font "DejaVu Sans,11"
set output "docs/figures/zwidth.png"
set multiplot layout 1,2 title "Virtual wall on the paper's device, a hand pushing 15 mm in, holding 2 s, letting go (b = $(printf %.3f "$b") N·s/m at the handle from joint friction)"
set grid
set key below horizontal maxcols 2 width -4 spacing 1.1
set title "Z-width at T = 1 ms"
set xlabel "wall damping B [N·s/m]"
set ylabel "wall stiffness K [N/m]"
set xrange [-1.15:2.15]
set yrange [0:11500]
b = $b
T = 0.001
colgate(B) = 2 * (b - abs(B)) / T > 0 ? 2 * (b - abs(B)) / T : 0
balance(B) = B >= 0 ? 2 * (b + B) / T : 1/0
plot "$out/map.dat" using (\$3 == 0 && \$4 == 1 ? \$1 : 1/0):2 with points pt 7 ps 0.8 lc rgb "#2ca02c" title "run: no net energy, stable", \
     "" using (\$3 == 1 && \$4 == 1 ? \$1 : 1/0):2 with points pt 9 ps 0.9 lc rgb "#ff7f0e" title "run: net energy, stable", \
     "" using (\$3 == 0 && \$4 == 0 ? \$1 : 1/0):2 with points pt 6 ps 0.8 lc rgb "#2ca02c" title "run: no net energy, kept oscillating", \
     "" using (\$3 == 1 && \$4 == 0 ? \$1 : 1/0):2 with points pt 2 ps 0.8 lc rgb "#d62728" title "run: net energy, kept oscillating", \
     colgate(x) with lines lw 2.5 lc "black" title "passive below: Colgate–Schenkel b = K T/2 + |B|", \
     "$out/map-limit.dat" using 1:2 with lines lw 2.5 dt 2 lc rgb "#1f77b4" title "stable below: linearised contact", \
     balance(x) with lines lw 1.5 dt 3 lc rgb "#7f7f7f" title "a slow push's energy balance, B > 0: b + B = K T/2"
set title "Against the control period, B = 0"
set xlabel "control period T [ms]"
set ylabel "wall stiffness K [N/m]"
set logscale x
set xrange [0.4:2.5]
set xtics (0.5, 1, 2)
set yrange [0:14500]
plot "$out/rate.dat" using (\$3 == 0 && \$4 == 1 ? \$1 * 1000 : 1/0):2 with points pt 7 ps 0.8 lc rgb "#2ca02c" title "run: no net energy, stable", \
     "" using (\$3 == 1 && \$4 == 1 ? \$1 * 1000 : 1/0):2 with points pt 9 ps 0.9 lc rgb "#ff7f0e" title "run: net energy, stable", \
     "" using (\$3 == 0 && \$4 == 0 ? \$1 * 1000 : 1/0):2 with points pt 6 ps 0.8 lc rgb "#2ca02c" title "run: no net energy, kept oscillating", \
     "" using (\$3 == 1 && \$4 == 0 ? \$1 * 1000 : 1/0):2 with points pt 2 ps 0.8 lc rgb "#d62728" title "run: net energy, kept oscillating", \
     2 * b / (x / 1000) with lines lw 2.5 lc "black" title "passive below: Colgate–Schenkel K = 2 b / T", \
     "$out/rate-limit.dat" using (\$1 * 1000):2 with linespoints lw 2.5 dt 2 pt 4 lc rgb "#1f77b4" title "stable below: linearised contact"
unset multiplot
GNUPLOT
echo "wrote docs/figures/zwidth.png"

# --- With the cable ---------------------------------------------------------------------------
"$exe" sweep examples/wall-cable-zwidth.json --out "$out/cable" --quiet
awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) c[$i] = i; next } $2 == "ok" {
  print $c["sensors.encoder_side"], $c["plant.transmission.stiffness"], $c["stability_limit_N_per_m"] }' \
  "$out/cable/results.csv" > "$out/cable-limit.dat"
# The ideal gear (no cable, the rotor as armature) and the cable's stiffness at the wall per
# N*m/rad of k (it is linear in k at a pose).
"$exe" run data/wall-cable.json --set plant.transmission=null --out "$out/gear" --quiet
gear=$(jq '.contact.stability_limit_N_per_m' "$out/gear/summary.json")
colgate=$(jq '.contact.colgate_stiffness_limit_N_per_m' "$out/gear/summary.json")
shipped=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) c[$i] = i; next }
  $c["plant.transmission.stiffness"] == 12500 { print $1; exit }' "$out/cable/results.csv")
per_k=$(jq '.contact.cable_stiffness_N_per_m / 12500' "$out/cable/$shipped/summary.json")

# Stable or not, from a run alone: the hand 15 mm into the wall and still, the handle starting
# 0.2 mm in, 6 s; the verdict is judged on the last 3 s.
resting=(--set 'trajectory={"type": "point_to_point", "points": [[0.225, 0, 0], [0.225, 0, 0]], "durations": [6], "start_time": 0}'
         --set 'initial.position=[0.2102, 0, 0]' --set duration=6 --set metrics.settle_time=5.9)
stable_at() {  # SIDE k K -> prints true / false / null
  "$exe" run data/wall-cable.json --set "sensors.encoder_side=\"$1\"" --set "plant.transmission.stiffness=$2" \
    --set "controller.wall.stiffness=$3" "${resting[@]}" --out "$out/rest" --quiet
  jq '.contact.stable' "$out/rest/summary.json"
}
: > "$out/cable-runs.dat"
echo
echo "with the cable (data/wall-cable.json, B = 0, T = 1 ms): the largest stable K [N/m]"
printf "ideal gear: linearised %.1f; Colgate's passivity line %.1f; the cable at the wall: %.2f N/m per N*m/rad of k\n" \
  "$gear" "$colgate" "$per_k"
echo "encoder  k[N*m/rad]  linearised_K  runs_stable_up_to  runs_unstable_from  ratio"
for side in joint motor; do
  for k in 10 30 100 200 300 1000 12500 100000; do
    limit=$(awk -v s="$side" -v k="$k" '$1 == s && $2 == k { print $3 }' "$out/cable-limit.dat")
    low=$(awk -v l="$limit" 'BEGIN { print 0.8 * l }') high=$(awk -v l="$limit" 'BEGIN { print 1.25 * l }')
    if [[ $(stable_at "$side" "$k" "$low") != true || $(stable_at "$side" "$k" "$high") != false ]]; then
      echo "$side $k: the runs do not bracket the linearised limit $limit between 0.8 and 1.25 of it" >&2
      exit 1
    fi
    for _ in 1 2 3 4 5 6 7; do  # to 0.5 % of K
      middle=$(awk -v a="$low" -v b="$high" 'BEGIN { printf "%.6g", sqrt(a * b) }')
      if [[ $(stable_at "$side" "$k" "$middle") == true ]]; then low=$middle; else high=$middle; fi
    done
    echo "$side $k $limit $low $high" >> "$out/cable-runs.dat"
    printf "%-8s %-11g %-13.1f %-18.1f %-19.1f %.3f\n" "$side" "$k" "$limit" "$low" "$high" \
      "$(awk -v a="$low" -v b="$high" -v l="$limit" 'BEGIN { print sqrt(a * b) / l }')"
  done
done

gnuplot <<GNUPLOT
set terminal pngcairo size 1300,600 font "DejaVu Sans,11"
set output "docs/figures/zwidth-cable.png"
set multiplot layout 1,2 title "Virtual wall on the cable-driven device (data/wall-cable.json: rotor 8e-4 kg·m² at the joint, cable damping 0.1 N·m·s/rad, B = 0, T = 1 ms)"
set grid
set logscale x
set xrange [8:1.3e6]
set format x "10^{%T}"
set xlabel "cable stiffness k [N·m/rad, at the joint]"
set key at graph 0.98, graph 0.98 right top spacing 1.1 box opaque
set title "Largest stable wall stiffness"
set ylabel "wall stiffness K [N/m]"
set yrange [0:52000]
plot "$out/cable-limit.dat" using (stringcolumn(1) eq "joint" ? \$2 : 1/0):3 with lines lw 2.5 lc rgb "#1f77b4" title "encoder on the arm: two-mass linearised contact", \
     "$out/cable-runs.dat" using (stringcolumn(1) eq "joint" ? \$2 : 1/0):(sqrt(\$4 * \$5)) with points pt 7 ps 1.2 lc rgb "#1f77b4" title "encoder on the arm: runs (bisection, 0.5 %)", \
     "$out/cable-limit.dat" using (stringcolumn(1) eq "motor" ? \$2 : 1/0):3 with lines lw 2.5 lc rgb "#d62728" title "encoder on the motor: two-mass linearised contact", \
     "$out/cable-runs.dat" using (stringcolumn(1) eq "motor" ? \$2 : 1/0):(sqrt(\$4 * \$5)) with points pt 5 ps 1.1 lc rgb "#d62728" title "encoder on the motor: runs (bisection, 0.5 %)", \
     $gear with lines lw 1.5 dt 2 lc "black" title "ideal gear (no cable): linearised", \
     $colgate with lines lw 1.5 dt 3 lc rgb "#7f7f7f" title "ideal gear: passive below (Colgate–Schenkel)"
set title "What the hand feels of that wall (static)"
set ylabel "felt stiffness [N/m]"
set logscale y
set yrange [500:6e5]
set format y "%g"
set key at graph 0.98, graph 0.98 right top box opaque
felt(K, k) = 1 / (1 / K + 1 / ($per_k * k))
plot "$out/cable-limit.dat" using (stringcolumn(1) eq "joint" ? \$2 : 1/0):3 with lines lw 2.5 lc rgb "#1f77b4" title "arm encoder: K itself", \
     "$out/cable-limit.dat" using (stringcolumn(1) eq "motor" ? \$2 : 1/0):(felt(\$3, \$2)) with lines lw 2.5 lc rgb "#d62728" title "motor encoder: K in series with the cable", \
     $per_k * x with lines lw 1.5 dt 2 lc rgb "#d62728" title "the cable at the wall (its ceiling)", \
     $gear with lines lw 1.5 dt 2 lc "black" title "ideal gear"
unset multiplot
GNUPLOT
echo "wrote docs/figures/zwidth-cable.png"
