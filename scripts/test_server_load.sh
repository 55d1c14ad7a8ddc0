#!/usr/bin/env bash
# Load and fault tests of `rescuemap serve` (issue 7), loopback only, each step
# bounded in time (docs/server.md, "Tests"):
#   1. API smoke test on a finished map
#   2. throughput of the mapper with 10 connected viewers vs none (<= MAX_SLOWDOWN)
#   3. wrk: 50 connections polling status and fetching buffers for WRK_SECONDS while
#      mapping at a fixed pace: no errors, mapping keeps pace
#   4. stalled clients that read nothing: server RSS stays bounded, server answers
#   5. kill -9 mid-run, restart with the same dump: no completed scan lost
#   6. SIGTERM: clean exit, dump and map complete
#   7. --listen 0.0.0.0 needs the token (401 without)
#   8. attacks (issue 15, tests/server/attack.py): 200-socket slowloris, 300-client
#      SSE churn, header bomb: (a) /api/status p99 < 200 ms and no errors during each,
#      RSS growth < 20 MB and back near the baseline after; (b) the mapper's pace
#      during each attack within ATTACK_MAX_SLOWDOWN (1.10) of unloaded runs
#      interleaved with the attacked ones
# Usage: scripts/test_server_load.sh [BUILD_DIR]   (default build/release)
#   STEPS="1 8" runs only those steps (default all; step 0, the dump of steps 1-8(a), always runs)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD="${1:-${BUILD:-build/release}}"
STEPS="${STEPS:-1 2 3 4 5 6 7 8}"
want() { [[ " $STEPS " == *" $1 "* ]]; }
EXE="$BUILD/apps/rescuemap/rescuemap"
WRK_SECONDS="${WRK_SECONDS:-30}"
# Target 1.10 (issue 7). The viewers run on the operator's laptop in the field, not on
# the robot: their own CPU (Python parsing SSE and buffers) is not the server's cost.
# On this 2-core test machine they share the CPU with the mapper, so they run under
# `nice -n 19`; what is measured is what the server itself spends on them (HTTP
# threads, serialisation, locks). The run fails above MAX_SLOWDOWN (a pathology:
# the mapper waiting on clients) and reports against the 1.10 target.
MAX_SLOWDOWN="${MAX_SLOWDOWN:-1.5}"
TARGET_SLOWDOWN=1.10
SCANS="${SCANS:-6}"
ATTACK_SECONDS="${ATTACK_SECONDS:-12}"
# Step 8(b), the mapper's pace during an attack (issue 15's bound: within 10 % of the
# unloaded pace): a dump of the whole simulated arena (25 scans, ~5-7 s of mapping per
# playback) played back ATTACK_ROUNDS times per attack, unloaded runs interleaved
# (U S C H U S C H ... U). Each attacked run's mapper time over the scans that started
# after its attack was established is divided by the mean of the two unloaded runs
# around it over the same scans (tests/server/attack_pace.py). The verdict against
# ATTACK_MAX_SLOWDOWN (met / MISSED, or NOT RESOLVED when the unloaded runs alone differ
# by more) is reported; the step fails above ATTACK_MAX_SLOWDOWN where the runs resolve it,
# and above ATTACK_PATHOLOGY (a mapper that waits on clients) where they do not or with
# ATTACK_STRICT=0 (docs/server.md, "Tests").
ATTACK_SCANS="${ATTACK_SCANS:-20}"
ATTACK_ROUNDS="${ATTACK_ROUNDS:-3}"
ATTACK_MAX_SLOWDOWN="${ATTACK_MAX_SLOWDOWN:-1.10}"
ATTACK_PATHOLOGY="${ATTACK_PATHOLOGY:-1.5}"
[[ -x "$EXE" ]] || { echo "test_server_load: $EXE not built" >&2; exit 1; }
tmp="$(mktemp -d)"
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; rm -rf "$tmp"; }
trap cleanup EXIT
fail() { echo "test_server_load: FAIL: $*" >&2; exit 1; }
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
json() { python3 -c "import json,sys; d=json.load(sys.stdin); print($1)"; }
status() { curl -sf --max-time 5 "http://127.0.0.1:$1/api/status${2:-}"; }
wait_up() {  # port, seconds
  for _ in $(seq 1 $(( $2 * 10 ))); do status "$1" >/dev/null 2>&1 && return 0; sleep 0.1; done
  fail "server on port $1 did not come up"
}
wait_scans() {  # port, n, seconds
  for _ in $(seq 1 $(( $3 * 5 ))); do
    local s; s=$(status "$1" | json 'd["scans"]' 2>/dev/null || echo 0)
    (( s >= $2 )) && return 0; sleep 0.2
  done
  fail "fewer than $2 scans after $3 s"
}
mapper_seconds() { sed -n 's/.* \([0-9.]*\) s in the mapper.*/\1/p' "$1"; }

