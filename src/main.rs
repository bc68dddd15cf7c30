//! `hdwa`: the command line over the hybrid-dwa library (wire types: `api/openapi.yaml`).

use std::io::Read;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use hybrid_dwa::api::{ApiError, Code, Engine, Limits, PlanRequest, Scenario, SimulateReply, SimulateRequest, parse};
use hybrid_dwa::objective::ObjectiveKind;
use hybrid_dwa::planner::PlanStatus;
use hybrid_dwa::suite::{self, Family};
use hybrid_dwa::vehicle::ResponseModel;
use hybrid_dwa::window::Mode;

#[derive(Parser)]
#[command(name = "hdwa", version, about = "Hybrid dynamic window approach planner for VTOL UAVs")]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Fly a scenario file or /v1/simulate request (`-` for stdin); prints the reply JSON.
    Simulate {
        /// Scenario file, bare /v1/simulate request, built-in scenario name (`hdwa scenarios`), or `-` for stdin.
        file: String,
        /// The planner mode (`planner.mode`); the file's own (default: hybrid) if left out.
        #[arg(long, value_enum)]
        mode: Option<Mode>,
        /// The response model (`vehicle.model`); the file's own if left out.
        #[arg(long, value_enum)]
        model: Option<ResponseModel>,
        /// Also draw the map and the flight into this SVG file (north up); no picture if left out.
        #[arg(long)]
        svg: Option<PathBuf>,
    },
    /// One planning cycle for a /v1/plan request (or a scenario: its start is the state).
    Plan {
        /// A /v1/plan request file, a scenario file, a built-in scenario name, or `-` for stdin.
        file: String,
    },
    /// Fly the three modes on one scenario and print a table.
    Compare {
        /// Scenario file, bare /v1/simulate request, built-in scenario name, or `-` for stdin.
        file: String,
        /// The objective; the scenario's own setting if left out.
        #[arg(long, value_enum)]
        objective: Option<ObjectiveKind>,
        /// The response model (`vehicle.model`); the file's own if left out.
        #[arg(long, value_enum)]
        model: Option<ResponseModel>,
        /// Also draw the three flights on the map into this SVG file (north up); no picture if left out.
        #[arg(long)]
        svg: Option<PathBuf>,
    },
    /// Fly every mode on generated maps of each family and print the suite's tables (markdown).
    Suite {
        /// Seed of the map generator: the same seed gives the same maps.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Maps generated per family.
        #[arg(long, default_value_t = 20)]
        maps: usize,
        /// Only these families, comma-separated (default: forest, city, corridor, wall, dead_end, posts,
        /// s_passage; `encounters`, with moving obstacles, and `barn`, its map revealed by a lidar, run
        /// only when named).
        #[arg(long)]
        family: Option<String>,
        /// Only this mode (default: all three; the hybrid's dominance needs all three).
        #[arg(long, value_enum)]
        mode: Option<Mode>,
        /// The objective of every flight (default: navigation).
        #[arg(long, value_enum)]
        objective: Option<ObjectiveKind>,
        /// Flights flown at a time (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
        /// Planner settings for every flight, as the request's `planner` object (JSON; default `{}`,
        /// every setting at its default), e.g. '{"weights": {"distance": 0.3}}'; `--mode` and
        /// `--objective` apply on top.
        #[arg(long)]
        planner: Option<String>,
        /// Fly every family with this vehicle instead of its own, as the request's `vehicle` object
        /// (JSON), e.g. '{"vx_max": 12, "radius": 0.8}'; maps are kept only where its footprint
        /// has a clear path.
        #[arg(long)]
        vehicle: Option<String>,
        /// The response model every vehicle flies (`vehicle.model`; default: the vehicle's own,
        /// lags unless `--vehicle` says otherwise).
        #[arg(long, value_enum)]
        model: Option<ResponseModel>,
        /// Also write each generated map as a scenario file into this folder (made if missing).
        #[arg(long)]
        dump: Option<PathBuf>,
        /// Write every flight (family, map, mode, outcome, time, smallest clearance, t_lb) to this
        /// file as CSV, to compare runs map by map.
        #[arg(long)]
        flights: Option<PathBuf>,
    },
    /// Step responses of the two response models (lateral speed at hover, turn rate and side slip at
    /// 25 m/s): prints a table and writes the plots as SVG into `--out`.
    Responses {
        /// Folder the three SVG plots are written into (overwriting files of the same name).
        #[arg(long, default_value = "docs")]
        out: PathBuf,
    },
    /// Fly a PX4 or ArduPilot vehicle over MAVLink as its companion computer: the mission's
    /// waypoints as a route, inside its fence, clear of OBSTACLE_DISTANCE, while it is in offboard
    /// (PX4) or guided (ArduPilot) mode (docs/mavlink.md).
    Mavlink {
        /// The link: udpin:HOST:PORT (listen), udpout:HOST:PORT, tcp:HOST:PORT, tcpin:HOST:PORT or
        /// serial:DEVICE:BAUD, e.g. udpin:0.0.0.0:14540 beside PX4's SITL.
        #[arg(long)]
        connect: String,
        /// Oldest vehicle state (s) a setpoint may be planned from: past it the bridge stops.
        #[arg(long, default_value_t = 1.0)]
        timeout: f64,
        /// The vehicle, as a request's `vehicle` object (JSON); default: the default vehicle.
        #[arg(long)]
        vehicle: Option<String>,
        /// Planner settings, as a request's `planner` object (JSON). A setpoint goes out every
        /// `planner.dt` (0.2 s by default: 5 Hz, above PX4's 2 Hz offboard minimum).
        #[arg(long)]
        planner: Option<String>,
        /// Our MAVLink system id (the vehicle's, as an onboard computer's is) and component id
        /// (191, MAV_COMP_ID_ONBOARD_COMPUTER).
        #[arg(long, default_value_t = 1)]
        system: u8,
        #[arg(long, default_value_t = 191)]
        component: u8,
        /// Out of offboard mode, stream zero-velocity setpoints: PX4 lets offboard be entered only
        /// once setpoints arrive (ArduPilot's guided needs none). Off by default.
        #[arg(long)]
        prime: bool,
        /// Stop after this many seconds; run until interrupted if left out.
        #[arg(long)]
        duration: Option<f64>,
    },
    /// List the built-in scenarios.
    Scenarios,
    /// Run the planning service: HTTP (and the web page) and zenoh.
    Serve(Box<ServeArgs>),
}

