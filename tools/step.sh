# Sourced by tools/test.sh and tools/sanitize.sh: `step NAME COMMAND...` runs COMMAND and writes
# its start and its wall time to the log, so that a CI log shows where the time went
# (docs/reliability.md, "CI time").
step() {
  local name=$1 started=$SECONDS
  shift
  echo "== $(date -u +%H:%M:%S) $name: start"
  "$@"
  echo "== $(date -u +%H:%M:%S) $name: $((SECONDS - started)) s"
}
