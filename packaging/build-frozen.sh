#!/usr/bin/env bash
# Build the frozen desktop application (PyInstaller, one folder) into dist/SignRetarget/,
# report its size and run its self-test (under Xvfb when there is no display).
#
#   bash packaging/build-frozen.sh                  # sets up .venv with the freeze extra first
#   PYTHON=/path/to/python bash packaging/build-frozen.sh   # use an environment that has it
#   bash packaging/build-frozen.sh --install-desktop # also add it to the desktop's menu
#
# Outputs (never committed): build/frozen/ (PyInstaller's work folder), dist/SignRetarget/.
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ -z "${PYTHON:-}" ]; then
    source "$REPO/packaging/bootstrap.sh" freeze
    PYTHON="$REPO/.venv/bin/python"
fi
cd "$REPO"
DIST="$REPO/dist"
APP="$DIST/SignRetarget"
start=$(date +%s)
"$PYTHON" -m PyInstaller --noconfirm --clean --log-level WARN \
    --distpath "$DIST" --workpath "$REPO/build/frozen" packaging/signretarget.spec
cp packaging/signretarget.desktop resources/icons/signretarget.png "$APP/"
echo "[signretarget] built $APP in $(( $(date +%s) - start )) s: $(du -sh "$APP" | cut -f1)" \
     "($(find "$APP" -type f | wc -l) files)"

run=("$APP/signretarget" --self-test "$DIST/self-test.png")
if [ -z "${DISPLAY:-}" ] && command -v xvfb-run >/dev/null 2>&1; then
    run=(xvfb-run -a -s "-screen 0 1600x1000x24" "${run[@]}")
fi
(cd /tmp && "${run[@]}")

if [ "${1:-}" = "--install-desktop" ]; then
    apps="${XDG_DATA_HOME:-$HOME/.local/share}/applications"
    mkdir -p "$apps"
    sed -e "s|^Exec=signretarget|Exec=$APP/signretarget|" -e "s|^TryExec=.*|TryExec=$APP/signretarget|" \
        -e "s|^Icon=.*|Icon=$APP/signretarget.png|" packaging/signretarget.desktop > "$apps/signretarget.desktop"
    echo "[signretarget] added $apps/signretarget.desktop"
fi