#[derive(clap::Args)]
struct ServeArgs {
    /// HTTP listen address (loopback by default; port 0 picks a free one).
    #[arg(long, default_value = "127.0.0.1:8080")]
    http: std::net::SocketAddr,
    /// Require `Authorization: Bearer TOKEN` on /v1/* (default: no token, the API is open).
    #[arg(long, env = "HDWA_TOKEN", hide_env_values = true)]
    token: Option<String>,
    /// Require the token on /metrics too (default: /metrics is open); needs --token.
    #[arg(long, requires = "token")]
    metrics_need_token: bool,
    /// Allow cross-origin requests from this origin (`*` for any); off by default.
    #[arg(long)]
    cors: Option<String>,
    /// Planning threads (default: one per core).
    #[arg(long)]
    workers: Option<usize>,
    /// Planning jobs per lane that may wait for a thread before requests get 503 (default: 4 per worker).
    #[arg(long)]
    queue: Option<usize>,
    /// Largest request body, bytes (413 past it).
    #[arg(long, default_value_t = 8 << 20)]
    max_body: usize,
    /// Most HTTP connections open at once; more wait in the listen backlog.
    #[arg(long, default_value_t = 256)]
    max_connections: usize,
    /// Seconds a client has to send a request head, and its body once admitted (408 past it);
    /// an idle keep-alive connection is closed after the same time.
    #[arg(long, default_value_t = 10.0)]
    read_timeout: f64,
    /// Per-request deadline, seconds (504 past it; a simulation is stopped).
    #[arg(long, default_value_t = 60.0)]
    deadline: f64,
    /// Most obstacles per request (413 past it).
    #[arg(long, default_value_t = Limits::default().max_obstacles)]
    max_obstacles: usize,
    /// Most moving obstacles (with a `velocity`) per request, 413 past it: each is queried exactly
    /// at every rollout step of every candidate.
    #[arg(long, default_value_t = Limits::default().max_moving_obstacles)]
    max_moving_obstacles: usize,
    /// Most candidate commands one planning cycle may evaluate (413 past it).
    #[arg(long, default_value_t = Limits::default().max_candidates)]
    max_candidates: usize,
    /// Most steps of one rollout, `planner.horizon / planner.dt` (413 past it).
    #[arg(long, default_value_t = Limits::default().max_rollout_steps)]
    max_rollout_steps: usize,
    /// Largest simulated time per /v1/simulate, seconds (413 past it).
    #[arg(long, default_value_t = Limits::default().max_sim_time)]
    max_sim_time: f64,
    /// Largest clearance-field build one map may need, in edge-weighted distance evaluations (413 past it).
    #[arg(long, default_value_t = Limits::default().field_work)]
    max_field_work: f64,
    /// Memory for cached maps (clearance fields), MiB.
    #[arg(long, default_value_t = Limits::default().cache_bytes >> 20)]
    cache_mib: usize,
    #[command(flatten)]
    zenoh: ZenohArgs,
}

