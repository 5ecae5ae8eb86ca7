#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Installs the Debian 12 packages winnow builds and runs with. Idempotent: installs only what is
# missing, so it is cheap to call before every build. Needs root (or sudo) when something is missing.
set -euo pipefail
packages=(
  build-essential cmake pkg-config
  libeigen3-dev
  cyclonedds-dev cyclonedds-tools          # cyclonedds-tools carries idlc
  libhdf5-dev hdf5-tools
  libspdlog-dev nlohmann-json3-dev libcli11-dev
  libsqlite3-dev sqlite3
  libgtest-dev libgmock-dev libbenchmark-dev
  jq bc python3 procps                      # the service tests drive real processes from bash
  python3-numpy python3-scipy python3-optuna  # examples/calibrate{,_optuna}.py, run by the service tests calibrate{,_optuna}
  python3-matplotlib python3-h5py           # examples/plot_curves.py, run by the service test sweep
  python3-jsonschema                        # tests/config/check_schema.py (docs/experiment.schema.json)
  help2man                                  # the man pages of cmake/install.cmake (the package test)
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  exit 0
fi
echo "install-deps: installing ${missing[*]}" >&2
sudo_cmd=()
if [[ $(id -u) != 0 ]]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq "${missing[@]}"
