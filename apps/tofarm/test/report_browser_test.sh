#!/usr/bin/env bash
# `tofarm report` in a real browser: a small simulated run (calibrate --results, evaluate
# --json, background, pick --results, calibrate --markerless --results on an arm with discs and its
# evaluate --json), the report with --compare, then Debian's headless Chromium opens it.
# Fails on a console error or uncaught exception, a section that did not render, a chart with
# no marks or an empty canvas, a missing image; saves a screenshot (report.png) in OUT.
# Also: calibrate's progress in a log (one line per phase), and report's bad input.
set -euo pipefail
bin=$1
out=$(realpath -m "$2")
rm -rf "$out"
mkdir -p "$out"
fail() { echo "report_browser_test: $*" >&2; exit 1; }

"$bin" calibrate --out "$out/calibration.yaml" --results "$out/calibration_results.json" \
  >"$out/calibrate.out" 2>"$out/calibrate.err" || fail "calibrate failed: $(tail -3 "$out/calibrate.err")"
grep -q "^calibrate: probe (step 1 of " "$out/calibrate.err" || fail "no progress line for the probe in calibrate's log"
grep -q "^calibrate: validation (step " "$out/calibrate.err" || fail "no progress line for the validation"
grep -q "^calibrate: done in " "$out/calibrate.err" || fail "no closing progress line"
if grep -q $'\r' "$out/calibrate.err"; then fail "carriage returns in a log"; fi
"$bin" evaluate --calibration "$out/calibration.yaml" --poses 30 --json >"$out/evaluation.json"
"$bin" background --scene scenes/pick_cylinder.yaml --frames 10 --out "$out/background.bg" >/dev/null
set +e
"$bin" pick --calibration "$out/calibration.yaml" --background "$out/background.bg" --scene scenes/pick_cylinder.yaml \
  --frames 10 --quiet --results "$out/pick_results.json" >"$out/pick.out" 2>&1
pick_exit=$?
set -e
[ "$pick_exit" -eq 0 ] || [ "$pick_exit" -eq 3 ] || fail "pick exited $pick_exit: $(cat "$out/pick.out")"
# The markerless calibration of an arm with discs, compared with the disc-based one (the page
# is what is tested here: the disc-based run is the default scene's).
set +e
"$bin" calibrate --markerless --scene scenes/markerless_discs.yaml --prior-camera-mm 120 860 200 \
  --prior-look-at-mm 100 0 100 --quiet --out "$out/markerless.yaml" --results "$out/markerless_results.json" \
  >"$out/markerless.out" 2>&1
ml_exit=$?
set -e
[ "$ml_exit" -eq 0 ] || fail "calibrate --markerless exited $ml_exit: $(tail -3 "$out/markerless.out")"
"$bin" evaluate --calibration "$out/markerless.yaml" --scene scenes/markerless_discs.yaml --poses 30 --json \
  >"$out/markerless_evaluation.json"
"$bin" report --calibration "$out/calibration_results.json" --evaluation "$out/evaluation.json" \
  --pick "$out/pick_results.json" --compare "$out/markerless_results.json" \
  --compare-evaluation "$out/markerless_evaluation.json" --out "$out/report.html" >/dev/null

# Bad input: one line, exit 1, no file.
set +e
msg=$("$bin" report --calibration "$out/calibration.yaml" --out "$out/bad.html" 2>&1)
code=$?
set -e
[ "$code" -eq 1 ] || fail "a calibration.yaml as --calibration exited $code"
[ "$(printf '%s\n' "$msg" | wc -l)" -eq 1 ] || fail "more than one line: $msg"
[ ! -e "$out/bad.html" ] || fail "a partial report was written"
set +e
msg=$(TOFARM_CHART_JS=/nonexistent/chart.js "$bin" report --calibration "$out/calibration_results.json" --out "$out/bad.html" 2>&1)
code=$?
set -e
[ "$code" -eq 1 ] && [[ "$msg" == *"Chart.js not found at /nonexistent/chart.js"* ]] || fail "missing Chart.js: exit $code: $msg"
[ ! -e "$out/bad.html" ] || fail "a report was written without Chart.js"
set +e
msg=$("$bin" report --calibration "$out/calibration_results.json" --compare "$out/markerless.yaml" --out "$out/bad.html" 2>&1)
code=$?
set -e
[ "$code" -eq 1 ] && [[ "$msg" == *"is a calibration file"* ]] || fail "a calibration.yaml as --compare: exit $code: $msg"
[ ! -e "$out/bad.html" ] || fail "a report was written with a bad --compare"

