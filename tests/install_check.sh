#!/usr/bin/env bash
# ctest Install.*: `cmake --install` of this build tree to a fresh prefix, the prefix then moved (the
# install is relocatable), and used from a folder outside the source tree as a user would:
#  - the installed mrac runs the installed demo clip (bundled robot and clip found from the executable);
#  - `mrac robots` and `--help` name the installed share folder, not the source tree; MRAC_SHARE_DIR overrides it;
#  - a consumer project (tests/install_consumer) finds the package with find_package(mrac), links
#    mrac::formats and mrac::core, compiles every installed header and runs RNEA on the installed robot.
# Usage: install_check.sh BUILD_DIR WORK_DIR SOURCE_DIR CXX_COMPILER [CXX_COMPILER_LAUNCHER]
set -euo pipefail
build=$1 work=$2 src=$3 cxx=$4 launcher=${5:-}
unset MRAC_SHARE_DIR MRAC_MODELS_PATH
fail() { echo "install check: FAILED: $*" >&2; exit 1; }

rm -rf "$work"
mkdir -p "$work/elsewhere"
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log" || { cat "$work/install.log"; fail "cmake --install"; }
mv "$work/prefix" "$work/moved"  # where it was installed is compiled in nowhere
prefix=$work/moved share=$work/moved/share/mrac
mrac=$prefix/bin/mrac
for f in "$mrac" "$share/models/asimo/asimo.json" "$share/data/demo_reach_wave.bvh" \
         "$prefix/include/mrac/rnea.hpp" "$prefix/include/mrac/formats/robot_loader.hpp"; do
  [ -e "$f" ] || fail "$f not installed"
done
ls "$prefix"/lib*/cmake/mrac/mracConfig.cmake "$prefix"/lib*/cmake/mrac/mracConfigVersion.cmake > /dev/null

cd "$work/elsewhere"
# (a) the main job, installed: default robot and demo clip from the installed share folder.
"$mrac" run "$share/data/demo_reach_wave.bvh" -o out > run.log 2>&1 || { cat run.log; fail "mrac run"; }
for f in out/demo_reach_wave.h5 out/demo_reach_wave.report.json out/demo_reach_wave.html out/demo_reach_wave.robot.csv; do
  [ -s "$f" ] || fail "$f not written"
done
"$mrac" inspect out/demo_reach_wave.h5 > inspect.log
grep -q "($share/models/asimo/asimo.json)" inspect.log || { cat inspect.log; fail "the output's robot is not the installed one"; }
# The robots by name, from the installed share folder (those whose URDF is a package:// elsewhere
# may be unavailable here: exit status 3 then, still listed).
rc=0
"$mrac" robots > robots.log || rc=$?
[ "$rc" = 0 ] || [ "$rc" = 3 ] || { cat robots.log; fail "mrac robots exit status $rc"; }
grep -q "^robots by name (--robot NAME), from $share/models:" robots.log || { cat robots.log; fail "mrac robots: not the installed models"; }
for r in asimo g1 g1_23dof h1 talos; do grep -q "^  $r " robots.log || { cat robots.log; fail "mrac robots: $r not listed"; }; done
"$mrac" --version > version.log
grep -q "^models and data in $share (" version.log || { cat version.log; fail "--version: not the installed share folder"; }
"$mrac" run --help > help.log
grep -q "$share/models/asimo" help.log || { cat help.log; fail "--help: the default robot is not the installed one"; }
# (The work folder may itself be inside the source tree: its paths are set aside first.)
if sed "s|$work|<work>|g" help.log robots.log version.log | grep -q "$src"; then fail "the installed mrac names the source tree $src"; fi
# The override: MRAC_SHARE_DIR replaces the installed share folder.
MRAC_SHARE_DIR=$work/no-share "$mrac" robots > override.log || true
grep -q "from $work/no-share/models:" override.log || { cat override.log; fail "MRAC_SHARE_DIR not used"; }

# (b) a project of its own: find_package(mrac), the exported targets, one call into the libraries; and
# every installed header compiled there, with only what the package gives (one file including them all).
find "$prefix/include" -name '*.hpp' | sort | sed "s|^$prefix/include/\(.*\)|#include \"\1\"|" > "$work/all_headers.cpp"
[ "$(wc -l < "$work/all_headers.cpp")" -gt 50 ] || fail "the headers are not installed"
cfg=(-S "$src/tests/install_consumer" -B "$work/consumer" -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$prefix"
     -DCMAKE_CXX_COMPILER="$cxx" -DCONSUMER_ALL_HEADERS="$work/all_headers.cpp")
[ -n "$launcher" ] && cfg+=(-DCMAKE_CXX_COMPILER_LAUNCHER="$launcher")
cmake "${cfg[@]}" > consumer-configure.log 2>&1 || { cat consumer-configure.log; fail "consumer: configure"; }
cmake --build "$work/consumer" > consumer-build.log 2>&1 || { cat consumer-build.log; fail "consumer: build"; }
MRAC_SHARE_DIR=$share "$work/consumer/consumer" || fail "consumer: run"
echo "install check: passed (prefix $prefix)"
