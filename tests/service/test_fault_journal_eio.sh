#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# test_fault_journal.sh with EIO instead of ENOSPC on the journal (its own domain id, so the two
# run side by side).
FAULT_ERRNO=EIO source "$(dirname "$0")/test_fault_journal.sh"
