#!/usr/bin/env bash
# Install (when needed) and run the whole test suite, GUI tests included (under Xvfb);
# then, when run without arguments (the README's command) or under CI=true, the
# CPU-sensitive tests again under a second OpenBLAS kernel and the numpy reference
# (packaging/run-cpu-variants.sh).  With arguments: only pytest with them.
# The whole run spreads the test files over the cores (pytest-xdist, one file per
# worker at a time; SIGNRETARGET_TEST_WORKERS=1 runs them in one process).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/bootstrap.sh" test
cd "$REPO"
if [ $# -gt 0 ] && [ "${CI:-}" != "true" ]; then
    exec "$VENV/bin/python" -m pytest "$@"
fi
workers="${SIGNRETARGET_TEST_WORKERS:-$(nproc 2>/dev/null || echo 1)}"
[ "$workers" -le 4 ] || workers=4
parallel=()
if [ "$workers" -gt 1 ] && "$VENV/bin/python" -c "import xdist" 2>/dev/null; then
    parallel=(-n "$workers" --dist loadfile)
fi
status=0
"$VENV/bin/python" -m pytest "${parallel[@]}" "$@" || status=$?
bash "$REPO/packaging/run-cpu-variants.sh" || { [ "$status" -ne 0 ] || status=1; }
exit $status
