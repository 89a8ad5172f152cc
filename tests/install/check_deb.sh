#!/usr/bin/env bash
# tests/install/check_deb.sh CPACK BUILD_DIR SOURCE_DIR VERSION
#
# Builds the .deb with CPack (cmake/HorizonPackage.cmake), checks its control
# fields and file list, extracts it with `dpkg -x` into a scratch directory and
# runs the extracted `horizon --version` and `experiment thrust-map --plot`
# from /tmp. Skips (exit 77) where dpkg-deb is absent.
source "$(dirname "$0")/common.sh"
cpack=$1 build=$2 src=$3 version=$4

if ! command -v dpkg-deb > /dev/null || ! command -v dpkg > /dev/null; then
  echo "SKIP: dpkg-deb/dpkg not found (not a Debian system): the .deb is not built or checked"
  exit 77
fi

"$cpack" --config "$build/CPackConfig.cmake" -G DEB -B "$scratch/pkg" > "$scratch/cpack.log" 2>&1 || {
  cat "$scratch/cpack.log" >&2
  fail "cpack -G DEB failed"
}
shopt -s nullglob
debs=("$scratch"/pkg/*.deb)
[[ ${#debs[@]} -eq 1 ]] || fail "expected one .deb in $scratch/pkg, found ${#debs[@]}"
deb=${debs[0]}
arch=$(dpkg --print-architecture)
[[ $(basename "$deb") == "horizon_${version}_${arch}.deb" ]] || fail "unexpected file name $(basename "$deb")"

field() { dpkg-deb --field "$deb" "$1"; }
[[ $(field Package) == horizon ]] || fail "Package: $(field Package)"
[[ $(field Version) == "$version" ]] || fail "Version: $(field Version)"
[[ $(field Architecture) == "$arch" ]] || fail "Architecture: $(field Architecture)"
field Depends | grep -q 'libc6' || fail "Depends lacks libc6 (dpkg-shlibdeps): $(field Depends)"
field Recommends | grep -q 'python3-matplotlib' || fail "Recommends lacks python3-matplotlib"

# Every file under /usr, and every expected one present.
dpkg-deb --contents "$deb" | awk '{print $6}' | sed 's|^\./|/|' > "$scratch/contents.txt"
outside=$(grep -v -e '^/$' -e '^/usr\(/\|$\)' "$scratch/contents.txt" || true)
[[ -z $outside ]] || fail "files outside /usr: $outside"
for f in "${expected_files[@]}"; do
  grep -qx "/usr/$f" "$scratch/contents.txt" || fail "/usr/$f not in the package"
done

root=$scratch/root
dpkg -x "$deb" "$root"
check_tree "$root/usr" "$src" /usr
run_installed "$root/usr/bin/horizon" "$version"
check_python "$root/usr"
echo "deb OK: $(basename "$deb"), $(stat -c %s "$deb") bytes, $(grep -vc '/$' "$scratch/contents.txt") files, Depends: $(field Depends)"
