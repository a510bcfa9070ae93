#!/bin/sh
# Loads a viewer page (io/map_viewer.hpp) in headless Chromium in its #selftest mode and checks
# what a user would see: no error reached the page or the console, the first frame is not
# blank, the legend holds the run's keyframe count; then takes a screenshot.
#   viewer_selftest.sh PAGE.html RUN.json SCREENSHOT.png
# RUN.json holds the run's final JSON line ("keyframes":N). Exits 77 (CTest: skipped) without
# a Chromium; every browser call has a timeout, so that a hung browser fails instead of waiting.
set -u
page=$1 run_json=$2 screenshot=$3
browser=$(command -v chromium || command -v chromium-browser || command -v google-chrome || true)
if [ -z "$browser" ]; then
  echo "SKIP: no chromium on PATH (tools/install-deps.sh installs it)"
  exit 77
fi
fail() { echo "FAIL: $*"; exit 1; }
[ -s "$page" ] || fail "no page at $page"
keyframes=$(grep -o '"keyframes":[0-9]*' "$run_json" | head -n 1 | cut -d: -f2)
[ -n "$keyframes" ] || fail "no keyframe count in $run_json"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# Headless Chromium has no GPU here: WebGL runs on SwiftShader through ANGLE, which newer
# versions allow only when asked (--enable-unsafe-swiftshader). A profile of its own per call
# keeps two runs (or a user's browser) from sharing a lock. Containers often give /dev/shm a few
# MB only: --disable-dev-shm-usage keeps Chromium's shared memory in /tmp instead.
run_browser() {
  profile=$1
  shift
  timeout 90 "$browser" --headless=new --no-sandbox --disable-dev-shm-usage \
    --use-angle=swiftshader --enable-unsafe-swiftshader \
    --user-data-dir="$work/profile$profile" --no-first-run --hide-scrollbars --window-size=1200,800 \
    --enable-logging=stderr --v=0 "$@"
}
url="file://$(realpath "$page")#selftest"
run_browser 1 --dump-dom "$url" >"$work/dom.html" 2>"$work/console.log" || fail "chromium --dump-dom failed or timed out"
result=$(grep -o 'selftest keyframes=[^<]*' "$work/dom.html" | head -n 1)
echo "$result"
[ -n "$result" ] || fail "the page wrote no selftest line (its script did not run)"
echo "$result" | grep -q ' errors=0' || fail "errors in the page: $result"
if grep -E 'Uncaught|CONSOLE.*[Ee]rror' "$work/console.log"; then fail "errors on the console"; fi
drawn=$(echo "$result" | sed 's/.*drawn_pixels=\([0-9]*\).*/\1/')
[ "$drawn" -gt 500 ] || fail "the first frame is blank ($drawn pixels drawn)"
grep -q "<tr><th>keyframes</th><td>$keyframes</td></tr>" "$work/dom.html" ||
  fail "the legend does not hold the run's $keyframes keyframes"
run_browser 2 --screenshot="$screenshot" "$url" >/dev/null 2>&1 || fail "chromium --screenshot failed or timed out"
[ -s "$screenshot" ] || fail "no screenshot at $screenshot"
echo "PASS: $keyframes keyframes in the legend, $drawn pixels drawn, screenshot $screenshot"
