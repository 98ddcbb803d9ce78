#!/usr/bin/env bash
# Installs the Debian packages Granary builds with, only those missing. Idempotent.
set -euo pipefail
packages=(build-essential cmake libeigen3-dev libsqlite3-dev libcpp-httplib-dev nlohmann-json3-dev libgtest-dev libcli11-dev sqlite3 curl
          librsvg2-dev                                  # PNG plots
          chromium chromium-driver python3-selenium     # the web page's browser test
          slurm-wlm munge)                              # the Slurm test: a one-node cluster it starts itself
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  echo "bootstrap: installing ${missing[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
fi
