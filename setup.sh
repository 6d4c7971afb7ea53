#!/usr/bin/env bash
# cavemap set-up: install what is missing (Debian 12), configure, build, then run a job.
#
#   ./setup.sh demo       build, then run `cavemap demo` (the main job, no hardware needed)
#   ./setup.sh test       build, then run the whole test suite (ctest: unit, golden, pty, e2e, ...)
#   ./setup.sh sanitize   ASan+UBSan build with clang (tests + fuzzers), run the tests and a short fuzz
#   ./setup.sh tsan       ThreadSanitizer build of the concurrency tests, run them
#   ./setup.sh build      install and build only
#   ./setup.sh format     apply clang-format to every C++ file
#   ./setup.sh format-check   fail if clang-format would change any C++ file
#   ./setup.sh deps       install the packages only
#
# Idempotent: packages already present are not touched; an existing build directory is reused.
# Works as root or through sudo. Extra arguments after the job are passed to the job
# (e.g. `./setup.sh demo --out /tmp/x`, `./setup.sh test -L unit`).
set -euo pipefail

job=${1:-build}
shift || true
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
cd "$here"

# What building and running needs, and what only the tests need (node for @mcap/core, gpsd
# and gpsfake for the gpsd-source test, systemd-analyze for the unit checks, clang for fuzzers,
# Chromium for the viewer page's browser test, GDAL's command-line tools and CloudCompare to read
# the georeferenced exports back). libjs-three is three.js for the viewer's page.
build_pkgs=(build-essential cmake ninja-build pkg-config
  libboost-dev libusb-1.0-0-dev libgeographiclib-dev libspdlog-dev libfmt-dev nlohmann-json3-dev
  libexpected-dev libcli11-dev libpng-dev zlib1g-dev liboctomap-dev libsystemd-dev libjs-three
  libgdal-dev)
test_pkgs=(libgtest-dev libgmock-dev gpsd gpsd-clients python3-gps systemd dpkg-dev file clang-format
  chromium gdal-bin cloudcompare)
sanitize_pkgs=(clang libclang-rt-14-dev)

as_root() {
  if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi
}

install_missing() {
  local missing=()
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "setup: installing ${missing[*]}"
  as_root env DEBIAN_FRONTEND=noninteractive apt-get update -qq
  # gpsd's package would start a system gpsd; the tests start their own on a private port.
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

npm_deps() {
  # Node.js may come from Debian (nodejs + npm) or already be on the machine from elsewhere
  # (NodeSource's nodejs bundles npm and conflicts with Debian's npm): only install when absent.
  command -v node >/dev/null 2>&1 || install_missing nodejs
  command -v npm >/dev/null 2>&1 || install_missing npm
  # Test-only JavaScript tools (the official MCAP reader, playwright-core, a Foxglove client),
  # pinned by package-lock.json; installed again when the lock is newer than what is installed.
  if [ -f tests/node/package.json ] && { [ ! -f tests/node/node_modules/.package-lock.json ] ||
    [ tests/node/package-lock.json -nt tests/node/node_modules/.package-lock.json ]; }; then
    (cd tests/node && npm ci --no-audit --no-fund --loglevel=error)
  fi
}

jobs=$(nproc 2>/dev/null || echo 2)

configure() {  # dir, cmake args for a new build directory...
  local dir=$1
  shift
  local launcher=()
  command -v ccache >/dev/null 2>&1 && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  if [ ! -f "$dir/CMakeCache.txt" ]; then
    cmake -S . -B "$dir" -G Ninja "${launcher[@]}" "$@"
  fi
}

configure_build() {  # dir, extra cmake args...
  configure "$@"
  cmake --build "$1" -j "$jobs"
}

case "$job" in
  deps)
    install_missing "${build_pkgs[@]}" "${test_pkgs[@]}" "${sanitize_pkgs[@]}"
    npm_deps
    ;;
  build)
    install_missing "${build_pkgs[@]}"
    configure_build build -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCAVEMAP_BUILD_TESTS=OFF
    ;;
  demo)
    install_missing "${build_pkgs[@]}"
    # Only what the demo runs: the two programs (the tests, their fuzz targets and benchmarks are
    # most of a full build). A build directory made by `test` is reused as it is; one made here
    # is completed by `./setup.sh test`, which switches the tests on and builds only the rest.
    configure build -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCAVEMAP_BUILD_TESTS=OFF
    cmake --build build -j "$jobs" --target cavemap cavemapd
    exec build/bin/cavemap demo "$@"
    ;;
  test)
    install_missing "${build_pkgs[@]}" "${test_pkgs[@]}"
    npm_deps
    configure build -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCAVEMAP_BUILD_TESTS=ON
    # A directory configured by `demo` or `build` has the tests off: on, and nothing else changes
    # (the same compiler flags), so the objects already built are kept.
    if grep -q '^CAVEMAP_BUILD_TESTS:BOOL=OFF' build/CMakeCache.txt; then
      cmake -S . -B build -DCAVEMAP_BUILD_TESTS=ON
    fi
    cmake --build build -j "$jobs"
    cd build && exec ctest --output-on-failure --no-tests=error -j "$jobs" "$@"
    ;;
  sanitize)
    install_missing "${build_pkgs[@]}" "${test_pkgs[@]}" "${sanitize_pkgs[@]}"
    npm_deps
    # Benchmarks are left out: the normal build already proves they build and run (bench.tiny).
    CC=clang CXX=clang++ configure_build build-asan -DCMAKE_BUILD_TYPE=Debug \
      -DCAVEMAP_SANITIZE=address,undefined -DCAVEMAP_BUILD_FUZZERS=ON -DCAVEMAP_BUILD_TESTS=ON \
      -DCAVEMAP_BUILD_BENCHMARKS=OFF
    # slow_under_sanitizers: tests too slow for the CI budget under ASan (docs/testing.md).
    cd build-asan && exec ctest --output-on-failure --no-tests=error -j "$jobs" \
      -LE slow_under_sanitizers "$@"
    ;;
  tsan)
    install_missing "${build_pkgs[@]}" "${test_pkgs[@]}"
    # Only the tests labelled "tsan" (concurrency between the map writer and its readers) are
    # built and run: TSan is for the code that has threads, and it is slow.
    # -O1, the level ThreadSanitizer's documentation builds with: the build is most of this
    # job's time, and g++ 12 compiles our heaviest files at -O1 in 0.65-0.9 of the -O2 time.
    if [ ! -f build-tsan/CMakeCache.txt ]; then
      cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
        "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -DNDEBUG" \
        -DCAVEMAP_SANITIZE=thread -DCAVEMAP_BUILD_TESTS=ON -DCAVEMAP_BUILD_BENCHMARKS=OFF
    fi
    cmake --build build-tsan -j "$jobs" --target tsan-tests
    cd build-tsan && exec ctest --output-on-failure --no-tests=error -L tsan "$@"
    ;;
  format | format-check)
    install_missing clang-format
    mapfile -t files < <(git ls-files --cached --others --exclude-standard '*.cpp' '*.hpp' '*.h')
    if [ "$job" = format ]; then
      clang-format -i "${files[@]}"
    else
      clang-format --dry-run -Werror "${files[@]}"
      echo "format-check: ${#files[@]} files are clang-formatted"
    fi
    ;;
  *)
    echo "setup.sh: unknown job '$job' (demo, test, sanitize, tsan, build, format, format-check, deps)" >&2
    exit 2
    ;;
esac
