#!/bin/sh
# Loads a report's index.html in a real headless Chromium and saves a screenshot (issue 5).
#
#   chromium_check.sh INDEX_HTML SCREENSHOT_PNG [WIDTH,HEIGHT]
#
# Exit 0: the page loaded, the browser logged no console message (the report has no script, so
# any console line — an uncaught error, a failed load — is a defect) and the screenshot exists.
# Exit 1: a console message, no screenshot, or the browser failed or timed out (60 s).
# Exit 3: no Chromium on this machine. Callers must treat that as a failure, not a skip: CI
# installs Debian's `chromium` (.ci/setup.sh).
set -u
if [ $# -lt 2 ]; then
  echo "usage: $0 INDEX_HTML SCREENSHOT_PNG [WIDTH,HEIGHT]" >&2
  exit 2
fi
html=$1
shot=$2
size=${3:-1200,1600}
browser=$(command -v chromium || command -v chromium-browser || command -v google-chrome || true)
if [ -z "$browser" ]; then
  echo "chromium_check: no chromium on PATH (apt-get install chromium)" >&2
  exit 3
fi
case $html in
  /*) abs=$html ;;
  *) abs=$(pwd)/$html ;;
esac
profile=$(mktemp -d "${TMPDIR:-/tmp}/warpcheck-chromium.XXXXXX")
trap 'rm -rf "$profile"' EXIT
log=$profile/stderr.txt
rm -f "$shot"
# A private profile, no first-run UI, no background network or component updates: the page is
# the only thing loaded, from file://, so the check works offline.
timeout 60 "$browser" --headless --no-sandbox --disable-gpu --no-first-run \
  --disable-background-networking --disable-component-update --hide-scrollbars \
  --user-data-dir="$profile/user-data" --screenshot="$shot" --window-size="$size" \
  --enable-logging=stderr --v=0 "file://$abs" 2>"$log" >/dev/null
rc=$?
if [ $rc -ne 0 ]; then
  echo "chromium_check: browser exited with $rc" >&2
  tail -n 20 "$log" >&2
  exit 1
fi
if grep -E ':CONSOLE|Uncaught' "$log" >&2; then
  echo "chromium_check: console messages while loading $html" >&2
  exit 1
fi
if [ ! -s "$shot" ]; then
  echo "chromium_check: no screenshot written to $shot" >&2
  exit 1
fi
exit 0