#[derive(clap::Args)]
struct ZenohArgs {
    /// zenoh's own JSON5 configuration file (default: a peer on loopback, tcp/127.0.0.1 on a free port, no multicast scouting).
    #[arg(long)]
    zenoh_config: Option<PathBuf>,
    /// zenoh endpoint to listen on (e.g. tcp/127.0.0.1:7447); repeatable; replaces the file's (default: the file's, else
    /// tcp/127.0.0.1 on a free port).
    #[arg(long)]
    zenoh_listen: Vec<String>,
    /// zenoh endpoint to connect to (e.g. a zenohd router); repeatable; replaces the file's (default: the file's, else
    /// none).
    #[arg(long)]
    zenoh_connect: Vec<String>,
    /// Key-expression prefix of the queryables and streams.
    #[arg(long, default_value = "hdwa")]
    zenoh_prefix: String,
    /// This instance's id in `<prefix>/instance/<id>` (default: the session's zenoh id); unique per fleet.
    #[arg(long)]
    zenoh_instance: Option<String>,
    /// Most vehicles whose stream context one instance keeps.
    #[arg(long, default_value_t = 1024)]
    zenoh_max_vehicles: usize,
    /// Seconds after which a silent vehicle's context is forgotten.
    #[arg(long, default_value_t = 60.0)]
    zenoh_vehicle_ttl: f64,
    /// Seconds a state's `stamp` may be old (or ahead, for clock skew) and still be planned.
    #[arg(long, default_value_t = 1.0)]
    zenoh_max_age: f64,
    /// MiB of worlds the stream's context store holds over all vehicles.
    #[arg(long, default_value_t = 256)]
    zenoh_context_mib: usize,
    /// Do not start the zenoh transport (HTTP only).
    #[arg(long)]
    no_zenoh: bool,
}

/// Write `bytes` to `path`, naming the path in the error.
fn write_file(path: &std::path::Path, bytes: impl AsRef<[u8]>) -> Result<(), ApiError> {
    std::fs::write(path, bytes).map_err(|e| ApiError::new(Code::Io, format!("cannot write {}: {e}", path.display())))
}

fn read_input(file: &str) -> Result<Vec<u8>, ApiError> {
    let mut bytes = Vec::new();
    let result = if file == "-" {
        std::io::stdin().read_to_end(&mut bytes).map(|_| ())
    } else if let Some(s) = hybrid_dwa::scenarios::by_name(file).filter(|_| !std::path::Path::new(file).exists()) {
        bytes = serde_json::to_vec(&s).expect("scenario serialises");
        Ok(())
    } else {
        std::fs::read(file).map(|b| bytes = b)
    };
    result.map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => ApiError::new(Code::Io, not_found(file)),
        _ => ApiError::new(Code::Io, format!("cannot read {file}: {e}")),
    })?;
    Ok(bytes)
}

