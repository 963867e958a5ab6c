#!/usr/bin/env bash
# Installs the Debian packages Kinesphere builds with, only those missing.
# Idempotent and silent when everything is there. Needs root (or sudo).
set -euo pipefail
packages=(
  build-essential cmake pkg-config
  libsqlite3-dev libflann-dev liblz4-dev libcli11-dev nlohmann-json3-dev
  libqhull-dev libxxhash-dev libgtest-dev libbenchmark-dev
  libmicrohttpd-dev   # kinesphere-serve
  chromium            # the render and browser tests (they skip without it)
)
missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "Installing missing Debian packages: ${missing[*]}" >&2
sudo=""
[ "$(id -u)" -ne 0 ] && sudo="sudo"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq >/dev/null
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
