#!/usr/bin/env bash
# make test-install: keyfit installed into BUILD/install, and the two examples built against the
# installed package as another project would (find_package(keyfit)), then run on testdata. The
# player must link keyfit::runtime alone: its link line names no Ceres, TBB, GLPK or fmt.
#   examples/check_install.sh BUILD
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
PREFIX="$PWD/$BUILD/install"
rm -rf "$PREFIX" "$BUILD/examples"
cmake --install "$BUILD" --prefix "$PREFIX" >/dev/null
test ! -e "$PREFIX/include/keyfit/runtime/detail" || { echo "FAIL detail/ headers installed"; exit 1; }
test -f "$PREFIX/include/keyfit/version.h" || { echo "FAIL no version header"; exit 1; }
for example in play fit; do
  cmake -S "examples/$example" -B "$BUILD/examples/$example" -DCMAKE_PREFIX_PATH="$PREFIX" \
    -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build "$BUILD/examples/$example" -j 2 >/dev/null
done
link=$(cat "$BUILD/examples/play/CMakeFiles/play.dir/link.txt")
for lib in ceres tbb glpk fmt keyfit_fit keyfit_io; do
  if echo "$link" | grep -qi "$lib"; then echo "FAIL the player links $lib: $link"; exit 1; fi
done
echo "ok   the player links keyfit::runtime alone: $(echo "$link" | grep -o '[^ ]*keyfit[^ ]*' | tr '\n' ' ')"
"$BUILD/examples/fit/fit_file" testdata/walk.bvh "$BUILD/examples/walk.keys.json" 5mm
"$BUILD/examples/play/play" "$BUILD/examples/walk.keys.json" 120 | tail -1
echo "ok   the examples build against the installed package and run"
