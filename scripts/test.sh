#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The README's test command: install what is missing, build the release preset, run every test.
# Pass ctest arguments through, e.g. `scripts/test.sh -L unit`.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)"
ctest --preset release "$@"
