#!/usr/bin/env bash
# Mutation testing of the control laws (make mutation): cosmic-ray flips every sign and
# inverts every gain in vdc.py, backlash.py, valve_inverse.py, identification.py and pid.py,
# runs the controller's unit tests and the closed loops against each mutant, and writes
# results/mutation/<module>.txt (cr-report) and results/mutation/summary.md.
# cosmic-ray mutates the file in place, so two modules run at a time (the machines have two
# cores), each in its own copy of the tree. Not part of make test.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
BIN=$(dirname "$PY")
OUT=${OUT:-results/mutation}
SRC=src/vdc_common:src/hydraulic_plant_sim:src/vdc_controller:src/trajectory_gen:src/vdc_experiments
MODULES=${MODULES:-"vdc backlash valve_inverse identification pid"}
mkdir -p "$OUT"

ROOT=$PWD
run_module() {  # name slot
  local name=$1 tree=$ROOT/$OUT/tree-$2
  rm -rf "$tree" && mkdir -p "$tree"
  cp -r src config conftest.py pyproject.toml "$tree"/
  local module=src/vdc_controller/vdc_controller/$name.py
  local config=$ROOT/$OUT/$name.toml session=$ROOT/$OUT/$name.sqlite
  sed -e "s|@MODULE@|$module|" -e "s|@PYTHONPATH@|$SRC|" -e "s|@PYTHON@|$ROOT/$PY|" \
    tools/mutation/cosmic-ray.toml.in > "$config"
  rm -f "$session"
  (cd "$tree" && "$ROOT/$BIN/cosmic-ray" init "$config" "$session" \
    && "$ROOT/$BIN/cr-filter-operators" "$session" "$config" \
    && "$ROOT/$BIN/cosmic-ray" exec "$config" "$session")
  "$BIN/cr-report" --show-pending "$session" > "$OUT/$name.txt" || true
  echo "$name: $(tail -n 3 "$OUT/$name.txt" | tr '\n' ' ')"
}

# The tests must pass unmutated, or every mutant would count as killed.
env PYTHONPATH=$SRC "$PY" -m pytest -x -q -p no:cacheprovider -p no:warnings \
  src/vdc_controller/test src/vdc_experiments/test/test_identification.py \
  src/vdc_experiments/test/test_closed_loop.py > "$OUT/baseline.txt"

set -- $MODULES
while [ $# -gt 0 ]; do
  run_module "$1" 1 &
  if [ $# -gt 1 ]; then run_module "$2" 2 & shift; fi
  shift
  wait
done
"$PY" tools/mutation/summary.py "$OUT" > "$OUT/summary.md"
cat "$OUT/summary.md"
