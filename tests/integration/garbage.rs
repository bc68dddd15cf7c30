//! A ground station will send garbage sometimes. Random mutations of valid requests (a value
//! replaced by another of any type or magnitude, a key removed, an obstacle added) must get a reply
//! or a 4xx error naming a field, never a panic, a 5xx or a hang.

use hybrid_dwa::api::{Engine, PlanRequest, SimulateRequest, parse};
use proptest::prelude::*;
use serde_json::{Value, json};

/// Every path to a leaf or a container in `v`.
fn paths(v: &Value, here: Vec<String>, out: &mut Vec<Vec<String>>) {
    out.push(here.clone());
    match v {
        Value::Object(m) => m.iter().for_each(|(k, c)| {
            let mut p = here.clone();
            p.push(k.clone());
            paths(c, p, out)
        }),
        Value::Array(a) => a.iter().enumerate().for_each(|(i, c)| {
            let mut p = here.clone();
            p.push(i.to_string());
            paths(c, p, out)
        }),
        _ => {}
    }
}

fn at<'a>(v: &'a mut Value, path: &[String]) -> Option<&'a mut Value> {
    path.iter().try_fold(v, |v, k| match v {
        Value::Object(m) => m.get_mut(k),
        Value::Array(a) => k.parse::<usize>().ok().and_then(|i| a.get_mut(i)),
        _ => None,
    })
}

fn garbage() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(json!(null)),
        Just(json!(true)),
        Just(json!("x")),
        Just(json!([])),
        Just(json!({})),
        Just(json!([1, 2, 3, 4])),
        prop::sample::select(vec![
            0.0,
            -0.0,
            -1.0,
            1e-300,
            1e-9,
            0.5,
            7.0,
            1e9,
            1e300,
            -1e300,
            f64::MAX,
            f64::MIN_POSITIVE
        ])
        .prop_map(|x| json!(x)),
        any::<i64>().prop_map(|x| json!(x)),
        (-500.0f64..500.0).prop_map(|x| json!(x)),
        Just(json!({"type": "polygon", "vertices": [[0, 0], [1, 1], [0, 1], [1, 0]]})),
        Just(json!({"type": "circle", "center": [0, 0], "radius": 1e6})),
    ]
}

/// A mutation: replace the value at a path (chosen by index), or remove it.
fn mutate(mut v: Value, picks: &[(prop::sample::Index, Value, bool)]) -> Value {
    for (index, value, remove) in picks {
        let mut all = Vec::new();
        paths(&v, Vec::new(), &mut all);
        let path = index.get(&all).clone();
        if path.is_empty() {
            continue;
        }
        let (last, parent) = path.split_last().unwrap();
        if *remove {
            match at(&mut v, parent) {
                Some(Value::Object(m)) => {
                    m.remove(last);
                }
                Some(Value::Array(a)) => {
                    if let Ok(i) = last.parse::<usize>()
                        && i < a.len()
                    {
                        a.remove(i);
                    }
                }
                _ => {}
            }
        } else if let Some(slot) = at(&mut v, &path) {
            *slot = value.clone();
        }
    }
    v
}

fn base_plan() -> Value {
    let mut v =
        serde_json::to_value(hybrid_dwa::scenarios::by_name("aligned").unwrap().request.plan_at_start()).unwrap();
    v["world"]["obstacles"]
        .as_array_mut()
        .unwrap()
        .push(json!({"type": "rectangle", "center": [60, 30], "size": [8, 4], "rotation": 0.4}));
    v["world"]["obstacles"]
        .as_array_mut()
        .unwrap()
        .push(json!({"type": "polygon", "vertices": [[200, -40], [220, -40], [220, -20], [210, -30], [200, -20]]}));
    v
}

fn check_status(what: &str, r: Result<(), hybrid_dwa::api::ApiError>) -> Result<(), TestCaseError> {
    if let Err(e) = r {
        prop_assert!((400..500).contains(&e.status()), "{what}: {} is not a 4xx", e.to_json());
        prop_assert!(!e.message.is_empty());
    }
    Ok(())
}

/// `default` cases in CI; `HDWA_PROPTEST_CASES=N` runs N (a long hunt on a spare machine). A
/// failure it finds is saved by proptest as a regression seed file beside the tests (commit it) and
/// replayed first on every later run.
fn cases(default: u32) -> u32 {
    std::env::var("HDWA_PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(200), ..ProptestConfig::default() })]

    #[test]
    fn mutated_plan_requests_never_crash(picks in prop::collection::vec((any::<prop::sample::Index>(), garbage(), any::<bool>()), 1..4)) {
        let body = serde_json::to_vec(&mutate(base_plan(), &picks)).unwrap();
        let engine = Engine::default();
        let r = std::panic::catch_unwind(|| parse::<PlanRequest>(&body).and_then(|req| engine.plan(&req).map(|_| ())));
        prop_assert!(r.is_ok(), "panicked on {}", String::from_utf8_lossy(&body));
        check_status("plan", r.unwrap())?;
    }

    #[test]
    fn mutated_simulate_requests_never_crash(picks in prop::collection::vec((any::<prop::sample::Index>(), garbage(), any::<bool>()), 1..3)) {
        let mut base = base_plan();
        let m = base.as_object_mut().unwrap();
        let state = m.remove("state").unwrap();
        m.remove("evaluation");
        m.insert("start".into(), state);
        m.insert("max_time".into(), json!(3));
        let mut v = mutate(base, &picks);
        // Keep each case cheap: whatever else changed, fly at most a few seconds.
        if v.get("max_time").and_then(Value::as_f64).is_some_and(|t| t > 3.0) {
            v["max_time"] = json!(3);
        }
        let body = serde_json::to_vec(&v).unwrap();
        let engine = Engine::default();
        let r = std::panic::catch_unwind(|| parse::<SimulateRequest>(&body).and_then(|req| engine.simulate(&req, None).map(|_| ())));
        prop_assert!(r.is_ok(), "panicked on {}", String::from_utf8_lossy(&body));
        check_status("simulate", r.unwrap())?;
    }
}
