#!/usr/bin/env bash
# System packages the test suite needs beyond Python: Debian's Chromium for the viewer's
# browser tests (driven by Playwright for Python; `playwright install` is not used).
# It checks the very path the tests use (tests/viz/chromium.py): $MULTIBODY_CHROMIUM, else
# /usr/bin/chromium; a `chromium` elsewhere on PATH is not what the tests run.
# Installs only what is missing, and only as root on a Debian/Ubuntu machine; otherwise it
# says what to install and the browser tests skip (or, with CI set, fail).
set -euo pipefail
browser="${MULTIBODY_CHROMIUM:-/usr/bin/chromium}"
if [ -x "$browser" ]; then
    exit 0
fi
if [ -n "${MULTIBODY_CHROMIUM:-}" ]; then
    echo "error: MULTIBODY_CHROMIUM=$browser is not an executable file" >&2
    exit 1
fi
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "installing chromium (apt) for the viewer's browser tests"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
    if ! [ -x "$browser" ]; then
        echo "error: apt installed chromium but $browser is still missing;" \
             "set MULTIBODY_CHROMIUM to the browser's path" >&2
        exit 1
    fi
else
    echo "note: $browser is missing, so the browser tests will skip;" \
         "install it with: sudo apt-get install chromium (or set MULTIBODY_CHROMIUM)" >&2
fi
