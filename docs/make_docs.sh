#!/usr/bin/env bash
# Regenerate the tables and figures under docs/ with the tool itself.
# Keeps the Markdown, CSV and PNG files; per-run trajectories stay in a temporary folder.
set -euo pipefail
cd "$(dirname "$0")/.."
all="paper-ppt,backstepping,px4,cascade-pid,smc,finite-time,fixed-time,pt-scaling,predefined-time"
tmp=$(mktemp -d)
keep() {  # keep SRC DEST: copy the summary files of one output folder
  mkdir -p "$2"
  cp "$1"/*.md "$1"/*.csv "$1"/*.png "$2"/
}
prescribed compare scenarios/paper-ts6-accel.toml --controllers "$all" --out "$tmp/ideal"
keep "$tmp/ideal" docs/comparison/ideal
prescribed compare scenarios/paper-ts6-accel-rotors.toml --controllers "$all" --out "$tmp/rotors"
keep "$tmp/rotors" docs/comparison/rotors
prescribed compare scenarios/paper-ts6-accel-quaternion.toml --controllers "$all" \
  --out "$tmp/quaternion"
keep "$tmp/quaternion" docs/comparison/quaternion
prescribed large-angles --out "$tmp/large-angles"
keep "$tmp/large-angles" docs/large-angles
for case in paper-ts6-accel paper-ts6; do
  prescribed compare "scenarios/$case.toml" --controllers paper-ppt \
    --rates 100,250,500,1000,2000 --out "$tmp/rates-$case"
  keep "$tmp/rates-$case" "docs/rate-sweep/$case"
done
for sweep in paper-claim-ts6 pt-observer-claim paper-claim-ts6-plants; do
  prescribed sweep "sweeps/$sweep.toml" --out "$tmp/$sweep"
  mkdir -p "docs/certificate/$sweep"
  cp "$tmp/$sweep"/certificate.md "$tmp/$sweep"/certificate.json "$tmp/$sweep"/*.png \
    "docs/certificate/$sweep/"
done
# the standard suite: every built-in law, the lawbook's (pip install -e plugins/prescribed-lawbook)
# and the PD example, at their defaults and tuned alike (the [tune] extra)
python -c "import prescribed_lawbook, cma" || {
  echo 'needs the lawbook and the [tune] extra: pip install -e ".[tune]" -e plugins/prescribed-lawbook' >&2
  exit 1
}
laws="$all,pt-observer,se3-attitude,lawbook-gamma,lawbook-arctan,lawbook-time-scaled,my_laws:PD"
(cd examples && prescribed bench --laws "$laws" --out "$tmp/bench")
(cd examples && prescribed bench --laws "$laws" --tuned --budget 30 --out "$tmp/bench-tuned")
# the flight suite: attitude laws as the inner loop of a position loop
prescribed bench --suite flight --out "$tmp/bench-flight" \
  --laws se3-attitude,px4,backstepping,cascade-pid,paper-ppt,pt-observer,none
for board in standard:bench tuned:bench-tuned flight:bench-flight; do
  mkdir -p "docs/bench/${board%%:*}/figures"
  cp "$tmp/${board#*:}"/leaderboard.md "$tmp/${board#*:}"/leaderboard.json "docs/bench/${board%%:*}/"
  cp "$tmp/${board#*:}"/figures/*.png "docs/bench/${board%%:*}/figures/"
done
python - "$tmp/bench/leaderboard.json" "$tmp/bench-tuned/leaderboard.json" <<'EOF'
import json, sys
from prescribed.bench.findings import findings_page
boards = [json.load(open(path)) for path in sys.argv[1:]]
open("docs/bench/findings.md", "w").write(findings_page(*boards))
EOF
prescribed reproduce --out "$tmp/paper"
for reading in torque acceleration; do
  mkdir -p "docs/reproduction/$reading-reading"
  cp "$tmp/paper/$reading-reading"/*.png "docs/reproduction/$reading-reading/"
done
for reading in torque acceleration; do
  mkdir -p "docs/reproduction/pt-observer/$reading-reading"
  cp "$tmp/paper/pt-observer/$reading-reading"/*.png "docs/reproduction/pt-observer/$reading-reading/"
done
mkdir -p docs/reproduction/tradeoff
cp "$tmp/paper"/tradeoff/*.md "$tmp/paper"/tradeoff/*.csv "$tmp/paper"/tradeoff/*.json \
  "$tmp/paper"/tradeoff/*.png docs/reproduction/tradeoff/
cp "$tmp/paper"/summary.md "$tmp/paper"/summary.json "$tmp/paper"/error_norms.png docs/reproduction/
# the flight study: attitude laws inside one position loop, a figure of eight in turbulence
python examples/flight_study.py --out "$tmp/flight-study"
mkdir -p docs/flight-study/figures
cp "$tmp/flight-study"/study.md "$tmp/flight-study"/study.json docs/flight-study/
cp "$tmp/flight-study"/figures/*.png docs/flight-study/figures/
rm -rf "$tmp"
# the tutorials: run every page, keep its figures and refresh its printed output
python tools/run_tutorials.py