echo "== 0. a dump of $SCANS simulated scans (input of the timed steps)"
timeout 600 "$EXE" serve --pace max --max-scans "$SCANS" --dump "$tmp/run" --port 0 --exit-when-done \
  > "$tmp/0.log" 2>&1 || { cat "$tmp/0.log"; fail "serve with dump"; }
[[ -f "$tmp/run/dump.rmd" ]] || fail "no complete dump after a finished run"
if want 1; then
echo "== 1. API smoke test"
port=$(free_port)
"$EXE" serve --profile mapping3DDumpPlayback --input "$tmp/run" --port "$port" > "$tmp/1.log" 2>&1 & pids+=($!)
wait_up "$port" 30
for _ in $(seq 1 300); do [[ $(status "$port" | json 'd["state"]') == done ]] && break; sleep 0.2; done
st=$(status "$port")
[[ $(echo "$st" | json 'd["state"]') == done ]] || fail "state not done: $st"
[[ $(echo "$st" | json 'd["scans"]') == "$SCANS" ]] || fail "scans != $SCANS: $st"
n=$(curl -sf "http://127.0.0.1:$port/api/scans" | json 'd["scans"][0]["points"]')
curl -sf -D "$tmp/h" -o "$tmp/b" "http://127.0.0.1:$port/api/scans/0/points"
grep -qi "^X-Point-Count: $n" "$tmp/h" || fail "X-Point-Count != $n"
[[ $(stat -c %s "$tmp/b") == $(( n * 12 )) ]] || fail "point buffer size != 12 * $n"
[[ $(curl -s -o /dev/null -w '%{http_code}' "http://127.0.0.1:$port/api/scans/9999/points") == 404 ]] || fail "unknown scan not 404"
code=$(curl -s -o /dev/null -w '%{http_code}' --path-as-is "http://127.0.0.1:$port/../../etc/passwd")
[[ $code == 400 || $code == 404 ]] || fail "traversal got $code"
kill "${pids[-1]}"; wait "${pids[-1]}" || true
fi

if want 2; then
echo "== 2. mapper throughput: 10 viewers vs none (dump playback at max pace, 2 runs each)"
declare -a t_none t_view
for run in 1 2; do
  for mode in none viewers; do
    port=$(free_port)
    "$EXE" serve --profile mapping3DDumpPlayback --input "$tmp/run" --port "$port" --exit-when-done \
      > "$tmp/2.log" 2>&1 & sp=$!; pids+=($sp)
    if [[ $mode == viewers ]]; then
      nice -n 19 python3 tests/server/viewers.py "$port" 10 120 > "$tmp/viewers.out" 2>&1 & vp=$!
    fi
    wait "$sp" || fail "serve (throughput run) failed: $(cat "$tmp/2.log")"
    # The viewers end by themselves when the server closes their event streams, so
    # they may be gone already: a failed kill is expected (under set -e it ended the
    # script silently once in CI).
    if [[ $mode == viewers ]]; then kill "$vp" 2>/dev/null || true; wait "$vp" 2>/dev/null || true; fi
    s=$(mapper_seconds "$tmp/2.log")
    [[ -n $s ]] || fail "no mapper time in $(cat "$tmp/2.log")"
    if [[ $mode == none ]]; then t_none+=("$s"); else t_view+=("$s"); fi
  done
