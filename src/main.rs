//! `hdwa`: the command line over the hybrid-dwa library (contract.md).

use std::io::Read;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use hybrid_dwa::api::{ApiError, Engine, PlanRequest, Scenario, SimulateReply, SimulateRequest, parse};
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
        file: String,
        #[arg(long, value_parser = parse_mode)]
        mode: Option<Mode>,
        /// Also draw the map and the flight as SVG (north up).
        #[arg(long)]
        svg: Option<PathBuf>,
    },
    /// One planning cycle for a /v1/plan request (or a scenario: its start is the state).
    Plan { file: String },
    /// Fly the three modes on one scenario and print a table.
    Compare { file: String },
    /// List the built-in scenarios.
    Scenarios,
}

fn parse_mode(s: &str) -> Result<Mode, String> {
    Mode::ALL.into_iter().find(|m| m.name() == s).ok_or_else(|| format!("unknown mode `{s}`: use holonomic, nonholonomic or hybrid"))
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
    result.map_err(|e| ApiError::new("io", format!("cannot read {file}: {e}")))?;
    Ok(bytes)
}

/// A scenario file or a bare simulate request.
fn simulate_request(file: &str) -> Result<SimulateRequest, ApiError> {
    let bytes = read_input(file)?;
    let value: serde_json::Value = parse(&bytes)?;
    if value.get("request").is_some() {
        Ok(parse::<Scenario>(&bytes)?.request)
    } else {
        parse(&bytes)
    }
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

fn run(cli: Cli) -> Result<(), ApiError> {
    let engine = Engine::default();
    match cli.command {
        Cmd::Simulate { file, mode, svg } => {
            let mut req = simulate_request(&file)?;
            if let Some(m) = mode {
                req.planner.mode = m;
            }
            let reply = engine.simulate(&req, None)?;
            println!("{}", serde_json::to_string(&reply).expect("reply serialises"));
            eprintln!("{}", summary(req.planner.mode.name(), &reply));
            if let Some(path) = svg {
                let map = engine.map(&req.world, 10.0)?;
                let picture = hybrid_dwa::svg::draw(&map.world, &req, &[(req.planner.mode, &reply)]);
                std::fs::write(&path, picture).map_err(|e| ApiError::new("io", format!("cannot write {}: {e}", path.display())))?;
            }
        }
        Cmd::Plan { file } => {
            let bytes = read_input(&file)?;
            let value: serde_json::Value = parse(&bytes)?;
            let req: PlanRequest = if value.get("state").is_some() { parse(&bytes)? } else { simulate_request(&file)?.plan_at_start() };
            let reply = engine.plan(&req)?;
            println!("{}", serde_json::to_string(&reply).expect("reply serialises"));
            eprintln!("command {:?} ({:?}), {} candidates, {} admissible", <[f64; 3]>::from(reply.command), reply.status, reply.candidates.evaluated, reply.candidates.admissible);
        }
        Cmd::Compare { file } => {
            let base = simulate_request(&file)?;
            println!("| mode | outcome | time (s) | path (m) | min clearance (m) | top speed (m/s) | max abs vy (m/s) | plan median (us) |");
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
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{}", e.to_json());
            eprintln!("hdwa: {e}");
            ExitCode::from(2)
        }
    }
}
