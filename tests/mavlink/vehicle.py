"""A PX4-like vehicle on MAVLink for the `hdwa mavlink` bridge, and a ground station that gives it
its mission and fence; every check of the bridge is made here, on what came over the link.

The vehicle (pymavlink, MAVLink 2) has two links: one to the companion computer (the bridge,
which listens with udpin) and one to the station. It sends HEARTBEAT (PX4, its mode in
custom_mode), HOME_POSITION, LOCAL_POSITION_NED and ATTITUDE at 20 Hz, and OBSTACLE_DISTANCE
(72 rays, 5 degrees apart, body frame) of a post that is on no map; it serves the mission
protocol both ways (the station uploads, the bridge downloads) and integrates the velocity and
yaw-rate setpoints it is sent through first-order lags.

The script flies: upload (mission of four waypoints, fence: an inclusion polygon and an exclusion
circle), offboard, the route; then out of offboard (setpoints must stop), back in (they resume),
then a silent state (no LOCAL_POSITION_NED or ATTITUDE: setpoints must stop within the bridge's
timeout, and none may come from a state older than it). It prints a summary and exits 1 on any
failed check.
"""

import argparse
import json
import math
import os
import sys
import time

os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil  # noqa: E402

HOME = (47.3977419, 8.5455938)  # PX4 SITL's default home, Zurich
WAYPOINTS = [(60.0, 20.0), (120.0, -30.0), (180.0, 10.0), (240.0, 0.0)]
WAYPOINT_RADIUS = 4.0
FENCE = [(-30.0, -80.0), (-30.0, 80.0), (280.0, 80.0), (280.0, -80.0)]
NO_FLY = ((150.0, -10.0), 12.0)
POST = ((90.0, 0.0), 4.0)
VEHICLE_RADIUS = 1.0
RATE = 50.0
TAU_V, TAU_YAW = 0.8, 0.5
PX4_POSCTL, PX4_OFFBOARD = 3 << 16, 6 << 16


def radii():
    a, f = 6378137.0, 1 / 298.257223563
    e2 = f * (2 - f)
    s2 = math.sin(math.radians(HOME[0])) ** 2
    return a * (1 - e2) / (1 - e2 * s2) ** 1.5, a / math.sqrt(1 - e2 * s2) * math.cos(math.radians(HOME[0]))


def degrees(p):
    """Flat-earth about home (centimetres over these few hundred metres)."""
    m, n = radii()
    return HOME[0] + math.degrees(p[0] / m), HOME[1] + math.degrees(p[1] / n)


def edge_distance(poly, p):
    best = math.inf
    for k in range(len(poly)):
        a, b = poly[k], poly[(k + 1) % len(poly)]
        ux, uy = b[0] - a[0], b[1] - a[1]
        t = max(0.0, min(1.0, ((p[0] - a[0]) * ux + (p[1] - a[1]) * uy) / (ux * ux + uy * uy)))
        best = min(best, math.hypot(a[0] + t * ux - p[0], a[1] + t * uy - p[1]))
    return best


def inside(poly, p):
    c = False
    for k in range(len(poly)):
        a, b = poly[k], poly[(k + 1) % len(poly)]
        if (a[1] > p[1]) != (b[1] > p[1]) and p[0] < a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]):
            c = not c
    return c


def mission_items(link, kind):
    """MISSION_ITEM_INT messages of the mission (kind 0) or the fence (kind 1)."""
    m = link.mav
    frame = mavutil.mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    items = []
    if kind == 0:
        for i, w in enumerate(WAYPOINTS):
            lat, lon = degrees(w)
            items.append((mavutil.mavlink.MAV_CMD_NAV_WAYPOINT, 0.0, WAYPOINT_RADIUS, lat, lon))
    else:
        for v in FENCE:
            lat, lon = degrees(v)
            items.append((mavutil.mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, float(len(FENCE)), 0.0, lat, lon))
        lat, lon = degrees(NO_FLY[0])
        items.append((mavutil.mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, NO_FLY[1], 0.0, lat, lon))
    return [
        m.mission_item_int_encode(1, 1, seq, frame, cmd, 0, 1, p1, p2, 0, 0, int(lat * 1e7), int(lon * 1e7), 20.0, kind)
        for seq, (cmd, p1, p2, lat, lon) in enumerate(items)
    ]


