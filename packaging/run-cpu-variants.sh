#!/usr/bin/env bash
# The CPU-sensitive tests (marker cpu_sensitive) again under another OpenBLAS kernel and
# under the numpy reference of the compiled kernels, so that a result which holds only
# with this CPU's rounding fails here rather than on a contributor's machine.
#   OPENBLAS_CORETYPE=Prescott: SSE3 kernels without FMA, safe on any x86-64 CPU
#   SIGNRETARGET_KERNEL=numpy:  the engine's numpy reference instead of numba
# Usage: bash packaging/run-cpu-variants.sh [pytest args]   (run by run-tests.sh)
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/bootstrap.sh" test
cd "$REPO"
CORE="${SIGNRETARGET_VARIANT_CORETYPE:-Prescott}"
status=0
run() {
    local what="$1"; shift
    local t0=$SECONDS
    echo "[signretarget] cpu_sensitive tests with $what"
    env "$@" "$VENV/bin/python" -m pytest -q -p no:cacheprovider -m "cpu_sensitive and not fuzz" \
        "${PYTEST_VARIANT_ARGS[@]}" || status=1
    echo "[signretarget] $what: $((SECONDS - t0)) s"
}
# only the files holding such tests: collecting the whole suite (GUI modules) costs a minute
mapfile -t FILES < <(grep -l "mark.cpu_sensitive" tests/test_*.py)
PYTEST_VARIANT_ARGS=("${FILES[@]}" "$@")
case "$(uname -m)" in
    x86_64|amd64) run "OPENBLAS_CORETYPE=$CORE" OPENBLAS_CORETYPE="$CORE" ;;
    *) echo "[signretarget] not x86-64: no OpenBLAS core-type variant" ;;
esac
run "SIGNRETARGET_KERNEL=numpy" SIGNRETARGET_KERNEL=numpy
exit $status
