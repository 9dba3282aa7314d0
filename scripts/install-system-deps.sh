#!/usr/bin/env bash
# System packages the test suite needs beyond Python: Debian's Chromium for the viewer's
# browser tests (driven by Playwright for Python; `playwright install` is not used).
# Installs only what is missing, and only as root on a Debian/Ubuntu machine; otherwise it
# says what to install and the browser tests skip.
set -euo pipefail
if command -v chromium >/dev/null 2>&1 || [ -x /usr/bin/chromium ]; then
    exit 0
fi
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "installing chromium (apt) for the viewer's browser tests"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
else
    echo "note: /usr/bin/chromium is missing, so the browser tests will skip;" \
         "install it with: sudo apt-get install chromium" >&2
fi
