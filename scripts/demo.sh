#!/usr/bin/env bash
# End-to-end demo: installs dependencies, builds, starts motiondb-server on a
# temporary SQLite file and a free local port, generates a synthetic corpus
# (generated motions, not recordings), ingests it labelled per style, lists
# it, runs a similarity query with and without per-body-part weights,
# reconstructs one motion to CSV, ingests three real long takes when the
# shared data is there (their segments, and the moments a clip file
# matches in them), prints stats and stops the server.
# Exits non-zero on any failure; the server is always stopped.
# MOTIONDB_DEMO_KEEP=1 keeps the temporary directory.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)

step() { printf '\n== %s\n' "$*"; }

step "install dependencies"
scripts/install-deps.sh
# Only the two binaries the demo runs (a first build is a few minutes
# shorter); scripts/test.sh builds the rest.
step "build"
MOTIONDB_TARGETS="motiondb motiondb-server" scripts/build.sh

BUILD_DIR=${MOTIONDB_BUILD_DIR:-build}
CLI="$ROOT/$BUILD_DIR/motiondb"
SERVER_BIN="$ROOT/$BUILD_DIR/motiondb-server"
for bin in "$CLI" "$SERVER_BIN"; do
  [[ -x "$bin" ]] || { echo "demo: $bin was not built" >&2; exit 1; }
done

TMP=$(mktemp -d "${TMPDIR:-/tmp}/motiondb-demo.XXXXXX")
SERVER_PID=""
cleanup() {
  local rc=$?
  if [[ -n "$SERVER_PID" ]] && kill -0 "$SERVER_PID" 2>/dev/null; then
    kill -TERM "$SERVER_PID" 2>/dev/null || true
    wait "$SERVER_PID" 2>/dev/null || true
  fi
  if [[ $rc -ne 0 && -f "$TMP/server.log" ]]; then
    echo "demo: failed (exit $rc); server log:" >&2
    tail -n 20 "$TMP/server.log" >&2 || true
  fi
  if [[ -z "${MOTIONDB_DEMO_KEEP:-}" ]]; then rm -rf "$TMP"; else echo "demo: kept $TMP"; fi
  exit $rc
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

step "start motiondb-server (db $TMP/motiondb.sqlite)"
# Line-buffered stdout so the "listening on" line reaches the log at once.
LINEBUF=()
command -v stdbuf >/dev/null 2>&1 && LINEBUF=(stdbuf -oL)
"${LINEBUF[@]}" "$SERVER_BIN" --db "$TMP/motiondb.sqlite" --listen 127.0.0.1:0 \
  >"$TMP/server.log" 2>&1 &
SERVER_PID=$!
ADDR=""
for _ in $(seq 1 300); do
  ADDR=$(sed -n 's/^listening on \([^ ]*\).*/\1/p' "$TMP/server.log" | head -n 1)
  [[ -n "$ADDR" ]] && break
  kill -0 "$SERVER_PID" 2>/dev/null || { echo "demo: server exited early" >&2; exit 1; }
  sleep 0.1
done
[[ -n "$ADDR" ]] || { echo "demo: server did not print 'listening on' within 30 s" >&2; exit 1; }
echo "server pid $SERVER_PID listening on $ADDR"
mdb() { "$CLI" "$@" --server "$ADDR"; }

step "generate a synthetic corpus (24 generated BVH files)"
"$CLI" synth --out "$TMP/corpus" --count 24 --seed 1

step "ingest, labelled synthetic-<style>"
for dir in "$TMP"/corpus/*/; do
  style=$(basename "$dir")
  mdb ingest "$dir" --label "synthetic-$style" --jobs 3
done
step "re-ingest (unchanged content is skipped)"
mdb ingest "$TMP/corpus" --jobs 3 | tail -n 1

step "list"
mdb list

QUERY=${MOTIONDB_DEMO_QUERY:-synth_walk_000}
step "query: motions like $QUERY (all parts weight 1)"
mdb query --motion "$QUERY" -k 5
step "query: motions like $QUERY, arms weighted 3x"
mdb query --motion "$QUERY" -k 5 --weights left_arm=3,right_arm=3

step "reconstruct $QUERY to CSV"
mdb reconstruct --motion "$QUERY" --out "$TMP/$QUERY.csv"
echo "first lines (truncated to 120 columns):"
head -n 3 "$TMP/$QUERY.csv" | cut -c1-120
echo "$(($(wc -l <"$TMP/$QUERY.csv") - 1)) frames in $TMP/$QUERY.csv"

# Long takes (real recordings, when the shared data is beside the clone):
# each is cut where the motion changes, and a query clip finds moments.
LONG=${MOTIONDB_DATA:-$ROOT/../shared/data}/numediart_mocaprecovery
if [[ -f "$LONG/85_12.c3d" && -f "$LONG/85_02.c3d" ]]; then
  step "ingest long takes from $LONG (segments found by content)"
  mdb ingest "$LONG/HDM_bd_05-01_01_120.c3d" "$LONG/85_12.c3d" "$LONG/135_02.c3d"
  step "info: the segments of 85_12 (37 s of breakdance)"
  mdb info --motion 85_12
  step "query: moments like 85_02.c3d (a 6.8 s clip of the same dancer, not stored)"
  mdb query --file "$LONG/85_02.c3d" -k 3
else
  step "long takes: skipped ($LONG not found; set MOTIONDB_DATA)"
fi

step "stats"
mdb stats

step "stop the server (SIGTERM)"
kill -TERM "$SERVER_PID"
server_rc=0
wait "$SERVER_PID" || server_rc=$?
SERVER_PID=""
if [[ $server_rc -ne 0 ]]; then
  echo "demo: server exited with status $server_rc" >&2
  exit 1
fi
echo "server stopped cleanly"
step "demo finished OK"