/// What to say of an argument that is neither a file nor a built-in scenario: the built-in names,
/// and the closest of them if it is near enough to be a typo.
fn not_found(file: &str) -> String {
    let names: Vec<String> = hybrid_dwa::scenarios::builtin().into_iter().map(|s| s.name).collect();
    // A path to a misspelt copy of a built-in (web/scenarios/narow-passage.json) is near it too.
    let stem = std::path::Path::new(file).file_stem().and_then(|s| s.to_str()).unwrap_or(file);
    let near = |name: &String| edit_distance(file, name).min(edit_distance(stem, name));
    let closest = names.iter().min_by_key(|n| near(n)).filter(|n| near(n) <= (n.len() / 3).max(2));
    let hint = closest.map_or(String::new(), |n| format!(" (did you mean `{n}`?)"));
    format!("`{file}` is neither a file nor a built-in scenario{hint}; the built-in scenarios are {}", names.join(", "))
}

/// Levenshtein distance (insertions, deletions and substitutions of characters).
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = (above + 1).min(row[j] + 1).min(diagonal + usize::from(ca != cb));
            diagonal = above;
        }
    }
    row[b.len()]
}

/// The plan's status in words, for the summary line.
fn status_words(status: PlanStatus) -> &'static str {
    match status {
        PlanStatus::Ok => "ok",
        PlanStatus::NoAdmissibleCommand => {
            "no admissible command (an unsafe state): flying the candidate that keeps clear longest"
        }
        PlanStatus::Evading => {
            "evading: no way to rest keeps clear of the moving obstacles' paths, so the command flees them"
        }
    }
}

/// A scenario file or a bare simulate request.
fn simulate_request(file: &str) -> Result<SimulateRequest, ApiError> {
    let bytes = read_input(file)?;
    let value: serde_json::Value = parse(&bytes)?;
    if value.get("request").is_some() { Ok(parse::<Scenario>(&bytes)?.request) } else { parse(&bytes) }
}

fn summary(label: &str, r: &SimulateReply) -> String {
    format!(
        "{label}: {} in {:.1} s, path {:.1} m, min clearance {:.2} m, top speed {:.1} m/s, max |vy| {:.2} m/s, plan median {} us p99 {} us",
        r.outcome.name(),
        r.time,
        r.path_length,
        r.min_clearance,
        r.stats.max_speed,
        r.stats.max_lateral_speed,
        r.stats.plan_time_us.median,
        r.stats.plan_time_us.p99
    )
}

fn serve(args: ServeArgs) -> Result<(), ApiError> {
    use hybrid_dwa::server::{self, Config, Service};
    let limits = Limits {
        max_obstacles: args.max_obstacles,
        max_moving_obstacles: args.max_moving_obstacles,
        max_candidates: args.max_candidates,
        max_rollout_steps: args.max_rollout_steps,
        max_sim_time: args.max_sim_time,
        cache_bytes: args.cache_mib << 20,
        field_work: args.max_field_work,
        ..Limits::default()
    };
    let mut config = Config {
        max_body_bytes: args.max_body,
        token: args.token,
        metrics_need_token: args.metrics_need_token,
        cors_origin: args.cors,
        ..Config::default()
    };
    // Past a day a deadline no longer protects anything (and Duration overflows near 1.8e19 s).
    if !(args.deadline > 0.0 && args.deadline <= 86_400.0) {
        return Err(ApiError::invalid("--deadline", "must be a positive number of seconds, at most 86400 (one day)"));
    }
    config.deadline = std::time::Duration::from_secs_f64(args.deadline);
    if !(args.read_timeout > 0.0 && args.read_timeout <= 3600.0) {
        return Err(ApiError::invalid("--read-timeout", "must be a positive number of seconds, at most 3600"));
    }
    config.read_timeout = std::time::Duration::from_secs_f64(args.read_timeout);
    if args.max_connections == 0 {
        return Err(ApiError::invalid("--max-connections", "must be at least 1"));
    }
    config.max_connections = args.max_connections;
    if let Some(w) = args.workers {
        config.workers = w.max(1);
        config.queue = 4 * config.workers;
    }
    if let Some(q) = args.queue {
        config.queue = q;
    }
    if let Some(origin) = &config.cors_origin
        && origin != "*"
        && axum::http::HeaderValue::from_str(origin).is_err()
    {
        return Err(ApiError::invalid("--cors", "must be an origin like http://127.0.0.1:3000 or *"));
    }
    let svc = Service::new(Engine::new(limits), config);
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| ApiError::new(Code::Io, e.to_string()))?;
    rt.block_on(async move {
        let _zenoh = start_zenoh(&svc, &args.zenoh).await?;
        server::http::serve(svc, args.http, server::http::shutdown_signal())
            .await
            .map_err(|e| ApiError::new(Code::Io, format!("cannot serve on {}: {e}", args.http)))
    })
}

