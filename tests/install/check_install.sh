#!/usr/bin/env bash
# tests/install/check_install.sh CMAKE BUILD_DIR SOURCE_DIR VERSION
#
# `cmake --install BUILD_DIR --prefix P` into a scratch prefix, as a user would;
# checks the layout (docs/building.md), then moves the whole tree elsewhere and
# runs the moved `horizon --version` and `experiment thrust-map --plot` from
# /tmp: the executable must find its plot scripts relative to itself, never
# through the build or source tree; the moved Python module imports and runs.
source "$(dirname "$0")/common.sh"
cmake=$1 build=$2 src=$3 version=$4

prefix=$scratch/prefix
"$cmake" --install "$build" --prefix "$prefix" > "$scratch/install.log" || {
  cat "$scratch/install.log" >&2
  fail "cmake --install failed"
}
check_tree "$prefix" "$src" "$prefix"
mv "$prefix" "$scratch/moved"
run_installed "$scratch/moved/bin/horizon" "$version"
check_python "$scratch/moved"
echo "install tree OK: $(cd "$scratch/moved" && find . -type f | wc -l) files, moved tree runs and plots from /tmp"
