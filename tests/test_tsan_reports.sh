#!/usr/bin/env bash
# ctest tsan_reports_classifier: tsan_reports.sh must fail on a race in the project's code (a
# real report from ReliefLOD with its per-camera lock removed) and pass OSG's own report (the
# one the CI run gives), naming both in its summary.
set -uo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
check() { if ! eval "$1"; then echo "FAILED: $1" >&2; exit 1; fi; }

out=$("$here/tsan_reports.sh" /SRC "$here/tsan-fixtures/osg-race.log"); rc=$?
check '[ $rc -eq 0 ]'
check '[[ "$out" == *"1 report(s), 0 in the project'"'"'s code"* ]]'
check '[[ "$out" == *"outside the project (1): data race"*"osg::FrameBufferObject::apply"* ]]'

out=$("$here/tsan_reports.sh" /SRC "$here/tsan-fixtures/osg-race.log" "$here/tsan-fixtures/project-race.log"); rc=$?
check '[ $rc -eq 1 ]'
check '[[ "$out" == *"2 report(s), 1 in the project'"'"'s code"* ]]'
check '[[ "$out" == *"osgRelief::ReliefLOD::traverse"* ]]'

# The same report with its frames moved under another source tree is not the project's by path,
# but still by its binary (libosgRelief.so).
out=$("$here/tsan_reports.sh" /ELSEWHERE "$here/tsan-fixtures/project-race.log"); rc=$?
check '[ $rc -eq 1 ]'
# With the project's frames gone (paths and binaries), nothing is left that is the project's.
out=$(sed 's|/SRC/|/other/|; s|libosgRelief.so.0|libother.so|' "$here/tsan-fixtures/project-race.log" |
      "$here/tsan_reports.sh" /SRC /dev/stdin); rc=$?
check '[ $rc -eq 0 ]'

"$here/tsan_reports.sh" /SRC 2>/dev/null; rc=$?
check '[ $rc -eq 2 ]'
echo "tsan_reports.sh: all checks passed"
