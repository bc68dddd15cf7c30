//! `hdwa mavlink`: the planner flying a PX4 or ArduPilot vehicle as a companion computer does.
//!
//! One link, one thread reading it and one running the bridge at the control rate:
//! 1. announce itself with a HEARTBEAT (an onboard controller) once a second;
//! 2. read the vehicle: HEARTBEAT (its mode), LOCAL_POSITION_NED and ATTITUDE (the state),
//!    HOME_POSITION or else GLOBAL_POSITION_INT (where the local frame lies on the earth), and
//!    OBSTACLE_DISTANCE (a range scan);
//! 3. download the mission and the fence (the mission protocol, `download`);
//! 4. while the vehicle is in offboard (PX4) or guided (ArduPilot) mode, plan each period with
//!    the hybrid planner along the mission's waypoints, inside the fence and clear of the scan,
//!    and stream SET_POSITION_TARGET_LOCAL_NED (north and east velocity, yaw rate).
//!
//! It stops commanding, and says why on its log and to the vehicle (STATUSTEXT), when the
//! vehicle leaves that mode, when its state is older than the timeout (a lost link), or when a
//! plan fails; it starts again when all is well again. No setpoint is ever sent from a state
//! older than the timeout.

mod download;
pub mod items;

use std::sync::mpsc;
use std::time::{Duration, Instant};

use mavlink::dialects::common::{self as mav, MavMessage};
use mavlink::{MavConnection, MavHeader};

use crate::api::{Engine, PlanRequest, StateSpec, WorldSpec};
use crate::geo::{Origin, Tangent};
use crate::planner::PlannerParams;
use crate::rollout::Goal;
use crate::vehicle::{Vehicle, Velocity};
use download::Download;

/// Longest the vehicle's HEARTBEAT may be missing before the link counts as lost.
const HEARTBEAT_SILENCE: Duration = Duration::from_secs(3);

/// How long after finding no mission the bridge asks for one again.
const AGAIN: Duration = Duration::from_secs(2);

/// What the bridge is told on the command line.
pub struct Options {
    /// A MAVLink connection string: udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT (tcpout),
    /// tcpin:HOST:PORT, serial:DEVICE:BAUD.
    pub connect: String,
    /// Oldest state (s) a setpoint may be planned from, and longest silence of the vehicle.
    pub timeout: f64,
    pub vehicle: Vehicle,
    pub planner: PlannerParams,
    /// Our MAVLink system and component ids (the vehicle's system, the onboard computer's id).
    pub system: u8,
    pub component: u8,
    /// Out of offboard mode, stream zero-velocity setpoints (PX4 switches to offboard only once
    /// setpoints arrive); off by default, so that nothing is sent outside the mode.
    pub prime: bool,
    /// Stop after this many seconds (for tests and trials); run for ever if left out.
    pub duration: Option<f64>,
}

/// The connection string as the mavlink crate reads it (MAVProxy's `tcp:` is its `tcpout:`).
pub fn address(connect: &str) -> String {
    match connect.strip_prefix("tcp:") {
        Some(rest) => format!("tcpout:{rest}"),
        None => connect.to_string(),
    }
}

/// The vehicle as last heard, each part with when it came.
#[derive(Default)]
struct Heard {
    heartbeat: Option<(mav::HEARTBEAT_DATA, Instant)>,
    position: Option<(mav::LOCAL_POSITION_NED_DATA, Instant)>,
    attitude: Option<(mav::ATTITUDE_DATA, Instant)>,
    origin: Option<Origin>,
    scan: Option<(mav::OBSTACLE_DISTANCE_DATA, Instant)>,
    system: Option<u8>,
}

