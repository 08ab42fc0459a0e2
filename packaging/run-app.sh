#!/usr/bin/env bash
# Install (when needed) and start SignRetarget on the bundled characters and sign library.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/bootstrap.sh" gui
if [ -z "${DISPLAY:-}" ] && [ -z "${WAYLAND_DISPLAY:-}" ]; then
    echo "[signretarget] no display found: starting on a virtual X screen (Xvfb)"
    exec xvfb-run -a -s "-screen 0 1600x1000x24" "$VENV/bin/signretarget" "$@"
fi
exec "$VENV/bin/signretarget" "$@"
