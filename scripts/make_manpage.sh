#!/usr/bin/env bash
# Writes the man page delta-sim.1 from the program's own --help and --version (Debian: help2man),
# with one section per subcommand (its --help), so the page and the program cannot disagree.
#   bash scripts/make_manpage.sh PATH/TO/delta-sim OUT.1 [DATADIR DOCDIR]   (the build runs this)
# DATADIR and DOCDIR: where `cmake --install` puts share/delta-sim and the documentation (default
# /usr/local/...), named in FILES and EXAMPLES.
set -euo pipefail
exe=$1
out=$2
datadir=${3:-/usr/local/share/delta-sim}
docdir=${4:-/usr/local/share/doc/delta-sim}
source_dir="$(cd "$(dirname "$0")/.." && pwd)"
command -v help2man >/dev/null || { echo "make_manpage: help2man is not installed (Debian: help2man)" >&2; exit 1; }
include=$(mktemp)
trap 'rm -f "$include"' EXIT

# roff: a backslash is \e; a line that starts with . or ' is text only after \&.
roff_text() { sed -e 's/\\/\\e/g' -e "s/^\\([.']\\)/\\\\\\&\\1/"; }

# A subcommand's --help as roff: its description as a paragraph, the usage line, and each option
# ("  --out TEXT    Output folder ...", continued on lines indented past the option column) as a
# tagged paragraph.
subcommand_roff() {
  roff_text | awk '
    /^Usage: /            { print ".PP"; sub(/^Usage: /, ""); print "\\fBUsage:\\fR " $0; next }
    /^(Positionals|Options):$/ { print ".PP"; print "\\fB" $0 "\\fR"; next }
    /^$/                  { next }
    /^  [^ ]/             { line = substr($0, 3); tag = line; text = ""
                            if (match(line, /  +/)) { tag = substr(line, 1, RSTART - 1); text = substr(line, RSTART + RLENGTH) }
                            print ".TP"; print "\\fB" tag "\\fR"; if (text != "") print text; next }
    /^   +[^ ]/           { sub(/^ +/, ""); print; next }
                          { print }'
}

{
  echo "[SUBCOMMANDS]"
  for command in $("$exe" --help | sed -n '/^Subcommands:/,$p' | sed -n -E 's/^  ([a-z][a-z-]*) .*/\1/p'); do
    echo ".SS $command"
    "$exe" "$command" --help | subcommand_roff
  done
  cat <<SECTIONS
[FILES]
.TP
.I log.csv, summary.json, config.json
What \\fBrun\\fR writes in its output folder: one row per control tick, the run's metrics and status,
and the resolved config.
.TP
.I $datadir/data/
The shipped configs: paper.json (the paper's scenario), paper-pd.json, paper-literal.json, the
identification experiments (identify-*.json) and wall.json (a virtual wall and a hand).
.TP
.I $datadir/examples/
Sweep files (kp-sweep.json, lhs-sweep.json) and recipes for a shell loop, GNU parallel and Slurm.
.TP
.I $datadir/schemas/
The JSON Schemas of the config, the summary, the identification report and the sweep file.
.TP
.I $docdir/
README.md first, then docs/: usage.md (commands, config keys, outputs, exit codes), installing.md,
model.md (the model, its conventions and the paper's errata), formats.md (every file format),
identification.md, plotting.md, studies.md (sweeps, GNU parallel, Slurm), workspace.md,
haptics.md (virtual walls, passivity, Z-width), mujoco.md, results.md, reliability.md,
performance.md; LICENSE and CITATION.cff.
[EXAMPLES]
.nf
delta-sim run $datadir/data/paper.json \\-\\-out out/paper
delta-sim run $datadir/data/paper.json \\-\\-set controller.kp=2500 \\-\\-out out/kp2500
delta-sim plot out/paper
delta-sim identify out/paper \\-\\-from 1
delta-sim sweep $datadir/examples/kp-sweep.json \\-\\-out out/kp
delta-sim help keys
.fi
[SEE ALSO]
The documentation in $docdir (README.md first). The mechanism and the controller are
those of the paper \\fIDynamic modeling and control simulation of a cable-driven modified delta
manipulator for haptic interface\\fR; docs/model.md lists its errata and where the code departs.
SECTIONS
} > "$include"

help2man --no-info --locale=C.UTF-8 --section=1 --version-option=--version \
  --name="closed-loop simulation and identification of a cable-driven delta manipulator" \
  --include="$include" --output="$out.tmp" "$exe"
sed -i 's/§/\\[sc]/g' "$out.tmp"   # the section sign, in any locale man runs in
mv "$out.tmp" "$out"
