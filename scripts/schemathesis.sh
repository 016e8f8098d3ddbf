#!/usr/bin/env bash
# Attacks the real server with schemathesis: every check, every phase (explicit examples,
# coverage, fuzzing, stateful sequences along the OpenAPI links), on a free loopback port with a
# throw-away database. Fails on any failure not allowed in scripts/schemathesis.toml (each
# allowance there says why).
#
#   scripts/schemathesis.sh        # CI size: 30 cases per operation and phase, 240 s at most
#   SCHEMATHESIS_MAX_EXAMPLES=300 SCHEMATHESIS_MAX_TIME=1800 scripts/schemathesis.sh   # long run
#
# Environment: SCHEMATHESIS_MAX_EXAMPLES (default 30), SCHEMATHESIS_MAX_TIME (seconds for the
# whole run, default 240), SCHEMATHESIS_SEED (default: random), SCHEMATHESIS_VENV (default
# target/schemathesis-venv), SCHEMATHESIS_REPORT_DIR (default target/schemathesis).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

version=4.32.5
venv=${SCHEMATHESIS_VENV:-target/schemathesis-venv}
max_examples=${SCHEMATHESIS_MAX_EXAMPLES:-30}
max_time=${SCHEMATHESIS_MAX_TIME:-240}
report_dir=${SCHEMATHESIS_REPORT_DIR:-target/schemathesis}

if ! "$venv/bin/st" --version 2>/dev/null | grep -q "$version"; then
    if ! python3 -m venv --help >/dev/null 2>&1 || ! python3 -c 'import ensurepip' 2>/dev/null; then
        if [ "$(id -u)" = 0 ]; then
            apt-get update -qq && apt-get install -y -qq python3-venv >/dev/null
        else
            echo "python3-venv is missing: install it (apt-get install python3-venv)" >&2
            exit 1
        fi
    fi
    rm -rf "$venv"
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --disable-pip-version-check "schemathesis==$version"
fi

# The test profile: after `cargo test` (as in .ci/run) nothing is left to build.
cargo build --locked --quiet --profile test
binary=target/debug/fleetplan

scratch=$(mktemp -d)
server_pid=
cleanup() {
    if [ -n "$server_pid" ]; then
        kill "$server_pid" 2>/dev/null || true
        wait "$server_pid" 2>/dev/null || true
    fi
    rm -rf "$scratch"
}
trap cleanup EXIT

port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
base="http://127.0.0.1:$port"
# Short deadlines keep every request bounded; the planning pool stays small like the machine.
RUST_LOG=warn "$binary" serve --addr "127.0.0.1:$port" --db "$scratch/fleet.db" \
    --shutdown-drain-ms 0 --default-deadline-ms 2000 --max-deadline-ms 2000 \
    --planning-workers 2 >"$scratch/server.log" 2>&1 &
server_pid=$!

for _ in $(seq 100); do
    if python3 -c "import urllib.request, sys; urllib.request.urlopen('$base/healthz', timeout=1)" 2>/dev/null; then
        break
    fi
    if ! kill -0 "$server_pid" 2>/dev/null; then
        echo "fleetplan serve exited:" >&2
        cat "$scratch/server.log" >&2
        exit 1
    fi
    sleep 0.1
done

seed=()
if [ -n "${SCHEMATHESIS_SEED:-}" ]; then
    seed=(--seed "$SCHEMATHESIS_SEED")
fi
mkdir -p "$report_dir"
# use_after_free is excluded on the command line (`--checks all` overrides the configuration's
# `enabled = false`); its reason is in scripts/schemathesis.toml.
# One worker: with two, Hypothesis's threads parse lambda sources at once and CPython 3.11's AST
# constructor, whose recursion counter the threads share, fails with "SystemError: AST constructor
# recursion depth mismatch" (CPython gh-106905; seen in the coverage phase, on 2026-12-24 in both
# the first run and its retry). The output is kept so that a run whose only problems are the
# tool's own errors (no check failed) can still be told apart and repeated once; a failed check
# never is.
run_schemathesis() {
    "$venv/bin/st" --config-file scripts/schemathesis.toml run "$base/openapi.json" \
        --checks all --exclude-checks use_after_free --phases examples,coverage,fuzzing,stateful \
        --max-examples "$max_examples" --max-time "$max_time" --request-timeout 10 --workers 1 \
        --report junit --report-dir "$report_dir" --no-color "${seed[@]}" 2>&1 |
        tee "$scratch/schemathesis.out"
    return "${PIPESTATUS[0]}"
}
status=0
run_schemathesis || status=$?
if [ "$status" != 0 ] && ! grep -q "FAILURES" "$scratch/schemathesis.out" &&
    grep -q "ERRORS" "$scratch/schemathesis.out"; then
    echo "schemathesis stopped on its own errors only (no check failed): running it once more" >&2
    status=0
    run_schemathesis || status=$?
fi

if grep -q "panicked" "$scratch/server.log"; then
    echo "the server logged a panic:" >&2
    grep -A5 "panicked" "$scratch/server.log" >&2
    status=1
fi
exit "$status"