/// Is the vehicle in the mode an outside controller may fly it in?
fn offboard(h: &mav::HEARTBEAT_DATA) -> bool {
    match h.autopilot {
        // PX4's main mode is the custom mode's third byte; 6 is OFFBOARD.
        mav::MavAutopilot::MAV_AUTOPILOT_PX4 => (h.custom_mode >> 16) & 0xff == 6,
        // ArduPilot's GUIDED: 4 for copters and helicopters, 15 for planes (QuadPlane VTOLs too).
        mav::MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA => match h.mavtype {
            mav::MavType::MAV_TYPE_FIXED_WING
            | mav::MavType::MAV_TYPE_VTOL_TAILSITTER_DUOROTOR
            | mav::MavType::MAV_TYPE_VTOL_TAILSITTER_QUADROTOR
            | mav::MavType::MAV_TYPE_VTOL_TILTROTOR
            | mav::MavType::MAV_TYPE_VTOL_FIXEDROTOR
            | mav::MavType::MAV_TYPE_VTOL_TAILSITTER
            | mav::MavType::MAV_TYPE_VTOL_TILTWING => h.custom_mode == 15,
            _ => h.custom_mode == 4,
        },
        _ => false,
    }
}

/// Why the bridge is not commanding, or `None` while it is: short, as STATUSTEXT carries 50
/// characters, and the same words for as long as the cause lasts (it is said once).
fn hold_reason(heard: &Heard, now: Instant, timeout: Duration) -> Option<String> {
    let fresh = |at: Instant| now.duration_since(at) <= timeout;
    let Some((hb, at)) = &heard.heartbeat else { return Some("no HEARTBEAT yet".into()) };
    // HEARTBEAT comes once a second: the link is lost after three missed, whatever the state's
    // own (shorter) timeout.
    let silence = timeout.max(HEARTBEAT_SILENCE);
    if now.duration_since(*at) > silence {
        return Some(format!("link lost: no HEARTBEAT in {:.1} s", silence.as_secs_f64()));
    }
    if !offboard(hb) {
        return Some(format!("not in offboard/guided (mode {:#x})", hb.custom_mode));
    }
    match (&heard.position, &heard.attitude) {
        (Some((_, p)), Some((_, a))) if fresh(*p) && fresh(*a) => None,
        (Some(_), Some(_)) => Some(format!("link lost: no state in {:.1} s", timeout.as_secs_f64())),
        _ => Some("no LOCAL_POSITION_NED/ATTITUDE yet".into()),
    }
}

/// The state in the planner's terms: position north and east, heading, body velocity.
fn state(p: &mav::LOCAL_POSITION_NED_DATA, a: &mav::ATTITUDE_DATA) -> StateSpec {
    let heading = a.yaw as f64;
    let (s, c) = heading.sin_cos();
    let (vn, ve) = (p.vx as f64, p.vy as f64);
    StateSpec {
        position: [p.x as f64, p.y as f64],
        heading,
        // NED yaw rate is clockwise seen from above, as omega is.
        velocity: Velocity { vx: vn * c + ve * s, vy: -vn * s + ve * c, omega: a.yawspeed as f64 },
    }
}

