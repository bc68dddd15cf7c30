//! The command line as a user runs it: `hdwa suite --flights` writes one CSV line per flight that
//! agrees with the table it prints, and an output path it cannot write is named in the error.

use std::process::Command;

#[test]
fn the_suite_writes_every_flight_as_csv_matching_its_table() {
    let dir = std::env::temp_dir().join(format!("hdwa-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("flights.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_hdwa"))
        .args(["suite", "--seed", "3", "--maps", "2", "--family", "posts,wall", "--threads", "2", "--flights"])
        .arg(&csv)
        .output()
        .expect("hdwa runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let table = String::from_utf8(out.stdout).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("family,map,mode,outcome,time,min_clearance,t_lb"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // Two families x two maps x three modes.
    assert_eq!(rows.len(), 12, "{text}");
    for r in &rows {
        assert_eq!(r.len(), 7, "{r:?}");
        assert!(["posts", "wall"].contains(&r[0]) && ["0", "1"].contains(&r[1]), "{r:?}");
        assert!(["reached", "collided", "struck", "stalled", "timeout"].contains(&r[3]), "{r:?}");
        let (time, t_lb): (f64, f64) = (r[4].parse().unwrap(), r[6].parse().unwrap());
        assert!(time > 0.0 && t_lb > 0.0 && time >= t_lb, "{r:?}");
        assert!(r[5].parse::<f64>().unwrap().is_finite(), "{r:?}");
    }
    // Each mode's arrivals on a family are what the table's success column says.
    for family in ["posts", "wall"] {
        for mode in ["holonomic", "nonholonomic", "hybrid"] {
            let reached = rows.iter().filter(|r| r[0] == family && r[2] == mode && r[3] == "reached").count();
            let row = format!("| {family} | {mode} | {reached}/2 |");
            assert!(table.contains(&row), "no `{row}` in\n{table}");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_dump_folder_that_cannot_be_written_is_named_in_the_error() {
    // A folder under a plain file cannot be made: the error says which path, and nothing is flown.
    let file = std::env::temp_dir().join(format!("hdwa-cli-file-{}", std::process::id()));
    std::fs::write(&file, "not a folder").unwrap();
    let dump = file.join("maps");
    let out = Command::new(env!("CARGO_BIN_EXE_hdwa"))
        .args(["suite", "--seed", "3", "--maps", "1", "--family", "wall", "--dump"])
        .arg(&dump)
        .output()
        .expect("hdwa runs");
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains(&dump.display().to_string()), "{stderr}");
    assert!(out.stdout.is_empty(), "{}", String::from_utf8_lossy(&out.stdout));
    std::fs::remove_file(&file).ok();
}

/// `hdwa` run in an empty folder (so that no file there shadows a scenario name): status, stderr.
fn hdwa_in_empty_folder(args: &[&str], tag: &str) -> (std::process::ExitStatus, String) {
    let dir = std::env::temp_dir().join(format!("hdwa-cli-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_hdwa")).args(args).current_dir(&dir).output().expect("hdwa runs");
    std::fs::remove_dir_all(&dir).ok();
    (out.status, String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn a_misspelt_scenario_name_gets_the_closest_built_in_and_the_list() {
    let names: Vec<String> = hybrid_dwa::scenarios::builtin().into_iter().map(|s| s.name).collect();
    for (args, closest) in [
        (&["plan", "narrow-pasage"][..], Some("narrow-passage")),
        (&["simulate", "headon"][..], Some("head-on")),
        (&["compare", "web/scenarios/alligned.json"][..], Some("aligned")),
        (&["plan", "maps/forest-7.json"][..], None),
    ] {
        let (status, stderr) = hdwa_in_empty_folder(args, "typo");
        assert_eq!(status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains(&format!("`{}` is neither a file nor a built-in scenario", args[1])),
            "{args:?}: {stderr}"
        );
        for name in &names {
            assert!(stderr.contains(name.as_str()), "{args:?}: `{name}` not listed in {stderr}");
        }
        match closest {
            Some(c) => assert!(stderr.contains(&format!("did you mean `{c}`?")), "{args:?}: {stderr}"),
            None => assert!(!stderr.contains("did you mean"), "{args:?}: nothing is close, yet {stderr}"),
        }
    }
    // A name spelt right still plans.
    let (status, stderr) = hdwa_in_empty_folder(&["plan", "narrow-passage"], "right");
    assert!(status.success(), "{stderr}");
}

#[test]
fn the_plan_summary_says_its_status_in_words() {
    let (status, stderr) = hdwa_in_empty_folder(&["plan", "aligned"], "ok");
    assert!(status.success(), "{stderr}");
    let line = stderr.lines().last().unwrap_or("");
    assert!(line.starts_with("ok; command vx "), "{stderr}");
    // A heavy vehicle 8 m short of a wall it needs 13 m to stop for (tests/integration/http.rs): nothing admissible.
    let unsafe_state = serde_json::json!({
        "vehicle": {"vx_max": 25, "vy_max": 3, "ax_max": 1.5, "ay_max": 1.0, "omega_max": 0.3, "omega_dot_max": 0.4,
                    "transition_speed": 12, "radius": 3.0},
        "world": {"obstacles": [{"type": "rectangle", "center": [12, 3], "size": [2, 10]}]},
        "state": {"position": [0, 0], "heading": 0, "velocity": [5, 0, 0]},
        "goal": {"position": [100, 0], "radius": 5}
    });
    let file = std::env::temp_dir().join(format!("hdwa-cli-unsafe-{}.json", std::process::id()));
    std::fs::write(&file, unsafe_state.to_string()).unwrap();
    let (status, stderr) = hdwa_in_empty_folder(&["plan", file.to_str().unwrap()], "unsafe");
    std::fs::remove_file(&file).ok();
    assert!(status.success(), "{stderr}");
    let line = stderr.lines().last().unwrap_or("");
    assert!(line.starts_with("no admissible command"), "{stderr}");
    assert!(!stderr.contains("(Ok)") && !stderr.contains("NoAdmissibleCommand"), "Debug output in {stderr}");
}
