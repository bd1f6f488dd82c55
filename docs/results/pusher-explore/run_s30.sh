#!/usr/bin/env bash
# Issue 33, session 30: run_s29.sh (F's recipe through pusher-close, 100k steps, scored on
# 100 test episodes) with its arguments, the output in studies/s30. Usage:
#   run_s30.sh NAME SEED CORE REWARD [--demos D] [--set K=V ...]
OUT=${OUT:-studies/s30} exec bash "$(dirname "$0")/../pusher-spread/run_s29.sh" "$@"