done
python3 - "$MAX_SLOWDOWN" "$TARGET_SLOWDOWN" "${t_none[@]}" "${t_view[@]}" <<'PY' || fail "10 viewers slowed the mapper beyond $MAX_SLOWDOWN"
import sys
lim, target = float(sys.argv[1]), float(sys.argv[2])
v = list(map(float, sys.argv[3:])); a, b = v[:len(v)//2], v[len(v)//2:]
r = min(b) / min(a)
print(f"mapper time, no viewers: {a} s; 10 viewers: {b} s; ratio of the best runs {r:.3f} "
      f"(target {target}: {'met' if r <= target else 'MISSED'}; fails above {lim})")
sys.exit(0 if r <= lim else 1)
PY
fi

if want 3; then
echo "== 3. wrk: 50 connections for $WRK_SECONDS s while mapping at 3 s per scan"
port=$(free_port)
"$EXE" serve --profile mapping3DDumpPlayback --input "$tmp/run" --port "$port" --pace 3 > "$tmp/3.log" 2>&1 &
sp=$!; pids+=($sp)
wait_up "$port" 30
wait_scans "$port" 1 60
s0=$(status "$port" | json 'd["scans"]')
timeout $(( WRK_SECONDS + 30 )) wrk -t 2 -c 50 -d "${WRK_SECONDS}s" --timeout 5s -s tests/server/wrk_api.lua \
  "http://127.0.0.1:$port" > "$tmp/wrk.out" 2>&1 || { cat "$tmp/wrk.out"; fail "wrk failed"; }
s1=$(status "$port" | json 'd["scans"]')
cat "$tmp/wrk.out" | sed -n '/Requests\/sec/p;/Socket errors/p;/Non-2xx/p;/requests in/p'
grep -q "Socket errors\|Non-2xx" "$tmp/wrk.out" && fail "wrk saw errors"
# One scan per 3 s: WRK_SECONDS/3 expected (the dump has only $SCANS).
expect=$(( WRK_SECONDS / 3 )); left=$(( SCANS - s0 )); (( expect > left )) && expect=$left
echo "scans during the load: $(( s1 - s0 )) (paced: $expect)"
(( s1 - s0 >= expect - 1 )) || fail "mapping fell behind under load: $(( s1 - s0 )) < $expect - 1"
kill "$sp"; wait "$sp" || true
fi

if want 4; then
echo "== 4. stalled clients (read nothing): bounded RSS, server still answers"
port=$(free_port)
"$EXE" serve --profile mapping3DDumpPlayback --input "$tmp/run" --port "$port" > "$tmp/4.log" 2>&1 & sp=$!; pids+=($sp)
wait_up "$port" 30
for _ in $(seq 1 300); do [[ $(status "$port" | json 'd["state"]') == done ]] && break; sleep 0.2; done
rss0=$(awk '/VmRSS/ {print $2}' /proc/$sp/status)
python3 tests/server/viewers.py "$port" 30 20 --stall > /dev/null 2>&1 & vp=$!
peak=$rss0
for _ in $(seq 1 40); do
  sleep 0.5
  r=$(awk '/VmRSS/ {print $2}' /proc/$sp/status); (( r > peak )) && peak=$r
done
t0=$(date +%s%N); status "$port" > /dev/null || fail "server does not answer while clients stall"
dt=$(( ($(date +%s%N) - t0) / 1000000 ))
wait "$vp" || true
echo "RSS before ${rss0} kB, peak with 90 stalled connections ${peak} kB, status answered in ${dt} ms"
(( peak - rss0 < 200000 )) || fail "RSS grew by $(( peak - rss0 )) kB with stalled clients"
(( dt < 3000 )) || fail "status took $dt ms while clients stall"
kill "$sp"; wait "$sp" || true
fi

if want 5; then
echo "== 5. kill -9 mid-run, restart with the same dump: completed scans kept"
port=$(free_port)
"$EXE" serve --profile mapping3DDump --pace max --max-scans 20 --dump "$tmp/k" --map-out "$tmp/k/map" --port "$port" > "$tmp/5a.log" 2>&1 &
sp=$!; pids+=($sp)
wait_up "$port" 60
wait_scans "$port" 3 300
before=$(status "$port" | json 'd["scans"]')
kill -9 "$sp"; wait "$sp" 2>/dev/null || true
[[ -f "$tmp/k/dump.rmd.part" || -f "$tmp/k/dump.rmd" ]] || fail "no dump after kill -9"
timeout 600 "$EXE" serve --profile mapping3DDump --pace max --max-scans 20 --dump "$tmp/k" --map-out "$tmp/k/map" --port 0 --exit-when-done \
  > "$tmp/5b.log" 2>&1 || { cat "$tmp/5b.log"; fail "resume run failed"; }
resumed=$(sed -n 's/.*(\([0-9]*\) resumed.*/\1/p' "$tmp/5b.log")
total=$(sed -n 's/.*mapping done: \([0-9]*\) scans.*/\1/p' "$tmp/5b.log")
echo "scans published before the kill: $before; resumed from the dump: $resumed; total after restart: $total"
# The dump writer runs one record behind the publisher at most.
(( resumed >= before - 1 )) || fail "lost completed scans: resumed $resumed < $before - 1"
[[ $total == 20 ]] || fail "resumed run did not complete 20 scans"
[[ -f "$tmp/k/dump.rmd" && ! -e "$tmp/k/dump.rmd.resume" ]] || fail "dump not complete after resume"
fi

if want 6; then
echo "== 6. SIGTERM mid-run: clean exit, dump and map complete"
port=$(free_port)
"$EXE" serve --pace max --max-scans 50 --dump "$tmp/t" --map-out "$tmp/t/map" --port "$port" > "$tmp/6.log" 2>&1 &
sp=$!; pids+=($sp)
wait_up "$port" 60
wait_scans "$port" 2 300
kill -TERM "$sp"
rc=0; timeout 120 tail --pid="$sp" -f /dev/null || rc=$?
wait "$sp" || fail "serve exited $? after SIGTERM: $(tail -5 "$tmp/6.log")"
[[ -f "$tmp/t/dump.rmd" && -f "$tmp/t/map/map.ply" && -f "$tmp/t/map/trajectory.tum" ]] || fail "dump/map incomplete after SIGTERM"
grep -q "mapping stopped" "$tmp/6.log" || fail "no clean stop message"
fi

if want 7; then
echo "== 7. --listen 0.0.0.0 requires the token"
port=$(free_port)
"$EXE" serve --profile mapping3DDumpPlayback --input "$tmp/run" --listen 0.0.0.0 --port "$port" > "$tmp/7.log" 2>&1 &
sp=$!; pids+=($sp)
for _ in $(seq 1 100); do grep -q "token" "$tmp/7.log" && break; sleep 0.1; done
token=$(sed -n 's/.*generated access token \([0-9a-f]*\).*/\1/p' "$tmp/7.log")
[[ -n $token ]] || fail "no generated token printed"
for _ in $(seq 1 100); do curl -s -o /dev/null "http://127.0.0.1:$port/" && break; sleep 0.1; done
[[ $(curl -s -o /dev/null -w '%{http_code}' "http://127.0.0.1:$port/api/status") == 401 ]] || fail "no 401 without token"
[[ $(curl -s -o /dev/null -w '%{http_code}' -H "Authorization: Bearer $token" "http://127.0.0.1:$port/api/status") == 200 ]] || fail "token refused"
[[ $(curl -s -o /dev/null -w '%{http_code}' "http://127.0.0.1:$port/api/status?token=$token") == 200 ]] || fail "?token= refused"
kill "$sp"; wait "$sp" || true
fi

if want 8; then
echo "== 8. attacks: slowloris (200 sockets), SSE churn (300 clients), header bomb (1 M header lines, 4 at a time)"
rss_of() { awk '/VmRSS/ {print $2}' "/proc/$1/status"; }
# name port seconds [--ready=FILE]: the attack process (exec: $! is its pid, so a kill
# reaches it), niced by 19 once established: it stands for other machines (docs/server.md,
# "Where the server spends CPU during an attack"). The header
# bomb sends one bomb after the other (4 at a time) until its time is up, so that it
# lasts as long as the probe and the pace runs that measure during it.
attack() {
  case $1 in
    slowloris) exec python3 tests/server/attack.py slowloris "$2" "$3" 200 3 --nice=19 "${@:4}" ;;
    sse-churn) exec python3 tests/server/attack.py sse-churn "$2" "$3" 300 --nice=19 "${@:4}" ;;
    header-bomb) exec python3 tests/server/attack.py header-bomb "$2" "$3" 1000000 1000000 --nice=19 "${@:4}" ;;
  esac
}
wait_file() {  # file seconds what
  for _ in $(seq 1 $(( $2 * 10 ))); do [[ -s $1 ]] && return 0; sleep 0.1; done
  fail "$3 within $2 s"
}
for a in slowloris sse-churn header-bomb; do
  # (a) latency and memory against a finished map
  port=$(free_port)
  "$EXE" serve --profile mapping3DDumpPlayback --input "$tmp/run" --port "$port" > "$tmp/8.log" 2>&1 & sp=$!; pids+=($sp)
  wait_up "$port" 30
  for _ in $(seq 1 300); do [[ $(status "$port" | json 'd["state"]') == done ]] && break; sleep 0.2; done
  sleep 0.5; rss0=$(rss_of "$sp"); peak=$rss0
  rm -f "$tmp/ready"
  attack "$a" "$port" "$ATTACK_SECONDS" --ready="$tmp/ready" > "$tmp/attack.out" 2>&1 & ap=$!
  wait_file "$tmp/ready" 10 "$a: the attack was not established"
  python3 tests/server/attack.py probe "$port" $(( ATTACK_SECONDS - 2 )) 0.05 > "$tmp/probe.out" 2>&1 & pp=$!
  while kill -0 "$ap" 2>/dev/null; do r=$(rss_of "$sp"); (( r > peak )) && peak=$r; sleep 0.2; done
  arc=0; wait "$ap" || arc=$?
  prc=0; wait "$pp" || prc=$?
  sleep 1; rss1=$(rss_of "$sp"); (( rss1 > peak )) && peak=$rss1  # sampled every 0.2 s: a peak may fall between
  echo "$a: $(cat "$tmp/attack.out")"
  echo "$a: $(cat "$tmp/probe.out")"
  echo "$a: RSS before ${rss0} kB, peak ${peak} kB (+$(( peak - rss0 ))), 1 s after ${rss1} kB (+$(( rss1 - rss0 )))"
  (( arc == 0 )) || fail "$a: the attack did not get the expected answers"
  (( prc == 0 )) || fail "$a: /api/status failed during the attack"
  p99=$(sed -n 's/.*p99_ms=\([0-9.]*\).*/\1/p' "$tmp/probe.out")
  python3 -c "import sys; sys.exit(0 if float('$p99') < 200 else 1)" || fail "$a: /api/status p99 $p99 ms >= 200 ms"
  (( peak - rss0 < 20480 )) || fail "$a: RSS grew by $(( peak - rss0 )) kB (bound 20 MB)"
  (( rss1 - rss0 < 4096 )) || fail "$a: RSS stayed $(( rss1 - rss0 )) kB above the baseline after the attack"
  kill "$sp"; wait "$sp" || true
