#!/usr/bin/env bash
# Install (when needed) and run the whole test suite, GUI tests included (under Xvfb);
# then, when run without arguments (the README's command) or under CI=true, the
# CPU-sensitive tests again under a second OpenBLAS kernel and the numpy reference
# (packaging/run-cpu-variants.sh).  With arguments: only pytest with them.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/bootstrap.sh" test
cd "$REPO"
if [ $# -gt 0 ] && [ "${CI:-}" != "true" ]; then
    exec "$VENV/bin/python" -m pytest "$@"
fi
status=0
"$VENV/bin/python" -m pytest "$@" || status=$?
bash "$REPO/packaging/run-cpu-variants.sh" || { [ "$status" -ne 0 ] || status=1; }
exit $status
