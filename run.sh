#!/usr/bin/env bash
# osgRelief set-up. Two commands, each complete on a fresh Debian bookworm machine:
#   ./run.sh demo   install what is needed, build, bake the city and show it
#   ./run.sh test   install what is needed, build, and run the whole test suite (ctest)
# and, for development and CI (not set-up commands):
#   ./run.sh corpus    fetch and cache the fidelity corpus in $BUILD_DIR/corpus (scenes/corpus.sh)
#   ./run.sh sanitize  the unit and gl tests under AddressSanitizer and UndefinedBehaviorSanitizer
#                      (in $SAN_DIR, default build-asan), then libFuzzer on the .relief and glTF
#                      readers (clang, in $FUZZ_DIR, default build-fuzz, FUZZ_SECONDS each)
#   ./run.sh tsan      the city with two views on two threads under ThreadSanitizer (in $TSAN_DIR,
#                      default build-tsan, TSAN_FRAMES frames, default 60); reports sorted
#   ./run.sh bundle DIR   build, then put into DIR what the benchmarks need on another x86-64 Linux
#                      machine with a GL driver and none of these packages (examples/bundle.sh;
#                      DIR/run PROGRAM runs one; examples/gpu-bench.sh DIR OUT runs the benchmarks)
# Environment: BUILD_DIR (default ./build), JOBS (default 2), BUILD_TYPE (default RelWithDebInfo).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"

BUILD_DIR=${BUILD_DIR:-build}
JOBS=${JOBS:-2}
BUILD_TYPE=${BUILD_TYPE:-RelWithDebInfo}

# Debian bookworm packages only (doc/design.md, Product and dependencies). openimageio-tools is there because
# OpenImageIO's CMake package refers to its programs; gnuplot-nox draws the report's plot;
# zlib deflates the .relief assets; unzip opens the fidelity corpus's catalogues; GNU parallel runs osgreliefize's shards side by side
# in the builder's test (the way a user spreads a bake over a batch system).
PACKAGES=(
  build-essential cmake pkg-config
  libopenscenegraph-dev openscenegraph
  libglm-dev libtinygltf-dev zlib1g-dev
  libopenimageio-dev openimageio-tools
  libegl-dev libegl-mesa0 libgl1-mesa-dri libgl-dev
  libgtest-dev libbenchmark-dev
  gnuplot-nox
  unzip parallel
)

log() { printf '==> %s %s\n' "$(date +%T)" "$*"; }

install_packages() {
  local missing=()
  for p in "${PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -eq 0 ]; then
    log "Debian packages: all ${#PACKAGES[@]} present"
    return
  fi
  log "Debian packages: installing ${missing[*]}"
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "run.sh: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
    sudo=sudo
  fi
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -q
  $sudo apt-get install -y -q --no-install-recommends "${PACKAGES[@]}"
}

# configure DIR [cmake options...]: its output goes to DIR.configure.log, shown if it fails.
configure() {
  local dir=$1
  shift
  cmake -S . -B "$dir" "$@" >"$dir.configure.log" 2>&1 \
    || { cat "$dir.configure.log" >&2; echo "run.sh: configure failed" >&2; exit 1; }
}

configure_and_build() {
  log "configure ($BUILD_TYPE) in $BUILD_DIR"
  configure "$BUILD_DIR" -DCMAKE_BUILD_TYPE="$BUILD_TYPE"
  log "build with $JOBS jobs"
  cmake --build "$BUILD_DIR" -j "$JOBS"
}

# The fidelity corpus (doc/design.md, Measurement) in $BUILD_DIR/corpus: a fixed sample of
# Debian's sweethome3d-furniture, downloaded (not installed) and unpacked; never committed.
fetch_corpus() {
  scenes/corpus.sh "$BUILD_DIR/corpus"
}

