#!/usr/bin/env bash
# Mutation check: applies, one at a time, mistakes that a test built with the code's own
# conventions would not see (a mirrored arm, a solid half disk, the paper's errata, ...), rebuilds
# the test binary, and checks that some test fails for each. Prints a table; exits 1 if a mutant
# survives. Edits src/ in place and restores each file (also on Ctrl-C): run it on a clean tree,
# after a release build (scripts/setup.sh build). About a minute per mutant on 2 cores.
#   bash scripts/mutants.sh
set -uo pipefail
cd "$(dirname "$0")/.."
build=build/release
tests=$build/tests/delta_sim_tests
[ -x "$tests" ] || { echo "mutants: $tests not built (run scripts/setup.sh build)" >&2; exit 2; }
if ! git diff --quiet -- src; then echo "mutants: src/ has uncommitted changes; commit or stash them first" >&2; exit 2; fi
backup=$(mktemp -d)
current=""
restore() { [ -n "$current" ] && cp "$backup/file" "$current" && current=""; }
trap 'restore; cmake --build "$build" --target delta_sim_tests -j2 >/dev/null 2>&1; rm -rf "$backup"' EXIT
trap 'exit 130' INT TERM

# file | text to replace | replacement | what the mistake is
mutants=(
  "src/delta/model/geometry.cpp|Eigen::Vector3d(0.0, std::sin(phi), std::cos(phi))|Eigen::Vector3d(0.0, -std::sin(phi), std::cos(phi))|mirrored arms: u_i = (0, -sin phi, cos phi)"
  "src/delta/model/geometry.cpp|geometry.radial[i].cross(kAxialDirection)|kAxialDirection.cross(geometry.radial[i])|joint axis flipped: a_i = e_x x u_i"
  "src/delta/model/dynamics.cpp|(3.0 * kPi + 2.0) / (3.0 * kPi + 6.0) * half_disk_mass|0.5 * half_disk_mass|solid half disk: I_d = m R^2 / 2"
  "src/delta/model/dynamics.cpp|return 2.0 * disk_radius / (kPi + 2.0);|return 2.0 * disk_radius / kPi;|the paper's Eq. 12: centroid of the arc alone, 2R/pi"
  "src/delta/model/dynamics.cpp|disk_inertia(geometry, masses, disk) + tip_mass(split.inertial) * r * r|disk_inertia(geometry, masses, disk) + 2.0 * tip_mass(split.inertial) * r * r|the paper's Eq. 15: I_p doubled"
  "src/delta/model/dynamics.cpp|p.rod_coupling = masses.long_rod / 3.0;|p.rod_coupling = masses.long_rod / 6.0;|rigid rod: the B.P cross term halved"
  "src/delta/model/dynamics.cpp|masses.platform + 3.0 * masses.short_rod + 3.0 * masses.long_rod;|masses.platform + 3.0 * masses.short_rod + 2.0 * masses.long_rod;|rigid rod: the weight of the long rods lumped like their inertia"
)

printf '%-70s %-9s %s\n' "mutant" "result" "first failing tests"
survived=0
for entry in "${mutants[@]}"; do
  IFS='|' read -r file from to what <<<"$entry"
  if ! grep -qF -- "$from" "$file"; then printf '%-70s %-9s %s\n' "$what" "STALE" "text not found in $file"; survived=1; continue; fi
  cp "$file" "$backup/file"; current=$file
  FROM="$from" TO="$to" python3 -c 'import os,sys; p=sys.argv[1]; s=open(p).read(); open(p,"w").write(s.replace(os.environ["FROM"], os.environ["TO"], 1))' "$file"
  if ! cmake --build "$build" --target delta_sim_tests -j2 >"$backup/build.log" 2>&1; then
    result="killed"; failing="(does not compile)"
  elif "$tests" --gtest_brief=1 >"$backup/test.log" 2>&1; then
    result="SURVIVED"; failing="-"; survived=1
  else
    result="killed"
    failing=$(grep -o '^\[  FAILED  \] [A-Za-z0-9_.]*' "$backup/test.log" | sed 's/^\[  FAILED  \] //' | sort -u | head -3 | paste -sd, -)
    count=$(grep -o '^\[  FAILED  \] [A-Za-z0-9_.]*' "$backup/test.log" | sort -u | wc -l)
    failing="$count: $failing"
  fi
  restore
  printf '%-70s %-9s %s\n' "$what" "$result" "$failing"
done
exit "$survived"
