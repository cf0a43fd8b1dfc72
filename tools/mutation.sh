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
MODULES=${MODULES:-"backlash vdc valve_inverse pid identification"}
mkdir -p "$OUT"
# The tests each module's mutants face, fastest and closest first.
C=src/vdc_controller/test E=src/vdc_experiments/test
TESTS_vdc="$C/test_vdc.py $C/test_presets.py $C/test_adaptation_bounds.py $C/test_supervisor.py $E/test_identification.py $E/test_closed_loop.py"
TESTS_backlash="$C/test_backlash.py $E/test_identification.py $C/test_adaptation_bounds.py"
TESTS_valve_inverse="$C/test_valve_inverse.py $C/test_vdc.py $E/test_identification.py"
TESTS_identification="$C/test_identification.py $E/test_identification.py"
TESTS_pid="$C/test_pid.py $C/test_supervisor.py $E/test_zn.py $E/test_closed_loop.py"

ROOT=$PWD
case $OUT in /*) OUT_DIR=$OUT ;; *) OUT_DIR=$ROOT/$OUT ;; esac  # OUT may be absolute
run_module() {  # name slot
  local name=$1 tree=$OUT_DIR/tree-$2
  rm -rf "$tree" && mkdir -p "$tree"
  cp -r src config conftest.py pyproject.toml "$tree"/
  local module=src/vdc_controller/vdc_controller/$name.py
  cp "$module" "$OUT_DIR/$name.source.py"  # the lines the report quotes
  local config=$OUT_DIR/$name.toml session=$OUT_DIR/$name.sqlite
  local tests=TESTS_$name
  sed -e "s|@MODULE@|$module|" -e "s|@PYTHONPATH@|$SRC|" -e "s|@PYTHON@|$ROOT/$PY|" \
    -e "s|@TESTS@|${!tests}|" tools/mutation/cosmic-ray.toml.in > "$config"
  rm -f "$session"
  (cd "$tree" && "$ROOT/$BIN/cosmic-ray" init "$config" "$session" \
    && "$ROOT/$BIN/cr-filter-operators" "$session" "$config" \
    && "$ROOT/$BIN/cosmic-ray" exec "$config" "$session")
  "$BIN/cr-report" --show-pending "$session" > "$OUT/$name.txt" || true
  echo "$name: $(tail -n 3 "$OUT/$name.txt" | tr '\n' ' ')"
}

# The tests must pass unmutated, or every mutant would count as killed.
env PYTHONPATH=$SRC "$PY" -m pytest -x -q -p no:cacheprovider -p no:warnings \
  $C $E/test_identification.py $E/test_closed_loop.py $E/test_zn.py > "$OUT/baseline.txt"

set -- $MODULES
while [ $# -gt 0 ]; do
  run_module "$1" 1 &
  if [ $# -gt 1 ]; then run_module "$2" 2 & shift; fi
  shift
  wait
done
"$PY" tools/mutation/summary.py "$OUT" > "$OUT/summary.md"
cat "$OUT/summary.md"
