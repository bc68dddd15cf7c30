#!/usr/bin/env bash
# Scale-out through a zenoh router (run by .ci/run; needs zenohd: `cargo build -p zenohd` builds
# target/debug/zenohd, or `cargo install zenohd`):
# zenohd on loopback, two `hdwa serve` instances connected to it, three ground stations flying the
# aligned scenario side by side through it. Each vehicle is planned by the instance its id hashes
# to, among the others.
#   ZENOHD=/path/to/zenohd bash examples/router-demo.sh
set -euo pipefail
cd "$(dirname "$0")/.."
ZENOHD=${ZENOHD:-zenohd}
cargo build -q --bin hdwa --example ground_station
tmp=$(mktemp -d)
# No multicast: everything goes through the router. (Leave gossip on: with zenoh 1.10, peers with
# gossip disabled were not routed to each other through zenohd.)
echo "{ mode: 'peer', scouting: { multicast: { enabled: false } } }" > "$tmp/peer.json5"
"$ZENOHD" --listen tcp/127.0.0.1:17447 --no-multicast-scouting > "$tmp/zenohd.log" 2>&1 &
pids=($!)
trap 'kill -TERM "${pids[@]}" 2>/dev/null || true; rm -rf "$tmp"' EXIT
sleep 2
for name in a b; do
  port=$([ $name = a ] && echo 18301 || echo 18302)
  target/debug/hdwa serve --http 127.0.0.1:$port --zenoh-config "$tmp/peer.json5" \
    --zenoh-connect tcp/127.0.0.1:17447 --zenoh-instance planner-$name > /dev/null 2> "$tmp/$name.err" &
  pids+=($!)
done
sleep 3
stations=()
# Side by side, 30 m apart: each vehicle is planned among the other two (api/zenoh.md, "Fleets
# over the stream").
east=-30
for id in uav1 uav2 uav3; do
  target/debug/examples/ground_station --config "$tmp/peer.json5" --connect tcp/127.0.0.1:17447 \
    --scenario aligned --id $id --east $east --speedup 4 > "$tmp/$id.out" 2>&1 &
  stations+=($!)
  east=$((east + 30))
done
wait "${stations[@]}"
status=0
planners=""
for id in uav1 uav2 uav3; do
  line=$(tail -1 "$tmp/$id.out")
  echo "$id: $line"
  case "$line" in reached*) ;; *) status=1 ;; esac
  planners="$planners $(grep -o 'planned by {[^}]*}' "$tmp/$id.out" || true)"
done
# Both instances must have planned some of the fleet (three ids hash to both of them).
for name in a b; do
  case "$planners" in *planner-$name*) ;; *) echo "planner-$name planned nothing"; status=1 ;; esac
done
exit $status