pub fn run(opts: Options, engine: &Engine) -> Result<(), String> {
    let link = mavlink::connect::<MavMessage>(&address(&opts.connect))
        .map_err(|e| format!("cannot open {}: {e} (try udpin:0.0.0.0:14540, udpout:HOST:PORT, tcp:HOST:PORT or serial:/dev/ttyACM0:57600)", opts.connect))?;
    let link = std::sync::Arc::new(link);
    let (tx, rx) = mpsc::channel::<(MavHeader, MavMessage)>();
    let reader = link.clone();
    std::thread::spawn(move || {
        loop {
            match reader.recv() {
                Ok(m) => {
                    if tx.send(m).is_err() {
                        return;
                    }
                }
                // A garbled frame or a closed socket: keep reading (a UDP link comes back).
                Err(_) => std::thread::sleep(Duration::from_millis(5)),
            }
        }
    });
    let header = MavHeader { system_id: opts.system as u32, component_id: opts.component, sequence: 0 };
    let send = |m: &MavMessage| {
        let _ = link.send(&header, m);
    };
    let say = |severity: mav::MavSeverity, text: &str| {
        tracing::info!("{text}");
        let mut bytes = [0u8; 50];
        bytes.iter_mut().zip(text.bytes()).for_each(|(d, s)| *d = s);
        let text = mavlink::types::CharArray::new(bytes);
        send(&MavMessage::STATUSTEXT(mav::STATUSTEXT_DATA { severity, text, ..Default::default() }));
    };
    // A setpoint every control period, as the planner plans for.
    let (period, timeout) = (Duration::from_secs_f64(opts.planner.dt), Duration::from_secs_f64(opts.timeout));
    let started = Instant::now();
    let mut heard = Heard::default();
    let (mut mission, mut fence) = (
        Download::new(mav::MavMissionType::MAV_MISSION_TYPE_MISSION),
        Download::new(mav::MavMissionType::MAV_MISSION_TYPE_FENCE),
    );
    let mut plan = Plan::default();
    let (mut next_tick, mut next_heartbeat) = (Instant::now(), Instant::now());
    let mut holding: Option<String> = Some(String::new());
    let mut was_offboard = false;
    while opts.duration.is_none_or(|d| started.elapsed().as_secs_f64() < d) {
        // Everything heard until the next period, then the period's work.
        while let Ok((h, m)) = rx.recv_timeout(next_tick.saturating_duration_since(Instant::now())) {
            if heard.system.is_some_and(|s| s as u32 != h.system_id) {
                continue;
            }
            let now = Instant::now();
            match &m {
                MavMessage::HEARTBEAT(hb) if hb.autopilot != mav::MavAutopilot::MAV_AUTOPILOT_INVALID => {
                    heard.system = Some(h.system_id as u8);
                    heard.heartbeat = Some((hb.clone(), now));
                }
                MavMessage::LOCAL_POSITION_NED(p) => heard.position = Some((p.clone(), now)),
                MavMessage::ATTITUDE(a) => heard.attitude = Some((a.clone(), now)),
                MavMessage::OBSTACLE_DISTANCE(o) => heard.scan = Some((o.clone(), now)),
                MavMessage::HOME_POSITION(home) => {
                    // The local frame's zero is home less home's own local position.
                    let at = Tangent::new(Origin {
                        lat: home.latitude as f64 * 1e-7,
                        lon: home.longitude as f64 * 1e-7,
                        alt: 0.0,
                    });
                    let (lat, lon) = at.lat_lon([-(home.x as f64), -(home.y as f64)]);
                    heard.origin = Some(Origin { lat, lon, alt: 0.0 });
                }
                MavMessage::GLOBAL_POSITION_INT(g) if heard.origin.is_none() => {
                    if let Some((p, _)) = &heard.position {
                        let at = Tangent::new(Origin { lat: g.lat as f64 * 1e-7, lon: g.lon as f64 * 1e-7, alt: 0.0 });
                        let (lat, lon) = at.lat_lon([-(p.x as f64), -(p.y as f64)]);
                        heard.origin = Some(Origin { lat, lon, alt: 0.0 });
                    }
                }
                _ => {}
            }
            if let Some(target) = heard.system {
                for d in [&mut mission, &mut fence] {
                    if let Some(reply) = d.take(&m, target) {
                        send(&reply);
                    }
                }
            }
        }
        let now = Instant::now();
        next_tick = (next_tick + period).max(now);
        if now >= next_heartbeat {
            next_heartbeat = now + Duration::from_secs(1);
            send(&MavMessage::HEARTBEAT(mav::HEARTBEAT_DATA {
                custom_mode: 0,
                mavtype: mav::MavType::MAV_TYPE_ONBOARD_CONTROLLER,
                autopilot: mav::MavAutopilot::MAV_AUTOPILOT_INVALID,
                base_mode: mav::MavModeFlag::empty(),
                system_status: mav::MavState::MAV_STATE_ACTIVE,
                mavlink_version: 3,
            }));
        }
        let Some(target) = heard.system else { continue };
        // The mission and the fence are read again each time the vehicle enters offboard or
        // guided mode: what the station uploaded last is what is flown.
        let entered = heard.heartbeat.as_ref().is_some_and(|(hb, _)| offboard(hb));
        if entered && !was_offboard {
            (mission, fence) = (Download::new(mission.kind()), Download::new(fence.kind()));
            plan.ready = false;
        }
        was_offboard = entered;
        // The mission first, then the fence, one protocol exchange at a time.
        let active = if !mission.done() { &mut mission } else { &mut fence };
        if let Some(request) = active.poll(now, target) {
            send(&request);
        }
        if let (true, true, Some(origin)) = (mission.done(), fence.done(), heard.origin)
            && !plan.ready
        {
            plan.prepare(&mission.items, &fence.items, origin);
            say(
                mav::MavSeverity::MAV_SEVERITY_INFO,
                &format!("hdwa: {} waypoints, {} fence items", plan.route.len(), fence.items.len()),
            );
            if plan.route.is_empty() {
                // Nothing to fly yet: ask again shortly, for the mission a station uploads later.
                plan.ready = false;
                (mission, fence) = (Download::new(mission.kind()), Download::new(fence.kind()));
                mission.defer(now + AGAIN);
            }
        }
        let reason = if plan.ready { hold_reason(&heard, now, timeout) } else { Some("no mission yet".into()) };
        let command = match reason {
            Some(why) => Err(why),
            None => plan.cycle(&heard, engine, &opts, target, &send),
        };
        match command {
            Ok(setpoint) => {
                // Checked again at sending: the plan took time, and the state may have aged past it.
                if let Some(why) = hold_reason(&heard, Instant::now(), timeout) {
                    say(mav::MavSeverity::MAV_SEVERITY_WARNING, &format!("hdwa: stop: {why}"));
                    holding = Some(why);
                    continue;
                }
                send(&setpoint);
                if holding.take().is_some() {
                    say(mav::MavSeverity::MAV_SEVERITY_INFO, "hdwa: commanding");
                }
            }
            Err(why) => {
                if holding.as_deref() != Some(why.as_str()) {
                    say(mav::MavSeverity::MAV_SEVERITY_WARNING, &format!("hdwa: stop: {why}"));
                    holding = Some(why);
                }
                // PX4 enters offboard only once setpoints are streaming: with --prime, a vehicle
                // that is merely out of that mode (link and state fine) gets "hold still".
                let out_of_mode = heard.heartbeat.as_ref().is_some_and(|(hb, _)| !offboard(hb));
                if opts.prime
                    && out_of_mode
                    && heard.position.as_ref().is_some_and(|(_, at)| now.duration_since(*at) <= timeout)
                {
                    send(&setpoint(started, target, 0.0, 0.0, 0.0));
                }
            }
        }
    }
    Ok(())
}

