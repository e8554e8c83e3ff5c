#!/usr/bin/env bash
# The Python client (clients/python, package drc_client) against a live
# drcd, with Debian's /usr/bin/python3:
#  1. `pip install` of clients/python into a fresh venv (--system-site-packages
#     for Debian's setuptools and matplotlib, --no-build-isolation --no-index:
#     no PyPI here), from a copy so that the build leaves nothing in the tree;
#  2. drcd started with a tokens file of two tokens;
#  3. clients/python/tests (unittest) run by the venv's python: every
#     endpoint, problem answers with their field, 401 without a token and 404
#     across tokens, 503 + Retry-After and connection-refused retries on
#     local stand-in servers, the events stream, a closed loop over HTTP equal
#     to `drc-dds plant --in-process` to 1e-9, and the example script
#     drawing its PNG;
#  4. drcd stopped with SIGTERM, exiting 0.
# Usage: tests/python_client_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
source=$2
work=$(mktemp -d)
test_name="python client"
dds_flags=(--dds off)
source "$(dirname "$0")/lib/drcd_harness.sh"

python=/usr/bin/python3
[ -x "$python" ] || fail "no Debian python3 at $python"
"$python" -c 'import sys; assert sys.version_info >= (3, 11), sys.version' || fail "python3 older than 3.11"

# ---- 1. pip install into a fresh venv -------------------------------------------------------
cp -r "$source/clients/python" "$work/package"
rm -rf "$work/package/build" "$work/package"/src/*.egg-info
"$python" -m venv --system-site-packages "$work/venv" || fail "python3 -m venv (Debian's python3-venv)"
if ! "$work/venv/bin/pip" install --no-build-isolation --no-index "$work/package" > "$work/pip.log" 2>&1; then
  cat "$work/pip.log" >&2
  fail "pip install clients/python"
fi
(cd "$work" && "$work/venv/bin/python" -c 'import drc_client, sys; assert drc_client.__file__.startswith(sys.prefix)') ||
  fail "drc_client is not importable from the venv"
note "pip install clients/python into a venv: $(grep -o 'Successfully installed.*' "$work/pip.log")"

# ---- 2. drcd with two tokens ------------------------------------------------------------------
token_a=py-$(od -An -tx8 -N8 /dev/urandom | tr -d ' ')
token_b=py-$(od -An -tx8 -N8 /dev/urandom | tr -d ' ')
printf '# python client test tokens\n%s\n%s\n' "$token_a" "$token_b" > "$work/tokens"
start_drcd main --tokens "$work/tokens"
note "drcd on 127.0.0.1:$port with two tokens"

# ---- 3. the unittest suite --------------------------------------------------------------------
mkdir -p "$work/scratch"
set +e
(cd "$work/scratch" &&
 DRC_TEST_URL=http://127.0.0.1:$port DRC_TEST_TOKEN=$token_a DRC_TEST_OTHER_TOKEN=$token_b \
 DRC_TEST_DRC_DDS=$build/drc-dds DRC_TEST_SOURCE=$source DRC_TEST_WORK=$work/scratch MPLBACKEND=Agg \
 PYTHONDONTWRITEBYTECODE=1 \
 timeout 300 "$work/venv/bin/python" -m unittest discover -v -s "$source/clients/python/tests" \
   -t "$source/clients/python/tests") > "$work/unittest.log" 2>&1
status=$?
set -e
cat "$work/unittest.log"
[ "$status" = 0 ] || fail "the Python client's tests failed (exit $status)"
grep -q '^OK' "$work/unittest.log" || fail "unittest did not report OK"
skipped=$(grep -c "skipped '" "$work/unittest.log" || true)
note "unittest OK ($(grep -o 'Ran [0-9]* tests in [0-9.]*s' "$work/unittest.log"), $skipped skipped)"

# ---- 4. drcd stops cleanly --------------------------------------------------------------------
stop_drcd
note "drcd stopped with SIGTERM"
