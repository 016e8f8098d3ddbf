#!/usr/bin/env bash
# The figures of docs/benchmarks.md ("k6 load tests"): on one release server, /healthz (the
# ceiling) and `POST /v1/plan` of the paper's 5 robots with MRPP by map_id, each with k6 and with
# the Rust generator (examples/loadtest.rs) at the same concurrency, then loadtests/reservations.js
# on a fresh server per concurrency. Prints one markdown table.
#
#   loadtests/bench.sh                 # 1, 8 and 64 VUs, 10 s each (about 3 minutes)
#   CONCURRENCY="1 8" SECONDS_EACH=5 loadtests/bench.sh
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
# shellcheck source=lib/server.sh
source loadtests/lib/server.sh

concurrency=${CONCURRENCY:-1 8 64}
seconds=${SECONDS_EACH:-10}
ensure_k6
cargo build --release --locked --quiet --bin fleetplan --example loadtest
generator=${CARGO_TARGET_DIR:-target}/release/examples/loadtest
results=$(mktemp)

# k6 summary -> "2xx/s (granted/s for reservations) | p50 | p99" (ms), from --summary-export.
k6_row() {
    python3 - "$1" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))["metrics"]
if "reservations_granted" in m:
    # Reservations: granted per second, latency of the reservation requests (201 and 409).
    d = m["http_req_duration{name:POST reservation}"]
    rate = m["reservations_granted"]["rate"]
else:
    d = m["http_req_duration{expected_response:true}"]
    rate = m["http_reqs"]["rate"] * (1 - m["http_req_failed"]["value"])
print(f"{rate:,.0f} | {d['med']:.2f} | {d['p(99)']:.2f}")
PY
}

# Rust generator output -> the same columns (2xx answers only).
generator_row() {
    python3 -c '
import re, sys
text = sys.stdin.read()
line = next(l for l in text.splitlines() if l.startswith("2xx only:"))
p50, p99 = re.search(r"p50 ([\d.]+).*p99 ([\d.]+)", line).groups()
rate = re.search(r"\(\d+ answers, (\d+)/s\)", line).group(1)
print(f"{int(rate):,} | {float(p50):.2f} | {float(p99):.2f}")'
}

k6_run() {
    local script=$1 vus=$2 out=$scratch/summary.json
    BASE_URL=$base API_KEYS=$api_keys SCENARIO=${3:-} VUS=$vus DURATION=${seconds}s \
        ALGORITHMS=mrpp FLEET_SIZE=5 P95_MS=100000 P99_MS=100000 MIN_GRANTED_PER_S=0 \
        timeout 600 "$k6" run --quiet --summary-trend-stats "avg,med,p(95),p(99),max" \
        --summary-export "$out" "$script" >/dev/null 2>&1 || true
    k6_row "$out"
}

start_server
alpha_key=${api_keys#alpha:}
alpha_key=${alpha_key%%,*}
map_id=$(python3 -c 'import json; print(json.dumps(json.load(open("examples/paper.json"))["workspace"]))' \
    | curl -s -H 'content-type: application/json' -H "authorization: Bearer $alpha_key" \
        --data-binary @- "$base/v1/maps" | python3 -c 'import json,sys; print(json.load(sys.stdin)["map_id"])')
for c in $concurrency; do
    echo "| /healthz | $c | k6 | $(k6_run loadtests/healthz.js "$c") |" >>"$results"
    echo "| /healthz | $c | Rust generator | $("$generator" --url "$base/healthz" --connections "$c" --duration "$seconds" | generator_row) |" >>"$results"
    echo "| POST /v1/plan (paper, 5 robots, MRPP) | $c | k6 | $(k6_run loadtests/plan.js "$c") |" >>"$results"
    echo "| POST /v1/plan (paper, 5 robots, MRPP) | $c | Rust generator | $("$generator" --url "$base/v1/plan" --body loadtests/plan-paper.json --map-id "$map_id" --connections "$c" --duration "$seconds" | generator_row) |" >>"$results"
done
stop_server
for c in $concurrency; do
    start_server
    echo "| reservations.js (100 robots, 500 racks) | $c | k6 | $(k6_run loadtests/reservations.js "$c" "$scratch/warehouse-100.json") |" >>"$results"
    stop_server
done

echo "| requests | VUs / connections | client | 2xx/s (granted/s) | p50 ms | p99 ms |"
echo "| --- | --- | --- | --- | --- | --- |"
cat "$results"
rm -f "$results"
