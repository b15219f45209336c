#!/usr/bin/env bash
# vnmpc setup: installs the missing Debian packages, configures and builds.
#
#   scripts/setup.sh demo   install + build (build/) + run `vnmpc demo` on the bundled data
#   scripts/setup.sh test   install + build + run every test, then again under ASan + UBSan
#   scripts/setup.sh build  install + build only
#   scripts/setup.sh data   install + build + regenerate the bundled recordings in data/
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
mode="${1:-demo}"
jobs="$(nproc)"

packages=(
  build-essential cmake ninja-build pkg-config clang-format
  libeigen3-dev libceres-dev libnlopt-cxx-dev
  libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev
  libboost-dev libtbb-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev libmpfr-dev libmpfi-dev libgmp-dev
  python3-scipy
)

install_missing() {
  local missing=() p
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  ((${#missing[@]})) || return 0
  echo "setup: installing ${missing[*]}"
  local sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -q
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends \
    "${missing[@]}"
}

# build DIR [cmake args...]
build() {
  local dir="$1"
  shift
  cmake -S "$here" -B "$dir" -G Ninja "$@" >/dev/null
  cmake --build "$dir" -j"$jobs"
}

install_missing
case "$mode" in
  build)
    build "$here/build" -DCMAKE_BUILD_TYPE=Release
    ;;
  demo)
    build "$here/build" -DCMAKE_BUILD_TYPE=Release
    "$here/build/bin/vnmpc" demo --out "$here/out/demo"
    ;;
  data)
    build "$here/build" -DCMAKE_BUILD_TYPE=Release
    "$here/build/bin/vnmpc" generate --scenario identification --seed 1 --out "$here/data/identification.csv"
    for s in a b c d; do
      "$here/build/bin/vnmpc" generate --scenario "$s" --seed 1 --out "$here/data/scenario_$s.csv"
    done
    ;;
  test)
    build "$here/build" -DCMAKE_BUILD_TYPE=Release
    (cd "$here/build" && ctest --output-on-failure -j"$jobs" &&
      grep -h "^\[oracle\]\|^\[soundness\]\|^\[figure\]" Testing/Temporary/LastTest.log || true)
    echo "setup: tests again under AddressSanitizer + UndefinedBehaviorSanitizer"
    # -O1 without debug info keeps the sanitizer build short on 2 cores; no benchmark programs.
    build "$here/build-asan" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE=-O1 \
      -DVNMPC_SANITIZE=ON -DVNMPC_BUILD_BENCHMARKS=OFF
    (cd "$here/build-asan" && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
      ctest --output-on-failure -j"$jobs")
    ;;
  *)
    echo "usage: scripts/setup.sh [demo|test|build|data]" >&2
    exit 2
    ;;
esac
