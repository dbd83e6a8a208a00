#!/usr/bin/env bash
# Installs the Debian packages the build needs, and those named as arguments (scripts/sanitize.sh
# adds clang's). Idempotent: quiet when all are there.
set -euo pipefail

packages=(
  cmake g++ make pkg-config
  libinsighttoolkit5-dev libgdcm-dev libgdcm-tools
  nlohmann-json3-dev libgtest-dev libbenchmark-dev
  libxml2-utils python3
  libopenigtlink-dev dicom3tools dcmtk strace
  zlib1g-dev
  libdcmtk-dev # the DICOM node (Modules/CLI/CurveFiducialRegistrationServer)
  "$@"
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "setup: installing ${missing[*]}"
if [ "$(id -u)" -eq 0 ]; then
  sudo=()
elif command -v sudo >/dev/null 2>&1; then
  sudo=(sudo)
else
  echo "setup: these Debian packages are missing and I am not root: ${missing[*]}" >&2
  echo "setup: install them as root: apt-get install ${missing[*]}" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -qq
"${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "setup: done"
