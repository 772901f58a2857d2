#!/usr/bin/env bash
# Installs Debian's Chromium and poppler-utils (pdfinfo) for the report's browser test
# (crates/servolab-cli/tests/browser.rs: it renders, measures and prints the report).
# Idempotent: does nothing when both are on the PATH. Needs root (or sudo) and access to
# Debian's package mirrors. The test skips, loudly, when either is absent (and fails instead
# under SERVOLAB_REQUIRE_BROWSER=1).
set -euo pipefail
if command -v chromium >/dev/null 2>&1 && command -v pdfinfo >/dev/null 2>&1; then
  echo "chromium is installed: $(chromium --version 2>/dev/null || true); pdfinfo is installed"
  exit 0
fi
if [ "$(id -u)" -eq 0 ]; then SUDO=""; else SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq chromium poppler-utils >/dev/null
echo "installed: $(chromium --version 2>/dev/null || echo 'chromium (version unknown)'), poppler-utils"
