#!/usr/bin/env bash
# The web view (/) and the API docs (/docs) that drcd serves, in Debian's
# headless Chromium driven by playwright-core (package-lock.json; no browser
# download): drcd runs with a tokens file, so the page must ask for the token;
# tests/web_view_test.mjs then checks the page's SSE parser, the controllers,
# a controller drawn step by step as curl steps it (every plotted x, z, u and
# a.x equal to what curl sent or drcd answered), replayed after a reload,
# started over by a reset and marked deleted, an experiment's progress to
# done with its satisfaction, cost and sampled trajectories, /docs, and that
# no page logs a console error or makes a failed or foreign request.
# Screenshots of each view: BUILD_DIR/test-artifacts/web/*.png.
# Usage: tests/web_view_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
source=$2
work=$(mktemp -d)
test_name="web view"
dds_flags=(--dds off)
source "$(dirname "$0")/lib/drcd_harness.sh"

chromium=${DRC_CHROMIUM:-/usr/bin/chromium}
[ -x "$chromium" ] || fail "no $chromium: scripts/setup.sh installs Debian's chromium (or set DRC_CHROMIUM)"
for tool in node npm curl; do
  command -v "$tool" >/dev/null || fail "$tool is not installed: scripts/setup.sh installs Debian's nodejs, npm and curl"
done
# The pinned packages: playwright-core drives the browser; uplot and
# swagger-ui-dist are what drcd embedded (the build read them from there).
marker=$source/node_modules/.package-lock.json  # written by npm ci / npm install
if [[ ! -d $source/node_modules/playwright-core || ! -d $source/node_modules/uplot ||
      ! -d $source/node_modules/swagger-ui-dist || ! -f $marker || $source/package-lock.json -nt $marker ]]; then
  # --engine-strict: refuse a Node.js outside the engines of package.json and
  # of every pinned package, naming both.
  (cd "$source" && npm ci --no-audit --no-fund --engine-strict >&2)
fi

token=web-view-test-token
printf '# the web view test token\n%s\n' "$token" > "$work/tokens"
start_drcd data --workers 1 --tokens "$work/tokens"

# The pages themselves need no token and are the files of web/.
request GET /
expect_code 200 "GET /"
case "$(header Content-Type)" in text/html*) ;; *) fail "GET / is $(header Content-Type), not text/html" ;; esac
cmp -s "$work/body" "$source/web/index.html" || fail "GET / is not web/index.html"
request GET /docs
expect_code 200 "GET /docs"
cmp -s "$work/body" "$source/web/docs.html" || fail "GET /docs is not web/docs.html"
request GET /v1/controllers
expect_code 401 "GET /v1/controllers without the token"

artifacts=$build/test-artifacts/web
rm -rf "$artifacts"
mkdir -p "$artifacts"
timeout 300 node "$source/tests/web_view_test.mjs" "http://127.0.0.1:$port" "$token" "$source/examples" \
  "$artifacts" "$chromium" || fail "the web view in Chromium (above)"
for view in controllers controller-live controller experiments experiment docs; do
  [ -s "$artifacts/$view.png" ] || fail "no screenshot $artifacts/$view.png"
done
note "screenshots: $(ls "$artifacts"/*.png | tr '\n' ' ')"
stop_drcd
note "ok"
