#!/usr/bin/env bash
# Install (when needed) and run the whole test suite, GUI tests included (under Xvfb).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/bootstrap.sh" test
cd "$REPO"
exec "$VENV/bin/python" -m pytest "$@"
