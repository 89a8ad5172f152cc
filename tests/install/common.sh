# tests/install/common.sh — helpers shared by the install and .deb checks (sourced).
set -euo pipefail

fail() {
  echo "FAIL: $*" >&2
  exit 1
}

scratch=$(mktemp -d "${TMPDIR:-/tmp}/horizon-install-test.XXXXXX")
trap 'rm -rf "$scratch"' EXIT

# Files every install tree holds, relative to its prefix.
expected_files=(
  bin/horizon
  share/horizon/examples/horizon-robot.toml
  share/horizon/examples/horizon-sim.toml
  share/horizon/examples/sim-default.toml
  lib/systemd/system/horizon.service
  lib/udev/rules.d/99-horizon.rules
  share/doc/horizon/README.md
)

# check_tree PREFIX SOURCE_DIR: the layout, every plot script, the unit's ExecStart.
check_tree() {
  local prefix=$1 src=$2
  local f
  for f in "${expected_files[@]}"; do
    [[ -f $prefix/$f ]] || fail "$prefix/$f missing"
  done
  [[ -x $prefix/bin/horizon ]] || fail "$prefix/bin/horizon is not executable"
  for f in "$src"/tools/plot_*.py; do
    cmp -s "$f" "$prefix/share/horizon/plot/$(basename "$f")" || fail "plot script $(basename "$f") not installed"
  done
  grep -qx "ExecStart=$3/bin/horizon run --config /etc/horizon/horizon-robot.toml --trace /var/lib/horizon/trace.json" \
    "$prefix/lib/systemd/system/horizon.service" || fail "the unit's ExecStart does not name $3/bin/horizon"
  cmp -s "$src/tools/99-horizon.rules" "$prefix/lib/udev/rules.d/99-horizon.rules" || fail "udev rule differs"
}

# run_installed HORIZON VERSION: --version and a plot, from /tmp, with no hint where the data is.
run_installed() {
  local exe=$1 version=$2
  local out
  out=$(cd /tmp && env -u HORIZON_TOOLS_DIR "$exe" --version) || fail "$exe --version failed"
  [[ $out == "horizon $version" ]] || fail "$exe --version printed '$out', expected 'horizon $version'"
  awk 'BEGIN { print "rotor,duty,thrust_n"; for (r = 0; r < 2; r++) for (d = 0; d <= 1.0001; d += 0.2)
               printf "%d,%.1f,%.6f\n", r, d, (2.5 + r) * d * d + 0.8 * d + 0.05 }' > "$scratch/load_cell.csv"
  local plots=$scratch/plots-$RANDOM
  (cd /tmp && env -u HORIZON_TOOLS_DIR "$exe" experiment thrust-map --data "$scratch/load_cell.csv" --plot "$plots") \
    > "$scratch/plot.out" 2> "$scratch/plot.err" || { cat "$scratch/plot.err" >&2; fail "experiment thrust-map --plot failed"; }
  [[ -s $plots/thrust_map.json ]] || fail "no $plots/thrust_map.json"
  if /usr/bin/python3 -c 'import matplotlib' 2> /dev/null; then
    [[ $(stat -c %s "$plots/thrust_map.png" 2> /dev/null || echo 0) -gt 1000 ]] || {
      cat "$scratch/plot.err" >&2
      fail "no plot $plots/thrust_map.png"
    }
  else
    ! grep -q "not found" "$scratch/plot.err" || { cat "$scratch/plot.err" >&2; fail "the plot scripts were not found"; }
    echo "note: /usr/bin/python3 has no matplotlib; the PNG was not drawn (the scripts were found)"
  fi
}

# check_python PREFIX [REAL_PREFIX]: the Python module (docs/python.md), when the build made it, lies in a
# dist-packages directory that /usr/bin/python3 searches under REAL_PREFIX (/usr and /usr/local), and
# imports and runs from PREFIX with nothing of the build tree.
check_python() {
  local prefix=$1 pkg rel
  pkg=$(ls -d "$prefix"/lib/python3*/dist-packages/horizon 2> /dev/null | head -n 1 || true)
  if [[ -z $pkg ]]; then
    echo "note: no Python module installed (HORIZON_PYTHON off)"
    return 0
  fi
  rel=${pkg#"$prefix"/}
  rel=${rel%/horizon}
  /usr/bin/python3 -c "import sys; sys.exit(0 if {'/usr/$rel', '/usr/local/$rel'} <= set(sys.path) else 1)" ||
    fail "/usr/$rel and /usr/local/$rel are not both on /usr/bin/python3's sys.path"
  for f in __init__.py __init__.pyi py.typed; do [[ -f $pkg/$f ]] || fail "$pkg/$f missing"; done
  (cd /tmp && PYTHONPATH="$prefix/$rel" /usr/bin/python3 -c "
import horizon
assert horizon.__file__.startswith('$pkg'), horizon.__file__
r = horizon.simulate('spin', duration_s=0.05)
assert len(r['events']) > 0 and len(r['log']) == 50
print(len(r['events']))") > "$scratch/python.out" 2>&1 || { cat "$scratch/python.out" >&2; fail "import horizon from $prefix failed"; }
}
