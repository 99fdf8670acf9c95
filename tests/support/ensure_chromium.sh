#!/bin/sh
# Install Debian's headless-capable Chromium for the report browser test, if it is missing.
# Called by .ci/run before `make test`; safe to call repeatedly (does nothing when present).
set -eu
for exe in chromium chromium-browser; do
    if command -v "$exe" >/dev/null 2>&1; then
        echo "ensure_chromium: $(command -v "$exe") present ($("$exe" --version 2>/dev/null || true))"
        exit 0
    fi
done
if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1; then SUDO="sudo -n"; else
        echo "ensure_chromium: chromium missing and not root (no sudo); cannot install" >&2
        exit 1
    fi
else
    SUDO=""
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends chromium fonts-dejavu-core >/dev/null
echo "ensure_chromium: installed $(command -v chromium) ($(chromium --version 2>/dev/null || true))"