browser=$(command -v chromium-headless-shell || command -v chromium || true)
[ -n "$browser" ] || fail "no headless Chromium (Debian: chromium-headless-shell, scripts/install-deps.sh)"
flags=(--headless --disable-gpu --no-sandbox --disable-dev-shm-usage --hide-scrollbars --user-data-dir="$out/profile"
       --virtual-time-budget=3000)
# One run: the DOM after the page's script (its status) and the screenshot.
"$browser" "${flags[@]}" --enable-logging=stderr --v=0 --window-size=1400,1800 --screenshot="$out/report.png" \
  --dump-dom "file://$out/report.html" >"$out/dom.html" 2>"$out/chromium.log" \
  || fail "chromium failed: $(tail -3 "$out/chromium.log")"
[ -s "$out/report.png" ] || fail "no screenshot"

python3 - "$out" <<'PY'
import html, json, re, sys
out = sys.argv[1]
dom = open(out + "/dom.html", encoding="utf-8").read()
log = open(out + "/chromium.log", encoding="utf-8", errors="replace").read()
problems = []
m = re.search(r'<pre id="report-status">(.*?)</pre>', dom, re.S)
if not m:
    sys.exit("report_browser_test: no report-status in the page")
status = json.loads(html.unescape(m.group(1)))
if status.get("state") != "done":
    problems.append("the page's script did not finish: %s" % status.get("state"))
for e in status.get("errors", []):
    problems.append("page error: " + e)
for line in log.splitlines():
    if "CONSOLE" in line and ("Uncaught" in line or "rror" in line):
        problems.append("console: " + line.strip())
sections = ["verdict", "parameters", "gates", "sweeps", "space", "capture", "pick", "validation", "comparison",
            "provenance"]
for s in sections:
    if status.get("sections", {}).get(s) != "ok":
        problems.append("section %s: %s" % (s, status.get("sections", {}).get(s)))
    if 'id="%s"' % s not in dom:
        problems.append("section %s missing from the page" % s)
charts = status.get("charts", {})
expected = ["space-3d", "validation-chart", "tcp-histogram", "comparison-chart"] + ["sweep-" + j for j in ("base", "shoulder", "elbow", "wrist")] \
    + ["residual-" + j for j in ("base", "shoulder", "elbow", "wrist")]
for c in expected:
    if c not in charts:
        problems.append("chart %s missing" % c)
for c, v in charts.items():
    if v["marks"] <= 0:
        problems.append("chart %s has no marks" % c)
    if v["ink"] <= 0:
        problems.append("chart %s: empty canvas" % c)
if status.get("images", 0) < 5:
    problems.append("%d images drawn, expected 5 (amplitude, range; pick: amplitude, mask, range)" % status.get("images", 0))
cmp = dom[dom.find('id="comparison"'):dom.find('id="provenance"')]
if "markerless (shape fit)" not in cmp or "no evaluation given" in cmp or "turns the base frame by" not in cmp:
    problems.append("the comparison section lacks the markerless run, a truth figure or the rotation")
if re.search(r'(src|href)="https?:', dom):
    problems.append("the page refers to the network")
for p in problems:
    print("report_browser_test: " + p, file=sys.stderr)
if problems:
    sys.exit(1)
print("report_browser_test: %d charts (%s marks), %d images, screenshot %s/report.png" % (
    len(charts), sum(v["marks"] for v in charts.values()), status["images"], out))
PY