/// SET_POSITION_TARGET_LOCAL_NED for a north and east velocity (m/s) and a yaw rate (rad/s), the
/// height held (vz 0); `boot` is when the bridge began, for time_boot_ms.
fn setpoint(boot: Instant, target: u8, vn: f64, ve: f64, yaw_rate: f64) -> MavMessage {
    use mav::PositionTargetTypemask as M;
    let mask = M::POSITION_TARGET_TYPEMASK_X_IGNORE
        | M::POSITION_TARGET_TYPEMASK_Y_IGNORE
        | M::POSITION_TARGET_TYPEMASK_Z_IGNORE
        | M::POSITION_TARGET_TYPEMASK_AX_IGNORE
        | M::POSITION_TARGET_TYPEMASK_AY_IGNORE
        | M::POSITION_TARGET_TYPEMASK_AZ_IGNORE
        | M::POSITION_TARGET_TYPEMASK_YAW_IGNORE;
    MavMessage::SET_POSITION_TARGET_LOCAL_NED(mav::SET_POSITION_TARGET_LOCAL_NED_DATA {
        time_boot_ms: boot.elapsed().as_millis() as u32,
        vx: vn as f32,
        vy: ve as f32,
        vz: 0.0,
        yaw_rate: yaw_rate as f32,
        type_mask: mask,
        target_system: target,
        target_component: 1,
        coordinate_frame: mav::MavFrame::MAV_FRAME_LOCAL_NED,
        ..Default::default()
    })
}