/// The zenoh transport beside HTTP (api/zenoh.md); `None` with `--no-zenoh`. The returned handle
/// keeps the session, its queryables, streams and liveliness token alive: hold it while serving.
async fn start_zenoh(
    svc: &std::sync::Arc<hybrid_dwa::server::Service>,
    args: &ZenohArgs,
) -> Result<Option<hybrid_dwa::server::zenoh::Transport>, ApiError> {
    use hybrid_dwa::server::zenoh;
    if args.no_zenoh {
        return Ok(None);
    }
    if !(args.zenoh_vehicle_ttl > 0.0 && args.zenoh_vehicle_ttl <= 86_400.0) {
        return Err(ApiError::invalid(
            "--zenoh-vehicle-ttl",
            "must be a positive number of seconds, at most 86400 (one day)",
        ));
    }
    if !(args.zenoh_max_age > 0.0 && args.zenoh_max_age <= 3600.0) {
        return Err(ApiError::invalid("--zenoh-max-age", "must be a positive number of seconds, at most 3600"));
    }
    let config = zenoh::config(args.zenoh_config.as_deref(), &args.zenoh_listen, &args.zenoh_connect)?;
    let settings = zenoh::Settings {
        prefix: args.zenoh_prefix.clone(),
        instance: args.zenoh_instance.clone(),
        max_vehicles: args.zenoh_max_vehicles.max(1),
        vehicle_ttl: std::time::Duration::from_secs_f64(args.zenoh_vehicle_ttl),
        max_age: std::time::Duration::from_secs_f64(args.zenoh_max_age),
        context_bytes: args.zenoh_context_mib.saturating_mul(1 << 20),
        ..zenoh::Settings::default()
    };
    let transport = zenoh::start(svc.clone(), config, settings).await?;
    eprintln!("zenoh: instance {} on prefix {}", transport.instance(), args.zenoh_prefix);
    Ok(Some(transport))
}

