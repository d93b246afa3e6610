#!/usr/bin/env bash
# ctest bundle_runs_alone: examples/bundle.sh makes the carried bundle from this build; a copy of
# it in an empty directory, run with a bare environment (no OSG_LIBRARY_PATH, no build paths),
# resolves every library inside itself but the C library's and the GL driver's, and bakes and
# draws a small city on this machine's GL.
# bundle_check.sh SOURCE_DIR BUILD_DIR WORK_DIR
set -euo pipefail
src=$1 build=$2 work=$3
rm -rf "$work"
mkdir -p "$work"
bash "$src/examples/bundle.sh" "$build" "$work/bundle"
cp -a "$work/bundle" "$work/copy"
rm -rf "$work/bundle"
copy="$work/copy"
outside=$(env -i LD_LIBRARY_PATH="$copy/lib" ldd "$copy/bin/"* "$copy/lib/"*.so* "$copy/lib/"osgPlugins-*/*.so |
          awk '$2 == "=>" { print $3 }' | sort -u | grep -v "^$copy/" |
          grep -Ev '/(ld-linux[^/]*|libc|libm|libpthread|libdl|librt|libresolv|libGL|libEGL|libOpenGL|libGLX|libGLdispatch)\.so[^/]*$' || true)
if [ -n "$outside" ]; then
  echo "bundle_check: the bundle resolves these outside itself: $outside" >&2
  exit 1
fi
cd "$work"
env -i PATH=/usr/bin:/bin HOME="$work" "$copy/run" osgreliefcity --headless --buildings 24 --archetypes 2 --frames 2 \
  --width 160 --height 90 --cache "$work/cache" --out "$work/city.png"
[ -s "$work/city.png" ] || { echo "bundle_check: no picture written" >&2; exit 1; }
env -i PATH=/usr/bin:/bin HOME="$work" "$copy/run" osgreliefbench --help >/dev/null
echo "bundle_check: the bundle runs alone ($(du -sh "$copy" | cut -f1))"
