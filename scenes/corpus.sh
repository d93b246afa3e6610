#!/usr/bin/env bash
# The fidelity corpus: artist-made models from Debian's sweethome3d-furniture (OBJ with MTL
# materials and textures; CC-0 and CC-BY, see each catalogue's LICENSE.TXT), never committed.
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

deb=$(ls "$dir"/sweethome3d-furniture_*.deb 2>/dev/null | head -1 || true)
if [ -z "$deb" ]; then
  log "corpus: apt-get download sweethome3d-furniture into $dir"
  (cd "$dir" && apt-get download sweethome3d-furniture >/dev/null 2>"$dir/download.log") \
    || { cat "$dir/download.log" >&2; echo "corpus: apt-get download failed" >&2; exit 1; }
  deb=$(ls "$dir"/sweethome3d-furniture_*.deb | head -1)
fi
cat="$dir/deb/usr/share/sweethome3d/furniture"
if [ ! -d "$cat" ]; then
  log "corpus: unpacking $(basename "$deb") (not installing it)"
  rm -rf "$dir/deb.tmp"
  dpkg-deb -x "$deb" "$dir/deb.tmp"
  mv "$dir/deb.tmp" "$dir/deb"
fi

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
mv "$manifest.tmp" "$manifest"
log "corpus: $(wc -l <"$manifest") models of $(wc -l <"$entries") in $manifest"
