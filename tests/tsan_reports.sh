#!/usr/bin/env bash
# Reads ThreadSanitizer logs (log_path=...) and sorts each report by who made the access: the
# project's code, or the uninstrumented libraries under it (OSG, Mesa, the C++ runtime).
# A report is the project's when the innermost frame of an access stack (or of a mutex report's
# first stack) that is not TSan's, the C++ standard library's or libc's is in the project: a
# source file under SOURCE_DIR or one of its binaries. Allocation and thread-creation stacks do
# not count (every main-thread stack passes through main()).
# Usage: tsan_reports.sh SOURCE_DIR LOG...   Exit 1 when a report is the project's (each printed).
set -euo pipefail
src=$1
shift
[ $# -gt 0 ] || { echo "tsan_reports.sh: no log files given" >&2; exit 2; }
awk -v src="$src/" '
function flush(   i) {
  if (!inblock) return
  total++
  if (ours) { own++; printf "%s", block; print "==================" }
  else other[summary]++
  inblock = 0; block = ""; ours = 0; summary = ""
}
/^==================$/ { flush(); next }
/^WARNING: ThreadSanitizer:/ { flush(); inblock = 1; check = 1; decided = 0; block = $0 "\n"; next }
!inblock { next }
{ block = block $0 "\n" }
/^SUMMARY:/ { summary = $0; sub(/^SUMMARY: ThreadSanitizer: /, "", summary); next }
/^ *#[0-9]+ / {
  if (!check || decided) next
  if ($0 ~ /libtsan|sanitizer_common|\/usr\/include\/c\+\+|libstdc\+\+|libc\.so/) next
  decided = 1
  if (index($0, src) > 0 || $0 ~ /\((libosgRelief[^ ]*|osgrelief[a-z]*|osgdb_relief\.so|osgdb_gltf\.so)\+0x/) ours = 1
  next
}
/^ *$/ { next }
{
  # A new stack begins: count it only if it is an access (not an allocation or a thread start).
  check = ($0 !~ /allocated by|created by|created at|Location is|is already destroyed|failed to restore/)
  decided = 0
}
END {
  flush()
  printf "ThreadSanitizer: %d report(s), %d in the project'"'"'s code\n", total, own
  for (s in other) printf "  outside the project (%d): %s\n", other[s], s
  exit own > 0
}' "$@"
