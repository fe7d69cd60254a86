#!/usr/bin/env bash
# The repository explains itself: no tracked file points outside it (to a sibling "shared" folder
# of the development set-up, or to its specification by name). Skipped (77) outside a git checkout.
set -euo pipefail
cd "$(dirname "$0")/.."
git rev-parse --is-inside-work-tree >/dev/null 2>&1 || { echo "test_self_contained: not a git checkout: skipped"; exit 77; }
outside="../""shared"   # spelled in two parts so that this file does not match itself
spec="SP""EC"
# The name as a word: "SPECIAL" (in the licence's standard text) is not it.
if found=$( (git grep -n -e "$outside"; git grep -n -w -e "$spec") || true) && [ -n "$found" ]; then
  echo "test_self_contained: FAILED: tracked files refer to what a clone does not have:" >&2
  echo "$found" >&2
  exit 1
fi
echo "test_self_contained: 1 passed, 0 failed"
