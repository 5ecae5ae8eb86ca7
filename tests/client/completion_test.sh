#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# `winnow completion bash`, sourced into bash, completes as a user types: the subcommands, a
# subcommand's options and the global ones, the values of --state, and nothing foreign.
set -euo pipefail
source <("$1" completion bash)
complete_words() {  # complete_words WORD… : COMPREPLY for the last word
  COMP_WORDS=("$@"); COMP_CWORD=$(($# - 1)); COMPREPLY=(); _winnow
  echo " ${COMPREPLY[*]} "
}
fail() { echo "FAIL: $*" >&2; exit 1; }
[[ $(complete_words winnow sta) == " status " ]] || fail "sta: $(complete_words winnow sta)"
[[ $(complete_words winnow s) == *" submit "*" sweep "* || $(complete_words winnow s) == *" sweep "*" submit "* ]] || fail "s: $(complete_words winnow s)"
[[ $(complete_words winnow submit --fi) == " --file " ]] || fail "submit --fi: $(complete_words winnow submit --fi)"
[[ $(complete_words winnow status --st) == " --state " ]] || fail "status --st: $(complete_words winnow status --st)"
[[ $(complete_words winnow status --do) == " --domain " ]] || fail "global option after the subcommand: $(complete_words winnow status --do)"
[[ $(complete_words winnow status --state ru) == " running " ]] || fail "--state values: $(complete_words winnow status --state ru)"
[[ $(complete_words winnow history --ow) == " --owner " ]] || fail "history --ow: $(complete_words winnow history --ow)"
[[ $(complete_words winnow watch --fi) == "  " ]] || fail "watch has no --file: $(complete_words winnow watch --fi)"
echo "completion: every case completes as typed"
