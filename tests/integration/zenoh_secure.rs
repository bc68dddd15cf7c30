//! The secure deployment of examples/secure/, run as written: a router that takes TLS links only,
//! authenticates users by password and lets each user do its own job; a planner instance and
//! ground stations as its clients. Certificates come from a CA made here; users, passwords and
//! the port are the test's own.

use std::path::{Path, PathBuf};
use std::time::Duration;

use crate::common::zenoh::*;
use hybrid_dwa::api::{Engine, StateSpec};
use hybrid_dwa::server::zenoh::{self as hz, Settings};
use hybrid_dwa::server::{Config, Service};
use serde_json::Value;
use zenoh::Session;

const EXAMPLES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/secure");

/// A CA, and a router certificate it signed for localhost and 127.0.0.1.
fn certificates(dir: &Path) {
    use rcgen::{
        BasicConstraints, CertificateParams, DnType, ExtendedKeyUsagePurpose, IsCa, Issuer, KeyPair, KeyUsagePurpose,
    };
    let mut ca = CertificateParams::new(Vec::<String>::new()).unwrap();
    ca.distinguished_name.push(DnType::CommonName, "hdwa test CA");
    ca.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
    ca.key_usages = vec![KeyUsagePurpose::KeyCertSign, KeyUsagePurpose::CrlSign, KeyUsagePurpose::DigitalSignature];
    let ca_key = KeyPair::generate().unwrap();
    let ca_cert = ca.self_signed(&ca_key).unwrap();
    let issuer = Issuer::new(ca, ca_key);
    let mut router = CertificateParams::new(vec!["localhost".into(), "127.0.0.1".into()]).unwrap();
    router.distinguished_name.push(DnType::CommonName, "hdwa test router");
    router.use_authority_key_identifier_extension = true;
    router.key_usages = vec![KeyUsagePurpose::DigitalSignature];
    router.extended_key_usages = vec![ExtendedKeyUsagePurpose::ServerAuth];
    let router_key = KeyPair::generate().unwrap();
    let router_cert = router.signed_by(&router_key, &issuer).unwrap();
    std::fs::write(dir.join("ca.pem"), ca_cert.pem()).unwrap();
    std::fs::write(dir.join("router.pem"), router_cert.pem()).unwrap();
    std::fs::write(dir.join("router-key.pem"), router_key.serialize_pem()).unwrap();
}

fn set(c: &mut zenoh::Config, key: &str, value: impl serde::Serialize) {
    c.insert_json5(key, &serde_json::to_string(&value).unwrap()).unwrap_or_else(|e| panic!("{key}: {e}"));
}

struct Site {
    dir: PathBuf,
    port: u16,
}