fn run(cli: Cli) -> Result<(), ApiError> {
    let engine = Engine::default();
    match cli.command {
        Cmd::Serve(args) => return serve(*args),
        Cmd::Mavlink { connect, timeout, vehicle, planner, system, component, prime, duration } => {
            let json = |field: &str, text: Option<String>| -> Result<serde_json::Value, ApiError> {
                match text {
                    Some(t) => {
                        serde_json::from_str(&t).map_err(|e| ApiError::invalid(field, format!("is not JSON: {e}")))
                    }
                    None => Ok(serde_json::json!({})),
                }
            };
            #[derive(serde::Deserialize)]
            struct Settings {
                #[serde(default)]
                vehicle: hybrid_dwa::vehicle::Vehicle,
                #[serde(default)]
                planner: hybrid_dwa::planner::PlannerParams,
            }
            let body =
                serde_json::json!({"vehicle": json("--vehicle", vehicle)?, "planner": json("--planner", planner)?});
            let s: Settings = parse(body.to_string().as_bytes())?;
            hybrid_dwa::api::validate::vehicle(&s.vehicle)?;
            hybrid_dwa::api::validate::planner(&s.planner, &s.vehicle, &engine.limits)?;
            if !(timeout > 0.0 && timeout <= 60.0) {
                return Err(ApiError::invalid("--timeout", "is a number of seconds above 0 and at most 60"));
            }
            let opts = hybrid_dwa::mavlink::Options {
                connect,
                timeout,
                vehicle: s.vehicle,
                planner: s.planner,
                system,
                component,
                prime,
                duration,
            };
            return hybrid_dwa::mavlink::run(opts, &engine).map_err(|e| ApiError::new(Code::Io, e));
        }
        Cmd::Simulate { file, mode, model, svg } => {
            let mut req = simulate_request(&file)?;
            if let Some(m) = model {
                req.vehicle.model = m;
            }
            if let Some(m) = mode {
                req.planner.mode = m;
            }
            let reply = engine.simulate(&req, None)?;
            println!("{}", serde_json::to_string(&reply).expect("reply serialises"));
            eprintln!("{}", summary(req.planner.mode.name(), &reply));
            if let Some(path) = svg {
                let map = engine.map(&req.world, 10.0, 0.25)?;
                let picture = hybrid_dwa::svg::draw(&map.world, &req, &[(req.planner.mode, &reply)]);
                write_file(&path, picture)?;
            }
        }
        Cmd::Plan { file } => {
            let bytes = read_input(&file)?;
            let value: serde_json::Value = parse(&bytes)?;
            let req: PlanRequest =
                if value.get("state").is_some() { parse(&bytes)? } else { simulate_request(&file)?.plan_at_start() };
            let reply = engine.plan(&req)?;
            println!("{}", serde_json::to_string(&reply).expect("reply serialises"));
            // Without the evaluation map the braking check stops at the first candidate that passes,
            // so the count is of the candidates clear over the horizon (api/openapi.yaml).
            let counted = if req.evaluation { "admissible" } else { "clear over the horizon" };
            let [vx, vy, omega] = <[f64; 3]>::from(reply.command);
            eprintln!(
                "{}; command vx {vx:.2} m/s, vy {vy:.2} m/s, omega {omega:.3} rad/s; {} candidates, {} {counted}",
                status_words(reply.status),
                reply.candidates.evaluated,
                reply.candidates.admissible
            );
        }
        Cmd::Compare { file, objective, model, svg } => {
            let mut base = simulate_request(&file)?;
            if let Some(m) = model {
                base.vehicle.model = m;
            }
            if let Some(o) = objective {
                base.planner.objective = o;
            }
            let mut flights = Vec::new();
            println!(
                "| mode | outcome | time (s) | path (m) | min clearance (m) | top speed (m/s) | max abs vy (m/s) | plan median (us) |"
            );
            println!("|---|---|---|---|---|---|---|---|");
            for mode in Mode::ALL {
                let mut req = base.clone();
                req.planner.mode = mode;
                let r = engine.simulate(&req, None)?;
                println!(
                    "| {} | {} | {:.1} | {:.1} | {:.2} | {:.1} | {:.2} | {} |",
                    mode.name(),
                    r.outcome.name(),
                    r.time,
                    r.path_length,
                    r.min_clearance,
                    r.stats.max_speed,
                    r.stats.max_lateral_speed,
                    r.stats.plan_time_us.median
                );
                flights.push((mode, r));
            }
            if let Some(path) = svg {
                let map = engine.map(&base.world, 10.0, 0.25)?;
                let refs: Vec<(Mode, &SimulateReply)> = flights.iter().map(|(m, r)| (*m, r)).collect();
                let picture = hybrid_dwa::svg::draw(&map.world, &base, &refs);
                write_file(&path, picture)?;
            }
        }
        Cmd::Suite { seed, maps, family, mode, objective, threads, planner, vehicle, model, dump, flights } => {
            let families: Vec<Family> = match family {
                Some(names) => names
                    .split(',')
                    .map(|name| {
                        Family::by_name(name.trim()).ok_or_else(|| {
                            let names: Vec<&str> =
                                Family::ALL.iter().chain(&Family::MOVING).map(|f| f.name()).collect();
                            ApiError::invalid(
                                "--family",
                                format!(
                                    "unknown family `{name}`: use one or more of {}, separated by commas",
                                    names.join(", ")
                                ),
                            )
                        })
                    })
                    .collect::<Result<_, _>>()?,
                None => Family::ALL.to_vec(),
            };
            let modes: Vec<Mode> = mode.map_or(Mode::ALL.to_vec(), |m| vec![m]);
            let vehicle: Option<hybrid_dwa::vehicle::Vehicle> = match vehicle {
                Some(json) => {
                    let v = serde_json::from_str(&json).map_err(|e| ApiError::invalid("--vehicle", e.to_string()))?;
                    hybrid_dwa::api::validate::vehicle(&v)?;
                    Some(v)
                }
                None => None,
            };
            let generate = |f: Family, i: usize| {
                suite::generate_for(f, seed, i, vehicle.as_ref().unwrap_or(&f.vehicle()))
                    .map_err(|e| ApiError::invalid("--vehicle", e))
            };
            if let Some(dir) = &dump {
                std::fs::create_dir_all(dir)
                    .map_err(|e| ApiError::new(Code::Io, format!("cannot create {}: {e}", dir.display())))?;
                for &f in &families {
                    for i in 0..maps {
                        let s = generate(f, i)?;
                        write_file(
                            &dir.join(format!("{}.json", s.name)),
                            serde_json::to_string_pretty(&s).expect("scenario serialises"),
                        )?;
                    }
                }
            }
            let mut planner: hybrid_dwa::planner::PlannerParams = match planner {
                Some(json) => serde_json::from_str(&json).map_err(|e| ApiError::invalid("--planner", e.to_string()))?,
                None => hybrid_dwa::planner::PlannerParams::default(),
            };
            if let Some(o) = objective {
                planner.objective = o;
            }
            let threads = threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            // A line of progress, rewritten in place, when someone watches stderr (never in a pipe).
            let watched = std::io::IsTerminal::is_terminal(&std::io::stderr());
            let progress = |done: usize, total: usize, r: &suite::Record| {
                if watched {
                    let width = total.to_string().len();
                    eprint!(
                        "\r[{done:>width$}/{total}] {} map {} {}: {}\x1b[K",
                        r.family.name(),
                        r.index,
                        r.mode.name(),
                        r.outcome.name()
                    );
                }
            };
            let records = suite::run_observed(
                &engine,
                seed,
                maps,
                &families,
                &modes,
                &planner,
                vehicle.as_ref(),
                model,
                threads,
                &progress,
            );
            if watched {
                eprint!("\r\x1b[K");
            }
            let records = records.map_err(|e| ApiError::invalid("--vehicle", e))?;
            if let Some(path) = &flights {
                write_file(path, suite::flights_csv(&records))?;
            }
            print!("{}", suite::report(&records, &families, &modes));
        }
        Cmd::Responses { out } => {
            use hybrid_dwa::responses;
            println!("| plot | curve | within 10 % of the command after (s) | largest value | last value |");
            println!("|---|---|---|---|---|");
            for plot in responses::plots() {
                let target = if plot.unit == "m/s" { 3.0 } else { 0.1f64.to_degrees() };
                for s in &plot.series {
                    let (rise, peak) = responses::rise_and_peak(s, target);
                    let last = s.points.last().map_or(0.0, |p| p.1);
                    let rise = rise.map_or("-".to_string(), |t| format!("{t:.1}"));
                    println!("| {} | {} | {rise} | {peak:.3} {} | {last:.3} |", plot.file, s.name, plot.unit);
                }
                let path = out.join(plot.file);
                write_file(&path, responses::svg(&plot))?;
            }
        }
        Cmd::Scenarios => {
            for s in hybrid_dwa::scenarios::builtin() {
                println!("{:<20} {}", s.name, s.description);
            }
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info,zenoh=warn".into()),
        )
        .init();
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{}", e.to_json());
            eprintln!("hdwa: {e}");
            ExitCode::from(2)
        }
    }
}