/// The route and the fenced world, and the planning of each period.
#[derive(Default)]
struct Plan {
    ready: bool,
    route: Vec<Goal>,
    /// Mission sequence numbers of the route's waypoints, and how many are passed.
    seqs: Vec<u16>,
    passed: usize,
    world: WorldSpec,
    last: Option<[f64; 2]>,
    boot: Option<Instant>,
}

impl Plan {
    fn prepare(
        &mut self,
        mission: &[mav::MISSION_ITEM_INT_DATA],
        fence: &[mav::MISSION_ITEM_INT_DATA],
        origin: Origin,
    ) {
        let t = Tangent::new(origin);
        let (route, seqs) = items::route(mission, &t);
        // The same mission again (offboard entered anew) goes on from where it was.
        if route != self.route {
            self.passed = 0;
        }
        (self.route, self.seqs) = (route, seqs);
        let doc = items::fence(fence, &t);
        // The fence goes through the service's own GeoJSON reading: the same zones and cover.
        let mut world = serde_json::Map::new();
        world.insert("obstacles".into(), serde_json::Value::Array(Vec::new()));
        if let Err(e) = crate::api::geojson::add_to_world(&mut world, &doc, &t, "fence") {
            tracing::warn!("the fence is not used: {e}");
        }
        self.world = serde_json::from_value(serde_json::Value::Object(world)).unwrap_or_default();
        self.ready = true;
    }

    /// One period: pass waypoints, plan, and the setpoint to send (or why there is none).
    fn cycle(
        &mut self,
        heard: &Heard,
        engine: &Engine,
        opts: &Options,
        target: u8,
        send: &dyn Fn(&MavMessage),
    ) -> Result<MavMessage, String> {
        let (Some((p, _)), Some((a, _))) = (&heard.position, &heard.attitude) else { unreachable!("checked fresh") };
        let s = state(p, a);
        let before = self.last.replace(s.position).unwrap_or(s.position);
        while self.passed < self.route.len() {
            let w = &self.route[self.passed];
            if crate::sim::entry((before[0], before[1]), (s.position[0], s.position[1]), w.position, w.radius).is_none()
            {
                break;
            }
            send(&MavMessage::MISSION_ITEM_REACHED(mav::MISSION_ITEM_REACHED_DATA { seq: self.seqs[self.passed] }));
            self.passed += 1;
        }
        let boot = *self.boot.get_or_insert_with(Instant::now);
        let hover = |vn: f64, ve: f64, yaw_rate: f64| setpoint(boot, target, vn, ve, yaw_rate);
        if self.route.is_empty() {
            return Err("the mission has no waypoint to fly".into());
        }
        if self.passed == self.route.len() {
            // The route is flown: hold where the vehicle is.
            return Ok(hover(0.0, 0.0, 0.0));
        }
        let mut world = self.world.clone();
        if let Some((o, at)) = &heard.scan
            && at.elapsed().as_secs_f64() <= opts.timeout
            && let Some(scan) = items::scan(o, s.position, s.heading)
        {
            world.obstacles.push(scan.into());
        }
        let route = self.route[self.passed..].to_vec();
        let req = PlanRequest {
            origin: None,
            vehicle: opts.vehicle.clone(),
            planner: opts.planner.clone(),
            world,
            state: s,
            goal: *route.last().expect("not empty"),
            route,
            evaluation: false,
            stamp: None,
            deadline: None,
        };
        let reply = engine.plan(&req).map_err(|e| {
            tracing::warn!("the plan failed: {e}");
            format!("plan failed: {}", e.field.as_deref().unwrap_or(e.code.name()))
        })?;
        let c = reply.command;
        let (sin, cos) = s.heading.sin_cos();
        Ok(hover(c.vx * cos - c.vy * sin, c.vx * sin + c.vy * cos, c.omega))
    }
}
