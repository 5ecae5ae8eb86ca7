#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The soak test with two servers sharing the sweep; each kill's victim is drawn at random
# (test_soak.sh says what is checked).
SOAK_SERVERS=2 exec bash "$(dirname "$0")/test_soak.sh"