class Vehicle:
    def __init__(self, companion, station):
        self.bridge = mavutil.mavlink_connection(companion, source_system=1, source_component=1)
        self.station = mavutil.mavlink_connection(station, source_system=1, source_component=1)
        self.x = self.y = self.vn = self.ve = self.yaw = self.yaw_rate = 0.0
        self.cmd = (0.0, 0.0, 0.0)
        self.mode = PX4_POSCTL
        self.stored = {0: [], 1: []}  # uploaded by the station
        self.uploading = {}  # kind -> (count, items)
        self.setpoints = []  # (time, state_age, mode, x, y)
        self.statustext = []
        self.bridge_heartbeats = []
        self.downloads = {0: False, 1: False}
        self.reached = []
        self.last_state_sent = None
        self.silent = False
        self.heartbeats_sent = []  # (time, mode): the bridge learns the mode from these
        self.min_fence = self.min_no_fly = self.min_post = math.inf

    def send_state(self, now):
        ms = int(now * 1000) & 0xFFFFFFFF
        b = self.bridge.mav
        if int(now * RATE) % int(RATE) == 0:
            self.heartbeats_sent.append((now, self.mode))
            b.heartbeat_send(mavutil.mavlink.MAV_TYPE_QUADROTOR, mavutil.mavlink.MAV_AUTOPILOT_PX4,
                             mavutil.mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED,
                             self.mode, mavutil.mavlink.MAV_STATE_ACTIVE)
            b.home_position_send(int(HOME[0] * 1e7), int(HOME[1] * 1e7), 400000, 0, 0, 0, [1, 0, 0, 0], 0, 0, 0)
        if self.silent:
            return
        if int(now * RATE) % 2 == 0:  # 25 Hz
            b.local_position_ned_send(ms, self.x, self.y, -20.0, self.vn, self.ve, 0.0)
            b.attitude_send(ms, 0.0, 0.0, self.yaw, 0.0, 0.0, self.yaw_rate)
            self.last_state_sent = now
        if int(now * RATE) % 5 == 0:  # 10 Hz
            b.obstacle_distance_send(int(now * 1e6), mavutil.mavlink.MAV_DISTANCE_SENSOR_LASER, self.scan(), 5, 20, 3000,
                                     5.0, 0.0, mavutil.mavlink.MAV_FRAME_BODY_FRD)

    def scan(self):
        """72 rays clockwise from the nose, cm; max_distance + 1 where nothing is within 30 m."""
        (cx, cy), r = POST
        out = []
        for k in range(72):
            a = self.yaw + math.radians(5 * k)
            dx, dy = math.cos(a), math.sin(a)
            fx, fy = self.x - cx, self.y - cy
            b, c = fx * dx + fy * dy, fx * fx + fy * fy - r * r
            disc = b * b - c
            d = -b - math.sqrt(disc) if disc >= 0 else -1
            out.append(int(d * 100) if 0.2 <= d <= 30.0 else 3001)
        return out

    def step(self, dt):
        vn, ve, wr = self.cmd
        self.vn += (vn - self.vn) * dt / TAU_V
        self.ve += (ve - self.ve) * dt / TAU_V
        self.yaw_rate += (wr - self.yaw_rate) * dt / TAU_YAW
        self.x += self.vn * dt
        self.y += self.ve * dt
        self.yaw = (self.yaw + self.yaw_rate * dt + math.pi) % (2 * math.pi) - math.pi
        p = (self.x, self.y)
        self.min_fence = min(self.min_fence, edge_distance(FENCE, p) if inside(FENCE, p) else -1.0)
        self.min_no_fly = min(self.min_no_fly, math.hypot(p[0] - NO_FLY[0][0], p[1] - NO_FLY[0][1]) - NO_FLY[1])
        self.min_post = min(self.min_post, math.hypot(p[0] - POST[0][0], p[1] - POST[0][1]) - POST[1])
        k = len(self.reached)
        if k < len(WAYPOINTS) and math.hypot(p[0] - WAYPOINTS[k][0], p[1] - WAYPOINTS[k][1]) <= WAYPOINT_RADIUS:
            self.reached.append(round(time.monotonic() - self.t0, 2))

    def serve(self, link, msg, now):
        """The mission protocol, vehicle side, on either link."""
        t = msg.get_type()
        m = link.mav
        if t == "MISSION_COUNT":  # an upload begins
            self.uploading[msg.mission_type] = (msg.count, [])
            m.mission_request_int_send(msg.get_srcSystem(), msg.get_srcComponent(), 0, msg.mission_type)
        elif t == "MISSION_ITEM_INT" and msg.mission_type in self.uploading:
            count, items = self.uploading[msg.mission_type]
            if msg.seq == len(items):
                items.append(msg)
            if len(items) < count:
                m.mission_request_int_send(msg.get_srcSystem(), msg.get_srcComponent(), len(items), msg.mission_type)
            else:
                self.stored[msg.mission_type] = items
                del self.uploading[msg.mission_type]
                m.mission_ack_send(msg.get_srcSystem(), msg.get_srcComponent(), 0, msg.mission_type)
        elif t == "MISSION_REQUEST_LIST":
            m.mission_count_send(msg.get_srcSystem(), msg.get_srcComponent(), len(self.stored[msg.mission_type]), msg.mission_type)
        elif t == "MISSION_REQUEST_INT":
            items = self.stored[msg.mission_type]
            if msg.seq < len(items):
                i = items[msg.seq]
                m.mission_item_int_send(msg.get_srcSystem(), msg.get_srcComponent(), i.seq, i.frame, i.command, i.current,
                                        i.autocontinue, i.param1, i.param2, i.param3, i.param4, i.x, i.y, i.z, i.mission_type)
        elif t == "MISSION_ACK" and link is self.bridge and self.stored[msg.mission_type]:
            self.downloads[msg.mission_type] = True
        elif t == "SET_POSITION_TARGET_LOCAL_NED":
            age = now - self.last_state_sent if self.last_state_sent is not None else math.inf
            self.setpoints.append((now, age, self.mode, math.hypot(msg.vx, msg.vy) + abs(msg.yaw_rate)))
            if self.mode == PX4_OFFBOARD:
                self.cmd = (msg.vx, msg.vy, msg.yaw_rate)
        elif t == "STATUSTEXT":
            self.statustext.append((round(now, 2), msg.text))
        elif t == "HEARTBEAT" and msg.type == mavutil.mavlink.MAV_TYPE_ONBOARD_CONTROLLER:
            self.bridge_heartbeats.append(now)


