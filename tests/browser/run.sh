#!/usr/bin/env bash
# The browser test of the web page: Debian's chromium driven by playwright-core against the
# real server (HDWA_BIN, default target/debug/hdwa: build it first). Screenshots go to
# artifacts/screenshots/ at the repository root. The binary embeds web/ when built: the test
# stops at once if it serves another page than web/ holds (HDWA_WEB_DIR=web serves web/ instead).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"
if [ -f package-lock.json ]; then
  npm ci --no-audit --no-fund
else
  npm install --no-audit --no-fund
fi
node --test --test-reporter=spec page.test.mjs
