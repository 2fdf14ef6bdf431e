#!/usr/bin/env bash
# The installed package, end to end (tests/package/CMakeLists.txt runs it as a ctest test):
#
#   run_consumer_test.sh BUILD_DIR SOURCE_DIR CMAKE [CONSUMER_CONFIGURE_ARGS...]
#
#  1. cmake --install BUILD_DIR --prefix <tmp>/prefix
#  2. the installed files are there, and no installed CMake file, module, script or header names
#     SOURCE_DIR, BUILD_DIR or the third_party_include folder (a leaked $<BUILD_INTERFACE:...>
#     or absolute build path would work here and break on any other machine)
#  3. configures tests/package/consumer with -DCMAKE_PREFIX_PATH=<tmp>/prefix (plus the
#     arguments given), checks it found wbc in <tmp>/prefix, builds it and runs it.
# Exit 0 only if every step passed; each failure says which step. The temporary folder is
# removed on success and kept (its path printed) on failure.
set -uo pipefail

if [ $# -lt 3 ]; then
  echo "usage: $0 BUILD_DIR SOURCE_DIR CMAKE [CONSUMER_CONFIGURE_ARGS...]" >&2
  exit 2
fi
build_dir_arg=$1
source_dir_arg=$2
build_dir=$(cd "$1" && pwd -P) || { echo "FAIL: build dir '$1' not found" >&2; exit 2; }
source_dir=$(cd "$2" && pwd -P) || { echo "FAIL: source dir '$2' not found" >&2; exit 2; }
cmake=$3
shift 3
consumer_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")/consumer" && pwd -P)

tmp=$(mktemp -d "${TMPDIR:-/tmp}/wbc-package-test.XXXXXX") || { echo "FAIL: mktemp" >&2; exit 1; }
prefix=$tmp/prefix
consumer_build=$tmp/consumer-build
keep=1
trap 'if [ $keep -eq 0 ]; then rm -rf "$tmp"; fi' EXIT

fail() {
  echo "FAIL: $*" >&2
  echo "(kept for inspection: $tmp)" >&2
  exit 1
}

echo "==== 1. cmake --install $build_dir --prefix $prefix"
"$cmake" --install "$build_dir" --prefix "$prefix" >"$tmp/install.log" 2>&1 ||
  { cat "$tmp/install.log" >&2; fail "cmake --install of $build_dir failed (is the build complete?)"; }
echo "installed $(grep -c '^-- Installing' "$tmp/install.log") files"

echo "==== 2. the installed tree"
expected=(
  lib/cmake/wbc/wbcConfig.cmake lib/cmake/wbc/wbcConfigVersion.cmake lib/cmake/wbc/wbcTargets.cmake
  share/wbc/WbcRobot.cmake share/wbc/urdf_to_header.py share/wbc/robot_config.py share/wbc/robots/toro_like.toml
  include/wbc/core/model.hpp include/wbc/robots/toro_like.hpp include/wbc/generated/toro_like_urdf.hpp include/wbc/generated/toro_like_description.hpp
  include/wbc/hal/hal_status.hpp lib/libwbc_core.a lib/libwbc_hal.a)
missing=0
for f in "${expected[@]}"; do
  # GNUInstallDirs may pick lib64 or lib/<multiarch>: look for the name under the prefix
  case $f in
    lib/*) found=$(cd "$prefix" && find . -path "./lib*/${f#lib/}" -print -quit) ;;
    *) found=$([ -e "$prefix/$f" ] && echo "$f") ;;
  esac
  if [ -z "$found" ]; then
    echo "missing: $f" >&2
    missing=$((missing + 1))
  fi
done
[ $missing -eq 0 ] || fail "$missing expected file(s) not installed"

# Every installed text file of the package's interface: the CMake files, the module, the script
# and the headers. No absolute path of this machine's trees may appear in them.
mapfile -t interface_files < <(find "$prefix" -type f \( -name '*.cmake' -o -name '*.py' -o -name '*.hpp' -o -name '*.h' \))
[ ${#interface_files[@]} -gt 0 ] || fail "no CMake files or headers installed"
leaks=0
# (both the physical paths and the paths as given, in case a symlink is on the way)
for needle in "$source_dir" "$build_dir" "$(cd "$source_dir_arg" && pwd)" "$(cd "$build_dir_arg" && pwd)" \
              third_party_include; do
  case " ${searched[*]-} " in *" $needle "*) continue ;; esac  # the same path twice: once
  searched+=("$needle")
  if hits=$(grep -lF -- "$needle" "${interface_files[@]}"); then
    echo "the installed package names '$needle' in:" >&2
    sed 's/^/  /' <<<"$hits" >&2
    leaks=$((leaks + 1))
  fi
done
[ $leaks -eq 0 ] || fail "the installed package refers to the source or build tree (a leaked BUILD_INTERFACE path?)"
echo "ok: ${#interface_files[@]} installed CMake files/headers, none names $source_dir or $build_dir"

echo "==== 3. the consumer (tests/package/consumer) against $prefix"
"$cmake" -S "$consumer_dir" -B "$consumer_build" -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF "$@" >"$tmp/configure.log" 2>&1 ||
  { cat "$tmp/configure.log" >&2; fail "configuring the consumer failed"; }
found_dir=$(sed -n 's/^wbc_DIR:PATH=//p' "$consumer_build/CMakeCache.txt")
found_dir_real=$(cd "$found_dir" 2>/dev/null && pwd -P)
case $found_dir_real in
  "$(cd "$prefix" && pwd -P)"/*) echo "ok: found wbc in $found_dir" ;;
  *) fail "the consumer found wbc in '$found_dir', not in the installed prefix $prefix" ;;
esac
"$cmake" --build "$consumer_build" >"$tmp/build.log" 2>&1 ||
  { cat "$tmp/build.log" >&2; fail "building the consumer failed"; }
grep -q "Generating wbc/generated/my_robot_urdf.hpp" "$tmp/build.log" ||
  { cat "$tmp/build.log" >&2; fail "the consumer's build did not run wbc_generate_robot_header's generator"; }
"$consumer_build/wbc_consumer" || fail "the consumer ran and reported failures (exit $?)"

keep=0
echo "PASS: install, installed tree, consumer configure + build + run"