class Station:
    """Uploads the mission and then the fence, as a ground station does before a flight."""

    def __init__(self, address):
        self.link = mavutil.mavlink_connection(address, source_system=255, source_component=190)
        self.queue = [0, 1]
        self.items = None
        self.acked = []
        self.sent_count_at = -1.0

    def poll(self, now):
        while (msg := self.link.recv_match(blocking=False)) is not None:
            t = msg.get_type()
            if t == "MISSION_REQUEST_INT" and self.items is not None:
                self.link.mav.send(self.items[msg.seq])
            elif t == "MISSION_ACK" and self.queue and msg.mission_type == self.queue[0]:
                self.acked.append((msg.mission_type, msg.type))
                self.queue.pop(0)
                self.items = None
        if self.queue and self.items is None or (self.queue and now - self.sent_count_at > 1.0):
            kind = self.queue[0]
            self.items = mission_items(self.link, kind)
            self.link.mav.mission_count_send(1, 1, len(self.items), kind)
            self.sent_count_at = now


def count_since(setpoints, t0):
    return sum(1 for p in setpoints if p[0] >= t0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bridge", required=True, help="udpout:HOST:PORT of the bridge's udpin")
    ap.add_argument("--station-port", type=int, required=True)
    ap.add_argument("--timeout", type=float, default=1.0, help="the bridge's --timeout, s")
    ap.add_argument("--budget", type=float, default=150.0)
    ap.add_argument("--prime", action="store_true",
                    help="the bridge runs with --prime: offboard is entered only once setpoints stream, as PX4 does, and "
                         "setpoints out of offboard must hold still")
    args = ap.parse_args()
    v = Vehicle(args.bridge, f"udpin:127.0.0.1:{args.station_port}")
    s = Station(f"udpout:127.0.0.1:{args.station_port}")
    v.t0 = time.monotonic()
    events = {}
    phase = "upload"
    next_tick = v.t0
    while True:
        now = time.monotonic() - v.t0
        if now > args.budget:
            events["budget"] = now
            break
        v.send_state(now)
        s.poll(now)
        for link in (v.station, v.bridge):
            while (msg := link.recv_match(blocking=False)) is not None:
                v.serve(link, msg, now)
        streaming = count_since(v.setpoints, now - 1.0) >= 3
        if phase == "upload" and not s.queue and (streaming or not args.prime):
            phase, v.mode = "route", PX4_OFFBOARD
            events["offboard"] = now
        elif phase == "route" and len(v.reached) == len(WAYPOINTS):
            phase, events["route_done"] = "hover", now
        elif phase == "hover" and now - events["route_done"] > 2.0:
            phase, v.mode, events["left_offboard"] = "out", PX4_POSCTL, now
            v.cmd = (0.0, 0.0, 0.0)
        elif phase == "out" and now - events["left_offboard"] > 2.0:
            phase, v.mode, events["back_offboard"] = "back", PX4_OFFBOARD, now
        elif phase == "back" and now - events["back_offboard"] > 2.0:
            phase, v.silent, events["silent"] = "silent", True, now
        elif phase == "silent" and now - events["silent"] > 3.0:
            break
        v.step(1.0 / RATE)
        next_tick += 1.0 / RATE
        time.sleep(max(0.0, next_tick - time.monotonic()))

    def count(t0, t1):
        return sum(1 for p in v.setpoints if t0 <= p[0] < t1)

    checks = []

    def check(ok, what):
        checks.append((bool(ok), what))

    check(all(v.downloads.values()), "the bridge downloaded the mission and the fence the station uploaded")
    check(s.acked == [(0, 0), (1, 0)], f"the uploads were accepted {s.acked}")
    check(len(v.bridge_heartbeats) >= 5, f"the bridge sends HEARTBEAT ({len(v.bridge_heartbeats)})")
    before = [p for p in v.setpoints if "offboard" in events and p[0] < events["offboard"]]
    if args.prime:
        check(before and all(p[3] == 0.0 for p in before), f"before offboard, only hold-still setpoints ({len(before)})")
    else:
        check(not before, f"no setpoint before offboard ({len(before)})")
    check(len(v.reached) == len(WAYPOINTS), f"every waypoint reached in order {v.reached}")
    check(v.min_fence >= VEHICLE_RADIUS, f"inside the fence, {v.min_fence:.2f} m from its edge at the closest")
    check(v.min_no_fly >= VEHICLE_RADIUS, f"outside the no-fly circle, {v.min_no_fly:.2f} m at the closest")
    check(v.min_post >= VEHICLE_RADIUS, f"clear of the post it only saw by OBSTACLE_DISTANCE, {v.min_post:.2f} m")
    if "left_offboard" in events:
        # The bridge hears of the mode by HEARTBEAT (1 Hz, as PX4 sends it): none once it has.
        told = min(t for t, mode in v.heartbeats_sent if t >= events["left_offboard"] and mode == PX4_POSCTL)
        late = [p for p in v.setpoints if told + 0.3 <= p[0] < events["back_offboard"]]
        if args.prime:
            check(late and all(p[3] == 0.0 for p in late), f"out of offboard, only hold-still setpoints ({len(late)})")
        else:
            check(not late, f"no setpoint once out of offboard was heard ({len(late)})")
        check(count(events["back_offboard"] + 0.5, events["silent"]) > 0, "setpoints again once back in offboard")
    if "silent" in events:
        after = count(events["silent"] + args.timeout + 0.3, math.inf)
        check(after == 0, f"setpoints stop within the timeout of the state going silent ({after} after)")
    stale = [p for p in v.setpoints if p[1] > args.timeout + 0.25]
    check(not stale, f"no setpoint from a state older than the timeout ({len(stale)})")
    texts = " | ".join(t for _, t in v.statustext)
    check("not in offboard" in texts and "link lost" in texts, f"the bridge said why it stopped: {texts}")
    first = next((p[0] for p in v.setpoints), math.inf)
    done = events.get("route_done", first)
    rate = count(first, done) / max(1e-9, done - first)
    print(json.dumps({"events": {k: round(t, 2) for k, t in events.items()}, "reached": v.reached, "setpoints": len(v.setpoints),
                      "setpoint_rate_hz": round(rate, 2), "statustext": v.statustext[-8:]}, indent=1))
    for ok, what in checks:
        print(("ok   " if ok else "FAIL ") + what)
    sys.exit(0 if all(ok for ok, _ in checks) else 1)


if __name__ == "__main__":
    main()
