#!/bin/sh
# Measures a report page's layout in a real headless Chromium at a window width (issue 24
# item 6): whether the document is wider than the window (it would scroll sideways) and which
# inline <svg> plots stick out of the window or of their own box (a figure column clips them).
#
#   chromium_layout.sh PAGE_HTML WIDTH
#
# Prints one line: `viewport=W document=D svgs=N outside=I:L..R,...` (D = the document's
# scrollWidth; each plot I whose bounding box leaves [0, W] or its parent's box, with its left
# and right edges).
# The report has no script, so the measuring one goes into a copy beside the page (same
# directory: the relative images load as they do for the page). Exit 1 when the browser fails
# or prints nothing, 3 when there is no Chromium (callers treat that as a failure).
set -u
if [ $# -ne 2 ]; then
  echo "usage: $0 PAGE_HTML WIDTH" >&2
  exit 2
fi
page=$1
width=$2
browser=$(command -v chromium || command -v chromium-browser || command -v google-chrome || true)
if [ -z "$browser" ]; then
  echo "chromium_layout: no chromium on PATH (apt-get install chromium)" >&2
  exit 3
fi
case $page in
  /*) abs=$page ;;
  *) abs=$(pwd)/$page ;;
esac
copy=$(dirname "$abs")/.wc-layout-$$.html
profile=$(mktemp -d "${TMPDIR:-/tmp}/warpcheck-chromium.XXXXXX")
trap 'rm -rf "$profile" "$copy"' EXIT
# Appended after </html>: a browser parses it into the body and runs it once the page is built.
{
  cat "$abs"
  cat <<'SCRIPT'
<script>
const w = window.innerWidth, d = document.documentElement.scrollWidth, bad = [];
const svgs = document.querySelectorAll("svg");
svgs.forEach((s, i) => { const r = s.getBoundingClientRect(), c = s.parentElement.getBoundingClientRect();
  if (r.left < -0.5 || r.right > w + 0.5 || r.right > c.right + 0.5)
    bad.push(i + ":" + r.left.toFixed(1) + ".." + r.right.toFixed(1)); });
const p = document.createElement("pre"); p.id = "wc-layout";
p.textContent = "viewport=" + w + " document=" + d + " svgs=" + svgs.length + " outside=" + bad.join(",");
document.body.appendChild(p);
</script>
SCRIPT
} >"$copy"
out=$(timeout 60 "$browser" --headless --no-sandbox --disable-gpu --no-first-run \
  --disable-background-networking --disable-component-update --hide-scrollbars \
  --user-data-dir="$profile/user-data" --window-size="$width,1000" --dump-dom "file://$copy" \
  2>"$profile/stderr.txt" | grep -o 'viewport=[0-9][^<]*')
if [ -z "$out" ]; then
  echo "chromium_layout: no measurement from the browser" >&2
  tail -n 20 "$profile/stderr.txt" >&2
  exit 1
fi
echo "$out"
