#!/usr/bin/env bash
# Sets up (scripts/setup.sh) and runs every test through ctest; then the
# sanitizer suite: the same unit and end-to-end tests (tests/*.sh run
# against the sanitized drcd) in the ASan+UBSan tree build-sanitize
# (scripts/sanitize-build.sh), with the fuzz targets over their seeds and
# regression inputs, and finally every fuzz target for a bounded time.
#   DRC_SANITIZE_TESTS=0   skips the sanitizer suite and the fuzzing
#   DRC_FUZZ_SECONDS=N     seconds per fuzz target (default 30; two targets at once)
set -euo pipefail
cd "$(dirname "$0")/.."
sanitize=${DRC_SANITIZE_TESTS:-1}
# --deploy: podman, runc, mmdebstrap and systemd-analyze for the deploy/ tests.
# --test: python3 and chromium for the Python client's and the web view's tests.
if [ "$sanitize" = 1 ]; then scripts/setup.sh --sanitize --deploy --test; else scripts/setup.sh --deploy --test; fi
ctest --test-dir build --output-on-failure -j 2 --timeout 600
[ "$sanitize" = 1 ] || exit 0

scripts/sanitize-build.sh
# Not run under the sanitizers (each runs in the plain build above):
excluded=(
  # The README's step must answer "optimal" within the controller's 10 s
  # solve time limit; the sanitized first solve takes about that long.
  '^readme_curl$'
  # deploy/'s image, unit and manifests: the image compiles its own drcd
  # (the plain build's run is the test); the others read no binary.
  '^deploy_'
  # Their verdicts are figures of drcd's resident memory and of answers
  # within deadlines, which ASan's shadow memory and quarantine and its
  # slowdown make meaningless; the decoders and the HTTP handling they drive
  # are exercised under ASan by the unit tests and the fuzz targets.
  '^hostile_requests$'
  # A page in headless Chromium waiting for drawn points within seconds; the
  # event streams and the routes it drives run under ASan in drcd_events,
  # drcd_contract and the unit tests.
  '^web_view$'
  '^drcd_soak$'
  # A statistical check over many closed-loop runs (over its 300 s limit
  # when instrumented); the same closed loop runs under ASan in the shorter
  # ClosedLoop tests.
  '^ClosedLoop\.RobustMethodSatisfiesMoreUnderShiftAtAPrice$'
  # Whole figure sets of closed-loop runs rendered by gnuplot, likewise over
  # 300 s instrumented; the figures' code paths are the closed loop's.
  '^FiguresCommand\.'
  # Tables of many closed-loop runs each (over 100 s instrumented), for the
  # same reason; the experiment command's parsing and output run under ASan
  # in its other tests.
  '^ExperimentCommand\.(SmallSamplesUseTheLemmaOneRadius|TableOneJsonMatchesTheLibrary)$'
)
exclude_regex=$(IFS='|'; echo "${excluded[*]:-^$}")
ctest --test-dir build-sanitize --output-on-failure -j 2 --timeout 1200 -E "$exclude_regex"
# A fixed seed makes the bounded run a repeatable sweep (the same inputs in
# the same order on a fresh tree); scripts/fuzz.sh alone explores at random.
DRC_FUZZ_JOBS=2 DRC_FUZZ_SEED="${DRC_FUZZ_SEED:-1}" scripts/fuzz.sh "${DRC_FUZZ_SECONDS:-30}"
