#!/usr/bin/env bash
# The OpenAPI contract checked the way a user's tools would: schemathesis with every check against
# the real binary on a loopback port. Usage: tests/contract/run.sh [HDWA_BIN]. Installs schemathesis
# into target/schemathesis-venv (PyPI) on first use. Fails on any failure schemathesis reports.
set -euo pipefail
cd "$(dirname "$0")/../.."
bin="${1:-target/debug/hdwa}"
venv=target/schemathesis-venv
if [ ! -x "$venv/bin/schemathesis" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q "schemathesis>=4,<5"
fi
log=$(mktemp)
"$bin" serve --http 127.0.0.1:0 --no-zenoh > "$log" 2>&1 &
pid=$!
trap 'kill $pid 2>/dev/null || true; rm -f "$log"' EXIT
for _ in $(seq 1 100); do
  url=$(sed -n 's/^listening on //p' "$log" | head -1)
  [ -n "$url" ] && break
  sleep 0.1
done
[ -n "$url" ] || { echo "hdwa serve did not start:"; cat "$log"; exit 1; }
# A fixed seed: the same cases every run, so a red run is reproducible (SCHEMATHESIS_SEED overrides).
# The request timeout and the response-time check are past the service's own 60 s deadline, so that
# a schema-valid request that costs that much gets the contract's answer (504 timeout) rather than
# failing the tool's 10 s default: a
# hybrid flight of the default 300 s toward a target 424 km away took 10-30 s on this project's
# 2-core machines once straightening doubled the rollouts per cycle.
"$venv/bin/schemathesis" --config-file tests/contract/schemathesis.toml run api/openapi.yaml \
  --url "$url" --checks all --max-examples "${SCHEMATHESIS_EXAMPLES:-100}" --seed "${SCHEMATHESIS_SEED:-1}" \
  --request-timeout 70 --max-response-time 70