done

# (b) the mapper's pace during each attack vs unloaded: playback of a dump of the whole
# arena at max pace. An attacked run's timed scans are those that started after its
# attack was established (attack.py --ready): the first timed scan is the number of
# scans published then + 1, and the unloaded runs around it are timed over the same
# scans. Per scan: the mapper's wall time of add_scan (time_ms of /api/status, the
# sum of which is SessionResult::mapping_s).
timeout 600 "$EXE" serve --pace max --max-scans "$ATTACK_SCANS" --dump "$tmp/run8" --port 0 --exit-when-done \
  > "$tmp/8d.log" 2>&1 || { cat "$tmp/8d.log"; fail "serve with dump (step 8)"; }
grep -q "mapping done: $ATTACK_SCANS scans" "$tmp/8d.log" || fail "step 8's dump has not $ATTACK_SCANS scans: $(tail -2 "$tmp/8d.log")"
# CPU seconds (user + system) of the server's HTTP threads (the niced ones) and of all
# the others, exited ones included (the mapper, the dump reader, main).
cpu_of() {
  python3 - "$1" <<'PY'
import os, sys
pid = sys.argv[1]; hz = os.sysconf("SC_CLK_TCK")
f = lambda path: open(path).read().rsplit(")", 1)[1].split()
total = sum(int(x) for x in f(f"/proc/{pid}/stat")[11:13])
http = sum(int(v[11]) + int(v[12]) for v in (f(f"/proc/{pid}/task/{t}/stat") for t in os.listdir(f"/proc/{pid}/task")) if int(v[16]) > 0)
print(f"{http / hz:.2f} {(total - http) / hz:.2f}")
PY
}
: > "$tmp/8b.runs"
pace_run() {  # mode round
  local a=$1 r=$2 port first=0 ap=
  port=$(free_port)
  "$EXE" serve --profile mapping3DDumpPlayback --input "$tmp/run8" --port "$port" > "$tmp/8b.log" 2>&1 & sp=$!; pids+=($sp)
  if [[ $a != none ]]; then
    rm -f "$tmp/ready"
    attack "$a" "$port" 600 --ready="$tmp/ready" > "$tmp/8b.attack" 2>&1 & ap=$!
    wait_file "$tmp/ready" 30 "$a (pace run $r): the attack was not established"
    first=$(( $(status "$port" | json 'd["scans"]') + 1 ))
  fi
  for _ in $(seq 1 1200); do grep -q "mapping done" "$tmp/8b.log" && break; sleep 0.1; done
  grep -q "mapping done: $ATTACK_SCANS scans" "$tmp/8b.log" || fail "pace run $a $r did not map $ATTACK_SCANS scans: $(tail -3 "$tmp/8b.log")"
  [[ -z $ap ]] || kill -0 "$ap" 2>/dev/null || fail "pace run $a $r: the attack ended before the mapping: $(cat "$tmp/8b.attack")"
  status "$port" > "$tmp/8b.$a.$r.json" || fail "pace run $a $r: no final status"
  local cpu; cpu=$(cpu_of "$sp")
  local said=-
  if [[ -n $ap ]]; then
    kill -TERM "$ap" 2>/dev/null || true; wait "$ap" 2>/dev/null || true
    said=$(tail -1 "$tmp/8b.attack" | tr ' ' ','); said=${said:-no-output}
  fi
  kill "$sp"; wait "$sp" || true
  echo "$a $r $first $cpu $tmp/8b.$a.$r.json $said" >> "$tmp/8b.runs"
}
order=(none)
for r in $(seq 1 "$ATTACK_ROUNDS"); do order+=(slowloris sse-churn header-bomb none); done
k=0
for a in "${order[@]}"; do
  [[ $a == none ]] && k=$(( k + 1 ))
  pace_run "$a" "$k"
done
# ATTACK_RUNS_OUT=DIR keeps every run's /api/status and the run list (docs/server.md's figures).
[[ -n ${ATTACK_RUNS_OUT:-} ]] && { mkdir -p "$ATTACK_RUNS_OUT"; cp "$tmp"/8b.* "$ATTACK_RUNS_OUT"/; }
python3 tests/server/attack_pace.py "$tmp/8b.runs" "$ATTACK_MAX_SLOWDOWN" "$ATTACK_PATHOLOGY" ||
  fail "an attack slowed the mapper beyond its bound (median of the runs, see above)"
fi

echo "test_server_load: all steps passed"
