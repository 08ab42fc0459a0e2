#!/usr/bin/env bash
# Shared set-up for run-app.sh and run-tests.sh: system libraries (apt, when
# missing), a virtual environment in .venv, and the package with its extras.
# Usage: source packaging/bootstrap.sh EXTRA   (EXTRA is "gui" or "test")
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
EXTRA="${1:-gui}"
PY="${PYTHON:-python3}"

need_apt=()
command -v Xvfb >/dev/null 2>&1 || need_apt+=(xvfb)
command -v xauth >/dev/null 2>&1 || need_apt+=(xauth)
for lib in libxkbcommon-x11-0 libxcb-cursor0 libxcb-icccm4 libxcb-keysyms1 libxcb-shape0 \
           libxcb-xinerama0 libxcb-randr0 libxcb-render-util0 libxcb-image0 libegl1 libgl1 \
           libfontconfig1 libdbus-1-3; do
    dpkg-query -W -f='${Status}' "$lib" 2>/dev/null | grep -q "install ok installed" || need_apt+=("$lib")
done
if [ "$EXTRA" = "test" ]; then
    # tests/test_review_web.py: Playwright drives Debian's Chromium (never `playwright install`)
    [ -x /usr/bin/chromium ] || need_apt+=(chromium)
fi
if [ ${#need_apt[@]} -gt 0 ] && command -v apt-get >/dev/null 2>&1; then
    SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    echo "[signretarget] installing system packages: ${need_apt[*]}"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${need_apt[@]}" >/dev/null
fi
if ! "$PY" -c "import venv, ensurepip" >/dev/null 2>&1 && command -v apt-get >/dev/null 2>&1; then
    SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    $SUDO apt-get install -y -qq python3-venv >/dev/null
fi

VENV="$REPO/.venv"
[ -x "$VENV/bin/python" ] || "$PY" -m venv "$VENV"
STAMP="$VENV/.signretarget-$EXTRA"
HASH="$(sha256sum "$REPO/pyproject.toml" | cut -c1-16)"
if [ ! -f "$STAMP" ] || [ "$(cat "$STAMP")" != "$HASH" ]; then
    echo "[signretarget] installing Python packages ($EXTRA) into .venv"
    "$VENV/bin/python" -m pip install -q --upgrade pip >/dev/null
    "$VENV/bin/python" -m pip install -q -e "$REPO[$EXTRA]"
    echo "$HASH" > "$STAMP"
fi
if [ "$EXTRA" = "test" ]; then
    # the three.js client's node_modules, pinned by its package-lock.json; again only when the
    # lock changes.  Offline or without npm: a warning, and the three.js tests skip saying so.
    CLIENT="$REPO/tests/clients/threejs"
    LOCK_HASH="$(sha256sum "$CLIENT/package-lock.json" | cut -c1-16)"
    if [ "$(cat "$CLIENT/node_modules/.signretarget-lock" 2>/dev/null)" != "$LOCK_HASH" ]; then
        if ! command -v npm >/dev/null 2>&1 && command -v apt-get >/dev/null 2>&1; then
            SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
            echo "[signretarget] installing system packages: nodejs npm"
            { $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install \
                  -y -qq --no-install-recommends nodejs npm; } >/dev/null 2>&1 || true
        fi
        if ! command -v npm >/dev/null 2>&1; then
            echo "[signretarget] warning: npm not found; the three.js client tests will skip" >&2
        elif (cd "$CLIENT" && npm ci --no-audit --no-fund --loglevel=error --fetch-retries=1 \
                  --fetch-timeout=30000 >/dev/null 2>&1); then
            echo "$LOCK_HASH" > "$CLIENT/node_modules/.signretarget-lock"
        else
            echo "[signretarget] warning: npm ci failed in tests/clients/threejs (offline? run it" \
                 "there to see why); the three.js client tests will skip" >&2
        fi
    fi
fi
export QT_API=pyside6