impl Site {
    fn new() -> Site {
        let dir = std::env::temp_dir().join(format!("hdwa-secure-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        certificates(&dir);
        std::fs::write(
            dir.join("users.txt"),
            "ground-1:pw-ground-1\nground-2:pw-ground-2\nplanner-1:pw-planner-1\nplanner-2:pw-planner-2\n",
        )
        .unwrap();
        Site { dir, port: free_port() }
    }

    fn path(&self, name: &str) -> String {
        self.dir.join(name).to_str().unwrap().to_string()
    }

    fn router(&self) -> zenoh::Config {
        let mut c =
            zenoh::Config::from_file(format!("{EXAMPLES}/router.json5")).expect("the example router config loads");
        set(&mut c, "listen/endpoints", [format!("tls/127.0.0.1:{}", self.port)]);
        set(&mut c, "transport/link/tls/listen_certificate", self.path("router.pem"));
        set(&mut c, "transport/link/tls/listen_private_key", self.path("router-key.pem"));
        set(&mut c, "transport/auth/usrpwd/dictionary_file", self.path("users.txt"));
        c
    }

    /// A client config from one of the example files, as `user` with `password`.
    fn client(&self, file: &str, user: &str, password: &str) -> zenoh::Config {
        let mut c = zenoh::Config::from_file(format!("{EXAMPLES}/{file}")).expect("the example client config loads");
        set(&mut c, "connect/endpoints", [format!("tls/127.0.0.1:{}", self.port)]);
        set(&mut c, "transport/link/tls/root_ca_certificate", self.path("ca.pem"));
        set(&mut c, "transport/auth/usrpwd/user", user);
        set(&mut c, "transport/auth/usrpwd/password", password);
        c
    }

    async fn open(&self, file: &str, user: &str, password: &str) -> Session {
        zenoh::open(self.client(file, user, password)).await.unwrap_or_else(|e| panic!("{user} cannot connect: {e}"))
    }
}

/// The first command on `sub` within `wait`, skipping none.
async fn next(
    sub: &zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
    wait: Duration,
) -> Option<Value> {
    tokio::time::timeout(wait, sub.recv_async()).await.ok().map(|s| payload(&s.unwrap()))
}

fn state(seq: u64, first: bool) -> String {
    let req = hybrid_dwa::scenarios::by_name("aligned").unwrap().request;
    let mut s: StateSpec = req.start;
    s.position[1] += seq as f64 * 0.1;
    state_msg(&req, s, seq, first)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn only_named_users_connect_and_each_does_only_its_job() {
    let site = Site::new();
    let _router = zenoh::open(site.router()).await.expect("the example router opens");
    let svc = Service::new(Engine::default(), Config::default());
    let settings = Settings { instance: Some("planner-1".into()), ..Settings::default() };
    let planner = hz::start(svc, site.client("planner.json5", "planner-1", "pw-planner-1"), settings)
        .await
        .expect("the planner connects");

    // A ground station flies as usual through the router, over TLS.
    let ground = site.open("ground.json5", "ground-1", "pw-ground-1").await;
    let observer = site.open("ground.json5", "ground-2", "pw-ground-2").await;
    let seen = observer.declare_subscriber("hdwa/vehicle/uav1/command").await.unwrap();
    let publisher = matched_publisher(&ground, "hdwa/vehicle/uav1/state").await;
    publisher.put(state(0, true)).await.unwrap();
    let c = next(&seen, WAIT).await.expect("a command for the ground station's state");
    assert_eq!((c["seq"].as_u64(), c["instance"].as_str()), (Some(0), Some("planner-1")), "{c}");

    // A ground station cannot pose as a planner: its fake command never reaches anyone, and its
    // instance token does not make the planner give vehicles away.
    ground.put("hdwa/vehicle/uav1/command", r#"{"command":[0,0,0],"fake":true}"#).await.unwrap();
    let _fake_token = ground.liveliness().declare_token("hdwa/instance/ground-impostor").await.unwrap();
    publisher.put(state(1, false)).await.unwrap();
    let c = next(&seen, WAIT).await.expect("the next real command");
    assert!(c.get("fake").is_none(), "a fake command got through: {c}");
    assert_eq!(c["seq"], 1);
    // (A planner's token, by contrast, is seen: the rule tells them apart, it does not block all.)
    let planner2 = site.open("planner.json5", "planner-2", "pw-planner-2").await;
    let token = planner2.liveliness().declare_token("hdwa/instance/planner-2").await.unwrap();
    until("planner-1 to see planner-2", || planner.live_instances() == ["planner-1", "planner-2"]).await;
    drop(token);
    until("planner-2 to leave", || planner.live_instances() == ["planner-1"]).await;
    assert!(!planner.live_instances().iter().any(|i| i.contains("impostor")));

    // A planner cannot pose as a ground station: a state it publishes is never planned.
    let uav2 = observer.declare_subscriber("hdwa/vehicle/uav2/*").await.unwrap();
    planner2.put("hdwa/vehicle/uav2/state", state(0, true)).await.unwrap();
    assert!(next(&uav2, Duration::from_secs(2)).await.is_none(), "a planner's state was planned");
    assert_eq!(planner.stream_stats().states, 2, "the planner heard only the ground station's states");

    // Nobody else gets in: a wrong password, an unknown user, or plain TCP to the TLS port.
    for (user, password) in [("ground-1", "wrong"), ("intruder", "pw-ground-1")] {
        let r = tokio::time::timeout(WAIT, zenoh::open(site.client("ground.json5", user, password)))
            .await
            .expect("open gives up");
        assert!(r.is_err(), "{user} with password {password} connected");
    }
    let mut plain = site.client("ground.json5", "ground-1", "pw-ground-1");
    set(&mut plain, "connect/endpoints", [format!("tcp/127.0.0.1:{}", site.port)]);
    let r = tokio::time::timeout(WAIT, zenoh::open(plain)).await.expect("open gives up");
    assert!(r.is_err(), "a plain TCP client connected to the TLS port");
    planner.close().await;
}
