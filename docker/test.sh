#!/usr/bin/env bash
# The two computers as containers, end to end: the daemon and the arm on a
# private network with CURVE on, until the demo is solved; then the link is
# cut and restored, the daemon is killed and resumed from its checkpoint,
# and unauthenticated clients try to connect. Exits non-zero at the first
# check that fails, printing the containers' logs.
#
#   docker/test.sh
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
export HRRTC_TAG=test
project=hrrtctest
net=${project}_link
host=$(rustc -vV | sed -n 's/^host: //p')
bin=target/static/$host/release

docker/build.sh

work=$(mktemp -d)
keys=$work/keys
state=$work/state
mkdir -p "$keys" "$state"
for name in daemon arm probe intruder; do
    "$bin/hrrtc" keygen "$keys/$name" >/dev/null 2>&1
done
cat "$keys/arm.pub" "$keys/probe.pub" > "$keys/clients"
export HRRTC_KEYS=$keys HRRTC_STATE=$state HRRTC_UID=$(id -u) HRRTC_GID=$(id -g)

compose() { docker-compose -p "$project" -f docker/compose.yml "$@"; }
ok=0
cleanup() {
    if [ "$ok" != 1 ]; then
        echo "--- logs"
        compose logs --no-color 2>&1 | tail -n 60 || true
    fi
    compose down -v --remove-orphans >/dev/null 2>&1 || true
    rm -rf "$work"
}
trap cleanup EXIT
compose down -v --remove-orphans >/dev/null 2>&1 || true

# `hrrtc status` from a third container on the link network, with the
# probe's key (or other keys, or none).
status_as() {
    local key=$1
    shift
    local auth=()
    if [ -n "$key" ]; then
        auth=(--curve-secret "/keys/$key.key" --server-key /keys/daemon.pub)
    fi
    docker run --rm --network "$net" --user "$HRRTC_UID:$HRRTC_GID" \
        -v "$keys:/keys:ro" --entrypoint /usr/bin/hrrtc "hrrtc/hrrtc-arm:$HRRTC_TAG" \
        status --connect hrrtcd "${auth[@]}" "$@"
}
status() { status_as probe "$@"; }
# A value of the status (Python expression on `s`).
field() { python3 -c 'import json, sys; s = json.loads(sys.stdin.read()); print(eval(sys.argv[1]))' "$1"; }
# Polls the status until the expression is true, at most $2 seconds.
wait_for() {
    local expr=$1 limit=$2 what=$3 t0=$SECONDS out
    while [ $((SECONDS - t0)) -lt "$limit" ]; do
        if out=$(status 2>/dev/null) && [ "$(echo "$out" | field "$expr")" = True ]; then
            last=$out
            return 0
        fi
        sleep 1
    done
    echo "FAIL: $what within ${limit}s (last status: ${out:-none})"
    exit 1
}

compose up -d
wait_for "s['solved'] and s['device_states'] > 0 and s['link'] == 'up'" 180 "the demo solved across the network, the arm linked"
solved_nodes=$(echo "$last" | field "s['nodes']")
echo "ok: solved across the network, CURVE on ($solved_nodes nodes, $(echo "$last" | field "s['elapsed_s']") s)"

# 1. The link cut: the daemon goes stale and stops the operator's modes.
docker network disconnect "$net" "${project}_arm_1"
wait_for "s['link'] == 'stale'" 30 "the daemon going stale after the link cut"
states=$(echo "$last" | field "s['device_states']")
echo "ok: link cut, the daemon is stale ($states device states so far)"
docker network connect "$net" "${project}_arm_1"
wait_for "s['link'] == 'up' and s['device_states'] > $states and s['nodes'] >= $solved_nodes" 60 \
    "the link back up with no node lost"
echo "ok: link restored, states flow again, $(echo "$last" | field "s['nodes']") nodes"

# 2. The daemon killed (SIGKILL) and restarted with --resume.
before=$(echo "$last" | field "s['nodes']")
docker kill "${project}_hrrtcd_1" >/dev/null
test -s "$state/checkpoint.bin" || { echo "FAIL: no checkpoint after the kill"; exit 1; }
compose start hrrtcd >/dev/null
wait_for "s['solved'] and s['nodes'] >= $before" 60 "the roadmap back after the restart"
restored=$(echo "$last" | field "s['nodes']")
wait_for "s['link'] == 'up'" 60 "the arm reconnected to the restarted daemon"
echo "ok: killed and resumed: $restored nodes back of $before, solved, the arm reconnected"

# 3. Peers without an allowed key: refused at the handshake, and counted.
if status_as "" --timeout 1 >/dev/null 2>&1; then
    echo "FAIL: a client without keys was answered"
    exit 1
fi
if status_as intruder --timeout 1 >/dev/null 2>&1; then
    echo "FAIL: a client with a key not on the list was answered"
    exit 1
fi
wait_for "s['connections']['greeting'] >= 1 and s['connections']['authentication'] >= 1" 10 \
    "the refused clients counted"
echo "ok: unauthenticated and unlisted clients refused ($(echo "$last" | field "s['connections']"))"
ok=1
echo "docker test passed"
