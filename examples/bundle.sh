#!/usr/bin/env bash
# examples/bundle.sh BUILD_DIR OUT_DIR: what the benchmarks need on another x86-64 Linux machine
# that has a GL driver and none of our Debian packages (./run.sh bundle DIR builds, then calls
# this): osgreliefbench, osgreliefcity, osgreliefbake, libosgRelief, our osgDB plugins and the
# OpenSceneGraph ones the programs load at run time, every shared library all of them load except
# the C library's and the GL driver's side (libGL, libEGL, libOpenGL, libGLX, libGLdispatch), debug
# information stripped, and OUT_DIR/run, which sets LD_LIBRARY_PATH and OSG_LIBRARY_PATH to the
# bundle and runs one of its programs:
#   OUT_DIR/run osgreliefcity --headless --frames 30 --out city.png
# Fails when the bundle is over 64 MiB or a library cannot be resolved.
set -euo pipefail

build=${1:?usage: examples/bundle.sh BUILD_DIR OUT_DIR}
out=${2:?usage: examples/bundle.sh BUILD_DIR OUT_DIR}
limit=$((64 * 1024 * 1024))

programs=(osgreliefbench osgreliefcity osgreliefbake)
for p in "${programs[@]}"; do
  [ -x "$build/examples/$p" ] || { echo "bundle.sh: $build/examples/$p is not built (./run.sh bundle builds it)" >&2; exit 1; }
done

# The OpenSceneGraph plugins the programs ask for at run time: .osgt/.osgb and their serializers
# (scenes, caches), PNG (pictures), OBJ with JPEG and PNG textures (the fidelity corpus).
osgPlugins=$(ls -d /usr/lib/x86_64-linux-gnu/osgPlugins-* 2>/dev/null | head -1)
[ -n "$osgPlugins" ] || { echo "bundle.sh: no OpenSceneGraph plugin directory under /usr/lib/x86_64-linux-gnu" >&2; exit 1; }
pluginDir=$(basename "$osgPlugins")
osgNeeded=(osgdb_osg osgdb_serializers_osg osgdb_png osgdb_jpeg osgdb_obj osgdb_glsl)

# A directory that holds anything but an earlier bundle is not emptied.
if [ -d "$out" ] && [ -n "$(ls -A "$out")" ] && [ ! -x "$out/run" ]; then
  echo "bundle.sh: $out exists and is not a bundle; give a new or empty directory (nothing written)" >&2
  exit 1
fi
rm -rf "$out"
mkdir -p "$out/bin" "$out/lib/$pluginDir"
for p in "${programs[@]}"; do cp "$build/examples/$p" "$out/bin/"; done
cp "$build/lib/$pluginDir/"*.so "$out/lib/$pluginDir/"
for p in "${osgNeeded[@]}"; do
  [ -f "$osgPlugins/$p.so" ] || { echo "bundle.sh: $osgPlugins/$p.so is missing" >&2; exit 1; }
  cp "$osgPlugins/$p.so" "$out/lib/$pluginDir/"
done

# Every library they load, resolved as this build resolves it (libosgRelief from the build),
# except the C library's and the GL driver's.
skip='^(linux-vdso|ld-linux|libc|libm|libpthread|libdl|librt|libresolv|libGL|libEGL|libOpenGL|libGLX|libGLdispatch)\.'
missing=0
while read -r name path; do
  if [ "$path" = "not" ]; then
    echo "bundle.sh: $name cannot be resolved" >&2
    missing=1
    continue
  fi
  [[ $name =~ $skip ]] && continue
  [ -e "$out/lib/$name" ] || cp -L "$path" "$out/lib/$name"
done < <(LD_LIBRARY_PATH="$build/src/osgRelief" ldd "$out/bin/"* "$out/lib/$pluginDir/"*.so 2>/dev/null |
         awk '$2 == "=>" { print $1, ($3 == "not" ? "not" : $3) }' | sort -u)
[ "$missing" = 0 ] || exit 1

chmod u+w "$out/bin/"* "$out/lib/"*.so* "$out/lib/$pluginDir/"*.so
strip --strip-debug "$out/bin/"* "$out/lib/"*.so* "$out/lib/$pluginDir/"*.so

cat >"$out/run" <<EOF
#!/usr/bin/env bash
# Runs one of the bundle's programs with only the bundle's libraries and plugins (and the
# machine's C library and GL driver): ./run osgreliefcity --headless --frames 30 --out city.png
set -euo pipefail
here=\$(cd "\$(dirname "\${BASH_SOURCE[0]}")" && pwd)
program=\${1:?usage: run osgreliefbench|osgreliefcity|osgreliefbake [options]}
shift
export LD_LIBRARY_PATH="\$here/lib\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}"
export OSG_LIBRARY_PATH="\$here/lib"
exec "\$here/bin/\$program" "\$@"
EOF
chmod +x "$out/run"

bytes=$(du -sb "$out" | cut -f1)
echo "bundle: $out, $(ls "$out/lib" | grep -c '\.so') libraries, $(ls "$out/lib/$pluginDir" | wc -l) plugins, $((bytes / 1024 / 1024)) MiB"
if [ "$bytes" -gt "$limit" ]; then
  echo "bundle.sh: $out is $bytes bytes, over the 64 MiB a carried bundle may take" >&2
  exit 1
fi