cmd=${1:-}
case "$cmd" in
  demo)
    install_packages
    configure_and_build
    # The default city: 1,000 buildings from 20 archetypes, each a ReliefLOD. Bakes are cached
    # in $BUILD_DIR/city-cache, so a second demo re-bakes only what changed.
    city=("$BUILD_DIR/examples/osgreliefcity" --cache "$BUILD_DIR/city-cache")
    if [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ]; then
      log "city viewer in a window (h: keys; Esc quits)"
      "${city[@]}"
    else
      log "no display: the city headless through EGL, 30 frames along the camera path"
      "${city[@]}" --headless --frames 30 --out "$BUILD_DIR/city.png"
      log "picture: $BUILD_DIR/city.png"
    fi
    ;;
  test)
    install_packages
    configure_and_build
    # The fidelity corpus for bench_fidelity_quick: fetched once and cached. Without the
    # registry the test measures a city archetype instead, and says so.
    fetch_corpus || log "corpus: not fetched; bench_fidelity_quick measures a city archetype instead"
    log "ctest"
    ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS"
    ;;
  corpus)
    install_packages
    fetch_corpus
    log "corpus: $(wc -l <"$BUILD_DIR/corpus/manifest.tsv") models in $BUILD_DIR/corpus; measure them with"
    log "  OSG_LIBRARY_PATH=$BUILD_DIR/lib $BUILD_DIR/examples/osgreliefbench --fidelity --corpus $BUILD_DIR/corpus --archetypes 4 --objects"
    ;;
  sanitize)
    # CI's second stage (not one of the two set-up commands): the unit and gl tests again in a
    # tree built with AddressSanitizer and UndefinedBehaviorSanitizer, leak checking on.
    # intercept_tls_get_addr=0: up to GCC 13 the runtime's __tls_get_addr interceptor takes a
    # dynamic TLS block that happens to start 16 bytes into a page for a pre-2.25 glibc header and
    # reads the words before it; Mesa's driver (dlopen'ed, with TLS) makes that likely, and
    # LeakSanitizer's tracer then crashes at exit (signal 11) after the test has passed. A test is
    # still run a second time if the first fails.
    install_packages
    SAN_DIR=${SAN_DIR:-build-asan}
    log "configure with -fsanitize=address,undefined in $SAN_DIR"
    # -O1 -g1: the sanitizers' own advice (-O1 keeps reports exact), line tables enough for their
    # stack traces, and a faster build than RelWithDebInfo's -O2 -g (CI's time counts). No
    # benchmarks: this stage runs none (osgreliefbench's command line is checked in the plain one).
    configure "$SAN_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" \
      -DOSGRELIEF_SANITIZE=address,undefined -DOSGRELIEF_BUILD_BENCHMARKS=OFF
    cmake --build "$SAN_DIR" -j "$JOBS"
    log "ctest -L 'unit|gl' under the sanitizers"
    # city_memory_cycles is left to the plain stage: under ASan's quarantine its resident-memory
    # figures say nothing, and it is the longest test (3 minutes). So are the shading test of every
    # material case and the image-error test of the imposters against their meshes (100 s and 76 s
    # here): they check what llvmpipe draws, and the bake code they run is run under the
    # sanitizers by the other bake tests. So is the city bake's cache test (64 s here): the paged
    # city's test and the builder's bake and reuse the same cache code. So are six more image
    # tests of 40-90 s each under the sanitizers, each beside a shorter one that runs the same bake
    # code: the window's reveal and the glass enclosure (what lies behind glass), the culled side
    # seen through (a culled part under glass), cut-out cards edge-on (a blended cut-out card), the
    # cover's shading (the hull that holds every part) and auto's choice (a poor bake that says
    # so); and the highlight of a coarse ball lit per vertex, a shader's figure on a bake whose
    # code (the vertex-normal pass included) the smoothed box's test runs: CI's whole run must
    # stay under 30 minutes.
    # malloc_context_size=8: shorter allocation stacks in reports, a faster allocator (Mesa
    # allocates a lot); CI's time limit counts.
    refused='HeadlessContext.ForcedPlatformIsHonouredOrExplained|HeadlessContext.AContextBelowTheNeededVersionIsRefusedWithAReason'
    covered='Shading.AWindowsRevealTakesTheWallsColourNotThePanes|Shading.WhatGlassEnclosesShowsThroughIt|Hull.TheSideOfASurfaceTheMeshCullsIsSeenThrough|Hull.CutOutCardsSeenEdgeOnStayWhole|Hull.WhatTheCoverOpensIsShadedFromAViewThatSeesIt|Baker.AutoKeepsTheCandidateWithTheBestRenderedErrorWithinTheBudget|Shading.AHighlightWhereTheVertexNormalsDisagreeIsLitPerVertexAsTheMeshIs'
    ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:intercept_tls_get_addr=0:malloc_context_size=8 \
      UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
      ctest --test-dir "$SAN_DIR" -L 'unit|gl' -E "^(city_memory_cycles|Shading.ImpostersOfBoxesLookLikeTheirMeshesForEachMaterialCase|ImageError.ImpostersMatchTheirMeshes|CityBake.BakesEachArchetypeOnceAndReusesTheCache|$covered|$refused)\$" \
        --output-on-failure -j "$JOBS" --repeat until-pass:2
    # The two tests whose context Mesa refuses, without leak checking: Mesa 22.3.6-1+deb12u2's
    # swrast driver leaks 128 bytes when it refuses a context, and the driver is unloaded before
    # the leak check, so no suppression can name it. Memory errors are still checked.
    ASAN_OPTIONS=detect_leaks=0:abort_on_error=0:intercept_tls_get_addr=0:malloc_context_size=8 \
      UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
      ctest --test-dir "$SAN_DIR" -R "^($refused)\$" --output-on-failure
    # libFuzzer (clang) on the .relief and glTF readers, FUZZ_SECONDS each (default 30), from
    # the seed corpus those tests wrote and the past crashes in fuzz/regressions.
    PACKAGES=(clang libclang-rt-14-dev)
    install_packages
    FUZZ_DIR=${FUZZ_DIR:-build-fuzz}
    log "configure the fuzzers with clang in $FUZZ_DIR"
    CXX=clang++ configure "$FUZZ_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DOSGRELIEF_FUZZ=ON \
      -DOSGRELIEF_BUILD_TESTS=OFF -DOSGRELIEF_BUILD_EXAMPLES=OFF
    cmake --build "$FUZZ_DIR" -j "$JOBS" --target fuzz_relief fuzz_gltf
    for target in relief gltf; do
      corpus="$FUZZ_DIR/corpus/$target"
      mkdir -p "$corpus" "$FUZZ_DIR/artifacts"
      cp "$SAN_DIR/fuzz-corpus/$target/"* fuzz/regressions/$target/* "$corpus/" 2>/dev/null || true
      log "fuzz_$target for ${FUZZ_SECONDS:-30} s from $(ls "$corpus" | wc -l) seeds"
      if ! "$FUZZ_DIR/fuzz/fuzz_$target" -max_total_time="${FUZZ_SECONDS:-30}" -max_len=400000 -print_final_stats=1 \
          -artifact_prefix="$FUZZ_DIR/artifacts/" "$corpus" >"$FUZZ_DIR/fuzz_$target.log" 2>&1; then
        tail -40 "$FUZZ_DIR/fuzz_$target.log" >&2
        echo "run.sh: fuzz_$target found a crash; the input is in $FUZZ_DIR/artifacts" >&2
        exit 1
      fi
      grep -E "^Done|stat::number_of_executed_units" "$FUZZ_DIR/fuzz_$target.log" || true
    done
    ;;
  tsan)
    # CI's third stage: two views of a small city on CullThreadPerCameraDrawThreadPerContext for
    # TSAN_FRAMES frames (default 60) under ThreadSanitizer. Only the project is instrumented;
    # tests/tsan_reports.sh fails the stage on any report whose access is the project's code and
    # lists the others (OSG's, which is not instrumented). It runs on Mesa's softpipe: under TSan,
    # llvmpipe crashes on a draw thread within the first frames (a pointer read inside
    # swrast_dri.so). The archetypes are baked first by the ordinary build, on llvmpipe.
    install_packages
    [ -x "$BUILD_DIR/examples/osgreliefcity" ] || configure_and_build
    TSAN_DIR=${TSAN_DIR:-build-tsan}
    log "configure with -fsanitize=thread in $TSAN_DIR"
    configure "$TSAN_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" \
      -DOSGRELIEF_SANITIZE=thread -DOSGRELIEF_BUILD_TESTS=OFF
    cmake --build "$TSAN_DIR" -j "$JOBS" --target osgreliefcity
    city=(--buildings 24 --archetypes 6 --threshold 20 --width 128 --height 72 --cache "$TSAN_DIR/city-cache")
    log "bake the city's archetypes (ordinary build, llvmpipe)"
    "$BUILD_DIR/examples/osgreliefcity" "${city[@]}" --headless --frames 1 --out "$TSAN_DIR/baked.png" >/dev/null
    logs="$TSAN_DIR/tsan-logs"
    rm -rf "$logs"
    mkdir -p "$logs"
    log "two views, ${TSAN_FRAMES:-60} frames under ThreadSanitizer (softpipe)"
    GALLIUM_DRIVER=softpipe TSAN_OPTIONS="suppressions=$PWD/tests/tsan.supp log_path=$logs/report exitcode=0 halt_on_error=0" \
      "$TSAN_DIR/examples/osgreliefcity" "${city[@]}" --headless --views 2 --frames "${TSAN_FRAMES:-60}" --out "$TSAN_DIR/views.png"
    shopt -s nullglob
    reports=("$logs"/report.*)
    if [ ${#reports[@]} -eq 0 ]; then echo "ThreadSanitizer: 0 reports"; else tests/tsan_reports.sh "$PWD" "${reports[@]}"; fi
    ;;
  bundle)
    dest=${2:-}
    [ -n "$dest" ] || { echo "usage: ./run.sh bundle DIR" >&2; exit 2; }
    install_packages
    configure_and_build
    log "bundle in $dest"
    examples/bundle.sh "$BUILD_DIR" "$dest"
    log "run it with $dest/run PROGRAM [options]; the benchmarks: examples/gpu-bench.sh $dest OUT"
    ;;
  *)
    echo "usage: ./run.sh demo | test    (set-up: build, then the city or the test suite)" >&2
    echo "       ./run.sh corpus | sanitize | tsan | bundle DIR    (development and CI; see the header of run.sh)" >&2
    exit 2
    ;;
esac
