#!/usr/bin/env bash
# The fidelity corpus: artist-made models from Debian's sweethome3d-furniture (OBJ with MTL
# materials and textures; CC-0 and CC-BY, see each catalogue's LICENSE.TXT), 16 AC3D models
# from crrcsim-data (GPL) and 12 models in other formats from assimp-testmodels (Collada, glTF,
# 3DS, LightWave, STL, OBJ, AC3D; see its copyright file), never committed.
#
#   scenes/corpus.sh DIR [EVERY]
#
# Downloads the package with apt-get download (not installed), unpacks it into DIR/deb, and
# extracts a fixed sample of the catalogues' models into DIR/models: all catalogues' entries
# sorted by catalogue, category and model path, every EVERY-th (default 12, about 68 models,
# spread over every category by the sort). DIR/manifest.tsv lists them: model path (relative to
# DIR), catalogue, category, name, creator. Idempotent: a second run reuses what is there.
set -euo pipefail
dir=${1:?usage: scenes/corpus.sh DIR [EVERY]}
every=${2:-12}
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)
log() { printf '==> %s\n' "$*"; }

# unpack PACKAGE FOLDER INSIDE: the package's .deb downloaded into DIR (once) and unpacked
# into DIR/FOLDER (not installed) unless DIR/FOLDER/INSIDE is there already.
unpack() {
  local package=$1 folder=$2 inside=$3 deb
  deb=$(ls "$dir/${package}"_*.deb 2>/dev/null | head -1 || true)
  if [ -z "$deb" ]; then
    log "corpus: apt-get download $package into $dir"
    (cd "$dir" && apt-get download "$package" >/dev/null 2>"$dir/download.log") \
      || { cat "$dir/download.log" >&2; echo "corpus: apt-get download $package failed" >&2; exit 1; }
    deb=$(ls "$dir/${package}"_*.deb | head -1)
  fi
  if [ ! -d "$dir/$folder/$inside" ]; then
    log "corpus: unpacking $(basename "$deb") (not installing it)"
    rm -rf "${dir:?}/$folder" "$dir/$folder.tmp"
    dpkg-deb -x "$deb" "$dir/$folder.tmp"
    mv "$dir/$folder.tmp" "$dir/$folder"
  fi
}

unpack sweethome3d-furniture deb usr/share/sweethome3d/furniture
cat="$dir/deb/usr/share/sweethome3d/furniture"

# Every catalogue entry: catalogue, category, model path inside the .sh3f, name, creator.
entries="$dir/entries.tsv"
: >"$entries.tmp"
for f in "$cat"/*.sh3f; do
  c=$(basename "$f" .sh3f)
  unzip -p "$f" PluginFurnitureCatalog.properties | tr -d '\r' | awk -F= -v c="$c" '
    /^(model|category|name|creator)#[0-9]+=/ {
      split($1, k, "#"); v = substr($0, length($1) + 2); a[k[2], k[1]] = v; n[k[2]] = 1 }
    END { for (i in n) if (a[i, "model"] != "")
            printf "%s\t%s\t%s\t%s\t%s\n", c, a[i, "category"], a[i, "model"], a[i, "name"], a[i, "creator"] }' >>"$entries.tmp"
done
LC_ALL=C sort -t $'\t' -k1,1 -k2,2 -k3,3 "$entries.tmp" >"$entries"
rm -f "$entries.tmp"

manifest="$dir/manifest.tsv"
: >"$manifest.tmp"
i=0
while IFS=$'\t' read -r c category model name creator; do
  i=$((i + 1))
  [ $(((i - 1) % every)) -eq $((every / 2)) ] || continue
  folder=${model%/*}
  folder=${folder#/}
  out="models/$c/$folder"
  if [ ! -f "$dir/$out/.complete" ]; then
    rm -rf "${dir:?}/$out"
    mkdir -p "$dir/$out"
    unzip -q -o -j "$cat/$c.sh3f" "$folder/*" -d "$dir/$out"
    touch "$dir/$out/.complete"
  fi
  printf '%s\t%s\t%s\t%s\t%s\n' "$out/${model##*/}" "$c" "$category" "$name" "$creator" >>"$manifest.tmp"
done <"$entries"

# A second source, another format and other makers: AC3D models from Debian's crrcsim-data (model
# aircraft, helicopters and field scenery; GPL, see its copyright file), a fixed list, each with
# the textures it names copied beside it (the package keeps them in a sibling folder).
unpack crrcsim-data crrcsim usr/share/games/crrcsim/objects
share="$dir/crrcsim/usr/share/games/crrcsim"
while IFS=$'\t' read -r model category name; do
  out="models/crrcsim/$model"
  if [ ! -f "$dir/$out/.complete" ]; then
    rm -rf "${dir:?}/$out"
    mkdir -p "$dir/$out"
    cp "$share/objects/$model.ac" "$dir/$out/"
    # Texture names as the file gives them, some with a Windows path: the file name alone.
    { grep -a '^texture ' "$share/objects/$model.ac" || true; } | sed 's/^texture "\(.*\)".*/\1/; s|.*[/\\]||' | sort -u |
      while read -r t; do
        for d in textures objects; do
          if [ -f "$share/$d/$t" ]; then cp "$share/$d/$t" "$dir/$out/"; break; fi
        done
      done
    touch "$dir/$out/.complete"
  fi
  printf '%s\t%s\t%s\t%s\t%s\n' "$out/$model.ac" crrcsim "$category" "$name" CRRCSim >>"$manifest.tmp"
done <<'LIST'
PilatusB4	Aircraft	Glider
sovereign	Aircraft	Sport plane
biplane2	Aircraft	Biplane
Erwin	Aircraft	Glider
supra	Aircraft	Glider
zagi	Aircraft	Flying wing
heli	Helicopters	Helicopter
copter3	Helicopters	Quadcopter
table	Field	Table
trashcan	Field	Trash can
hut	Field	Hut
outhouse	Field	Outhouse
log	Field	Log
populus_nigra_H	Field	Poplar
freqboard	Field	Frequency board
k2	Aircraft	Model aircraft
LIST

# A third source, the formats users bring besides OBJ and AC3D (Collada scenes with their own
# lights and cameras, glTF, 3DS, LightWave, STL): a fixed list of the modelled objects among
# assimp-testmodels' files, read in place (their textures lie beside them). Its animated MD2
# characters are left out: a static imposter holds one frame (doc/design.md, Known limits).
unpack assimp-testmodels assimp usr/share/assimp/models
while IFS=$'\t' read -r path category name; do
  printf '%s\t%s\t%s\t%s\t%s\n' "assimp/usr/share/assimp/models/$path" assimp "$category" "$name" assimp >>"$manifest.tmp"
done <<'LIST'
glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb	Machines	Engine
Collada/duck.dae	Figures	Duck
Collada/teapots.DAE	Kitchen	Teapots
Collada/COLLADA.dae	Figures	Logo scene
Collada/earthCylindrical.DAE	Figures	Globe
OBJ/spider.obj	Figures	Spider
OBJ/regr01.obj	Machines	Regression object
3DS/fels.3ds	Field	Rock
3DS/test1.3ds	Machines	3DS scene
AC/Wuson.ac	Figures	Wuson
LWO/LWO2/UglyVertexColors.lwo	Figures	Vertex colours
STL/Spider_ascii.stl	Figures	Spider (STL)
LIST
mv "$manifest.tmp" "$manifest"
log "corpus: $(wc -l <"$manifest") models ($(grep -c $'\tcrrcsim\t' "$manifest") from crrcsim-data, $(grep -c $'\tassimp\t' "$manifest") from assimp-testmodels) in $manifest"
