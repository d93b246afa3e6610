#!/usr/bin/env bash
# examples/gpu-bench.sh BUNDLE OUT [--quick]: the benchmarks a GPU run needs, from a bundle made
# by ./run.sh bundle BUNDLE (examples/bundle.sh), each writing markdown (and CSV where it has one)
# into OUT, with a log of what ran and how long it took (OUT/gpu-bench.log). Meant to finish in
# under 8 minutes on a GPU:
#   osgreliefbench --gpu           GPU time (timer queries) and iterations per covered pixel of each
#                                  method, 800x600, beside the mesh
#   osgreliefbench --report        every method against the mesh on a subset (terrain and car,
#                                  32^2..256^2, 45 degrees), Fig. 12
#   osgreliefbench --fidelity --quick   imposter against mesh on a few corpus models (an archetype
#                                  without CORPUS=dir), 14 directions
#   osgreliefcity --bench          the city at 1920x1080, automatic against always-mesh and always-
#                                  imposter, and the same with --big (10,000 buildings)
# --quick: small sizes and few frames, to check the script itself on a CPU rasterizer.
# Environment: CORPUS (a fidelity corpus, ./run.sh corpus), FRAMES (city frames, default 60).
set -euo pipefail

bundle=${1:?usage: examples/gpu-bench.sh BUNDLE OUT [--quick]}
out=${2:?usage: examples/gpu-bench.sh BUNDLE OUT [--quick]}
quick=${3:-}
[ -x "$bundle/run" ] || { echo "gpu-bench.sh: $bundle/run not found (make the bundle with ./run.sh bundle $bundle)" >&2; exit 1; }
mkdir -p "$out"
out=$(cd "$out" && pwd)
run="$bundle/run"
log="$out/gpu-bench.log"
: >"$log"

width=1920 height=1080 frames=${FRAMES:-60} resolutions=32,64,128,256 big=--big
if [ "$quick" = "--quick" ]; then
  width=320 height=180 frames=2 resolutions=32 big=""
elif [ -n "$quick" ]; then
  echo "gpu-bench.sh: unknown option '$quick' (only --quick)" >&2
  exit 2
fi

# step NAME COMMAND...: runs it, its output into OUT/NAME.txt, its time into the log; a failure
# stops the script with the step's last lines.
step() {
  local name=$1
  shift
  local t0=$SECONDS
  echo "==> $name: $*" | tee -a "$log"
  if ! "$@" >"$out/$name.txt" 2>&1; then
    tail -20 "$out/$name.txt" >&2
    echo "gpu-bench.sh: step $name failed (its output: $out/$name.txt)" >&2
    exit 1
  fi
  echo "    $name: $((SECONDS - t0)) s" | tee -a "$log"
}

start=$SECONDS
step gpu "$run" osgreliefbench --gpu ${quick:+--quick} --markdown "$out/gpu.md"
step report "$run" osgreliefbench --report --quick --resolutions "$resolutions" --markdown "$out/report.md" --csv "$out/report.csv"
fidelity=(--fidelity --quick --markdown "$out/fidelity.md" --csv "$out/fidelity.csv")
[ -n "${CORPUS:-}" ] && fidelity+=(--corpus "$CORPUS")
step fidelity "$run" osgreliefbench "${fidelity[@]}"
city=(--bench --frames "$frames" --width "$width" --height "$height" --cache "$out/city-cache")
step city "$run" osgreliefcity "${city[@]}" --markdown "$out/city.md" --csv "$out/city.csv" --out "$out/city.png"
if [ -n "$big" ]; then
  step city-big "$run" osgreliefcity "${city[@]}" --big --markdown "$out/city-big.md" --csv "$out/city-big.csv" --out "$out/city-big.png"
fi
echo "gpu-bench: done in $((SECONDS - start)) s; results in $out" | tee -a "$log"
