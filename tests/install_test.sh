#!/usr/bin/env bash
# Installs vnmpc into a temporary prefix and builds and runs examples/closed_loop against it.
# Usage: install_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build="$1"
src="$2"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build" --prefix "$tmp/prefix" >/dev/null
test -f "$tmp/prefix/lib/cmake/vnmpc/vnmpcConfig.cmake"
test -f "$tmp/prefix/share/vnmpc/data/identification.csv"
cmake -S "$src/examples/closed_loop" -B "$tmp/example" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$tmp/prefix" >/dev/null
cmake --build "$tmp/example" >/dev/null
"$tmp/example/closed_loop"
# The installed program finds its data without the source tree.
(cd "$tmp" && "$tmp/prefix/bin/vnmpc" -q bench --only C/point/1 --control-seconds 0.05 >/dev/null)
echo "install test: ok"
