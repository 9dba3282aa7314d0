#!/usr/bin/env bash
# System packages the test suite needs beyond Python: Debian's Chromium for the viewer's
# browser tests (driven by Playwright for Python; `playwright install` is not used).
# It checks the very path the tests use (tests/viz/chromium.py): $MULTIBODY_CHROMIUM, else
# /usr/bin/chromium; a `chromium` elsewhere on PATH is not what the tests run.
# Installs only what is missing, and only as root on a Debian/Ubuntu machine; otherwise it
# says what to install and the browser tests skip (or, with CI set, fail).
#
# Optional: tcc, the quick compiler of a first result (src/multibody/codegen/staged.py): about
# 10 ms for a small model where gcc -O0 takes 0.2 s. Without it multibody uses gcc -O0.
set -euo pipefail
if ! command -v tcc >/dev/null 2>&1; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        echo "installing tcc (apt): the quick compiler of a first result"
        apt-get update -qq || true   # optional: a failure here must not stop the rest
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq tcc >/dev/null ||
            echo "note: tcc could not be installed; gcc -O0 is used for the first result"
    else
        # stdout: optional, not a problem to report (stderr is for what the tests need)
        echo "note: tcc is missing (optional): sudo apt-get install tcc makes the first" \
             "result of a new model faster; gcc -O0 is used meanwhile"
    fi
fi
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
