#!/usr/bin/env bash
# What the hand feels of the impedance-controlled device (docs/haptics.md "Transparency"): the
# measurements behind the targets' table, with `delta-sim transparency` on data/impedance.json.
# 1. felt mass in free space on data/wall.json's device (no Coulomb friction): no inertia
#    compensation, inertia compensation from the exact model, from models with every mass 10 %
#    high and 10 % low;
# 2. felt friction on data/impedance.json's device (Coulomb 0.025 N*m): without compensation,
#    and with the friction of an identify report of a log of the same device;
# 3. a 200 N/m spring to 10 Hz: at 1 kHz with gravity and friction compensation, at 1 kHz with
#    inertia compensation too, at 10 kHz with inertia compensation (a 3 kHz acceleration estimate);
#    draws docs/figures/transparency-bode.png from the last.
# 4. the model's masses 10 % off at 10 kHz, as a sweep (examples/transparency-sweep.json).
# About 20 s in all.
#   bash scripts/transparency_study.sh [PATH/TO/delta-sim]      (after a release build; needs jq, gnuplot)
set -euo pipefail
cd "$(dirname "$0")/.."
exe=${1:-build/release/apps/delta-sim}
out=out/transparency-study
rm -rf "$out"
mkdir -p "$out" docs/figures
config=data/impedance.json

# measure NAME [--set ...]: a transparency folder $out/NAME (its exit status kept: a failed run is data).
measure() {
  local name=$1
  shift
  "$exe" transparency "$config" --quiet --out "$out/$name" "$@" || echo "  ($name: some runs failed, see $out/$name/transparency-summary.json)"
}
row() {  # row NAME LABEL KEY: the summary's KEY per axis (x y z), 4 significant digits
  jq -r --arg title "$2" --arg key "$3" '[$title] + (.[$key] | map(if . == null then "failed" else (. * 10000 | round / 10000 | tostring) end)) | @tsv' \
    "$out/$1/transparency-summary.json"
}

echo "1. Felt mass in free space [kg], wall.json's device (x y z); the device's linearised apparent mass first"
no_coulomb=(--set plant.actuator.coulomb_friction=0)
measure mass-none "${no_coulomb[@]}" --set 'controller.compensation={"friction": false}' --no-compare
measure mass-exact "${no_coulomb[@]}" --set 'controller.compensation={"friction": false, "inertia": true}' --no-compare
measure mass-heavy "${no_coulomb[@]}" --set 'controller.compensation={"friction": false, "inertia": true}' --no-compare \
  --set 'controller.model={"type": "rigid", "masses": {"platform": 0.11, "long_rod": 0.033, "short_rod": 0.011, "half_disk": 0.165}}'
measure mass-light "${no_coulomb[@]}" --set 'controller.compensation={"friction": false, "inertia": true}' --no-compare \
  --set 'controller.model={"type": "rigid", "masses": {"platform": 0.09, "long_rod": 0.027, "short_rod": 0.009, "half_disk": 0.135}}'
row mass-none "apparent (theory)" apparent_mass_kg
row mass-none "no inertia comp." felt_mass_kg
row mass-exact "exact model" felt_mass_kg
row mass-heavy "masses +10 %" felt_mass_kg
row mass-light "masses -10 %" felt_mass_kg

echo
echo "2. Felt friction [N] (x y z), data/impedance.json's device"
"$exe" run data/identify-rigid.json --quiet --out "$out/excitation" \
  --set plant.actuator.viscous_friction=0.01 --set plant.actuator.coulomb_friction=0.025 --set plant.actuator.coulomb_velocity=0.01
"$exe" identify "$out/excitation/log.csv" --friction --quiet --out "$out/report.json"
measure friction-report --set "controller.compensation={\"model\": \"$PWD/$out/report.json\", \"friction\": true}"
row friction-report "report's friction" felt_friction_N
jq -r '["without"] + (.uncompensated.felt_friction_N | map(. * 10000 | round / 10000 | tostring)) | @tsv' "$out/friction-report/transparency-summary.json"

echo
echo "3. A 200 N/m spring: the largest |error| to 10 Hz, dB and deg (x y z)"
measure spring-1khz
measure spring-1khz-inertia --set controller.compensation.inertia=true
measure spring-10khz-inertia --set controller.period=0.0001 --set controller.compensation.inertia=true \
  --set controller.compensation.acceleration_cutoff_hz=3000
for name in spring-1khz spring-1khz-inertia spring-10khz-inertia; do
  row $name "$name dB" max_error_db_to_10hz
  row $name "$name deg" max_error_deg_to_10hz
done
jq -r '["without comp. dB"] + (.uncompensated.max_error_db_to_10hz | map(. * 100 | round / 100 | tostring)) | @tsv' "$out/spring-1khz/transparency-summary.json"

echo
echo "4. Model error at 10 kHz (examples/transparency-sweep.json): the model's masses 10 % low, exact, 10 % high, along x"
"$exe" sweep examples/transparency-sweep.json --quiet --out "$out/model-error"
awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) c[$i] = i; print "half_disk [kg]\tfelt mass [kg]\terror to 10 Hz [dB]\t[deg]"; next }
  { printf "%s\t%.4f\t%.2f\t%.1f\n", $c["controller.model.masses.half_disk"], $c["felt_mass_kg_x"], $c["max_error_db_to_10hz_x"], $c["max_error_deg_to_10hz_x"] }' \
  "$out/model-error/results.csv"

"$exe" plot "$out/spring-10khz-inertia" --quiet --out "$out/plot"
cp "$out/plot/transparency-bode.png" docs/figures/transparency-bode.png
echo
echo "wrote docs/figures/transparency-bode.png (the 10 kHz spring, with and without compensation)"
