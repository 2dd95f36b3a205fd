#!/usr/bin/env bash
# The split-bottom example turns bad input away before it simulates anything: each case must
# exit non-zero at once with a message that names the option, the value given and what is valid
# (no run that stops later on a NaN, no silent run without particles).
set -euo pipefail
exe=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failed=0
# expect OPTIONS... -- TEXT...: the run with OPTIONS fails and its output holds every TEXT.
expect() {
  local args=() texts=()
  while [[ $1 != -- ]]; do
    args+=("$1")
    shift
  done
  shift
  texts=("$@")
  local rc=0
  timeout 60 "$exe" --quick "${args[@]}" --output "$work/run" > "$work/log" 2>&1 || rc=$?
  local bad=""
  [[ $rc -ne 0 && $rc -ne 124 ]] || bad="exit code $rc"
  ! grep -q "\[pour\]" "$work/log" || bad="it started to pour"
  for t in "${texts[@]}"; do
    grep -qF -- "$t" "$work/log" || bad="no '$t' in the message"
  done
  if [[ -n $bad ]]; then
    echo "FAILED: ${args[*]}: $bad"
    sed 's/^/    /' "$work/log" | head -5
    failed=1
  else
    echo "ok: ${args[*]}: $(head -1 "$work/log")"
  fi
}
expect --skin 0 -- "--skin" "got 0" "> 0"
expect --skin nan -- "--skin" "got nan"
expect --friction -0.1 -- "--friction" "got -0.1" ">= 0"
expect --rotation inf -- "--rotation" "got inf"
expect --film-volume nan -- "--film-volume" "got nan"
expect --angle 0 -- "--angle" "got 0" "[1, 360]"
expect --steps-per-collision nan -- "--steps-per-collision" "got nan" "[5, 10000]"
expect --solid-fraction 0.9 -- "--solid-fraction" "got 0.9" "[0.05, 0.74]"
expect --inner-radius 0.2 -- "--split-radius" "0.200000"
expect --mean-radius 0.02 -- "--mean-radius 0.02" "no sphere fits"
expect --fill-height 1e-9 -- "--fill-height 1e-09" "holds no sphere"
expect --density 1e-9 -- "--damping 0.005" "--density 1e-09" "overdamped"
exit $failed
