#!/usr/bin/env bash
# Make sure headless Chromium is there for the browser tests (tests/test_viewer_browser.py).
# Uses Debian's `chromium` package: installed with apt-get when running as root, otherwise
# says what to do. Playwright (a dev dependency) drives this browser; it never downloads one.
# Exit 0 when Chromium is available afterwards, 1 when it is not.
set -euo pipefail

say() { printf '[install_browser] %s\n' "$*"; }

for exe in "${ROTTO_CHROMIUM:-}" chromium chromium-browser; do
    if [[ -n "$exe" ]] && command -v "$exe" >/dev/null 2>&1; then
        say "found $(command -v "$exe")"
        exit 0
    fi
done

if [[ "$(id -u)" -eq 0 ]] && command -v apt-get >/dev/null 2>&1; then
    say "installing Debian's chromium (apt-get); this takes a minute the first time"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends chromium >/dev/null
    say "installed $(command -v chromium)"
    exit 0
fi

say "Chromium not found; install it (Debian/Ubuntu: sudo apt-get install chromium) or set" >&2
say "ROTTO_CHROMIUM to a Chromium executable. The browser tests are skipped without it," >&2
say "and fail under CI." >&2
exit 1
