//! The studio's HTTP API on loopback: its guard (Host, Origin, size), its answers to bad JSON,
//! a busy port, and 10,000 random and malformed requests (seeded, so every run sends the same
//! ones) that must give no panic, no 5xx, and leave the server answering.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use servolab_studio::session::StudioConfig;
use servolab_studio::{Studio, StudioError};

/// Fuzz requests sent.
const REQUESTS: usize = 10_000;
/// The most the fuzz run may take (most requests are malformed and answered at once; about one
/// in a hundred is a real evaluation).
const FUZZ_BUDGET: Duration = Duration::from_secs(240);

fn start() -> u16 {
    let studio = Studio::bind(&StudioConfig {
        port: 0,
        ..StudioConfig::default()
    })
    .expect("the studio binds");
    let port = studio.local_addr().port();
    std::thread::spawn(move || studio.run());
    port
}

/// Sends raw bytes and returns the status code and the body.
fn send(port: u16, raw: &[u8]) -> (u16, String) {
    exchange(port, raw, false)
}

/// Sends raw bytes (then closes the sending half when `half_close`: a client that stops
/// mid-body) and returns the status code (0: closed without a reply) and the body.
fn exchange(port: u16, raw: &[u8], half_close: bool) -> (u16, String) {
    let mut stream = TcpStream::connect(("127.0.0.1", port)).expect("the server accepts");
    stream
        .set_read_timeout(Some(Duration::from_secs(60)))
        .unwrap();
    // A request the server refuses early may close the socket while we still write.
    let _ = stream.write_all(raw);
    if half_close {
        let _ = stream.shutdown(std::net::Shutdown::Write);
    }
    let mut reply = Vec::new();
    let _ = stream.read_to_end(&mut reply);
    let text = String::from_utf8_lossy(&reply).into_owned();
    let status = text
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let body = text.split("\r\n\r\n").nth(1).unwrap_or("").to_string();
    (status, body)
}

fn request(port: u16, method: &str, path: &str, headers: &[(&str, &str)], body: &[u8]) -> Vec<u8> {
    let mut raw = format!("{method} {path} HTTP/1.1\r\nConnection: close\r\n");
    for (k, v) in headers {
        raw.push_str(&format!("{k}: {v}\r\n"));
    }
    if !headers.iter().any(|(k, _)| k.eq_ignore_ascii_case("host")) {
        raw.push_str(&format!("Host: 127.0.0.1:{port}\r\n"));
    }
    raw.push_str(&format!("Content-Length: {}\r\n\r\n", body.len()));
    let mut bytes = raw.into_bytes();
    bytes.extend_from_slice(body);
    bytes
}

const LEAD: &str = r#"{"kind":"lead","a":-0.3,"b":-0.94,"K":0.038}"#;

fn evaluate_body(seq: u64, controller: &str) -> String {
    format!(
        r#"{{"seq":{seq},"controller":{controller},"rig":{{"enabled":true,"vary":0,"seed":0}}}}"#
    )
}

#[test]
fn guard_size_cap_and_bad_json() {
    let port = start();
    let ok = send(port, &request(port, "GET", "/", &[], b""));
    assert_eq!(ok.0, 200, "{}", ok.1);
    assert!(ok.1.contains("servolab studio"));
    for (k, v) in [("Host", "evil.example:80"), ("Host", "127.0.0.1:1")] {
        let (status, body) = send(port, &request(port, "GET", "/", &[(k, v)], b""));
        assert_eq!(status, 403, "{k}: {v}: {body}");
    }
    let foreign = request(
        port,
        "POST",
        "/api/evaluate",
        &[("Origin", "http://evil.example")],
        b"{}",
    );
    assert_eq!(send(port, &foreign).0, 403);
    let own = format!("http://localhost:{port}");
    let body = evaluate_body(1, LEAD);
    let (status, answer) = send(
        port,
        &request(
            port,
            "POST",
            "/api/evaluate",
            &[("Origin", &own)],
            body.as_bytes(),
        ),
    );
    assert_eq!(status, 200, "{answer}");
    let value: serde_json::Value = serde_json::from_str(&answer).unwrap();
    // The same figure as `servolab simulate` of the default lead (tests/cli.rs of the CLI
    // checks that against an independent simulation): here, that the answer carries it.
    assert!(value["headline"]["rms_model_counts"].as_f64().unwrap() > 0.0);
    assert_eq!(value["panels"]["root_locus"].as_array().unwrap().len(), 2);
    let (status, answer) = send(
        port,
        &request(port, "POST", "/api/evaluate", &[], b"{not json"),
    );
    assert_eq!(status, 400);
    assert!(answer.contains("not valid JSON"), "{answer}");
    let big = vec![b'x'; servolab_studio::api::MAX_BODY_BYTES + 1];
    assert_eq!(
        send(port, &request(port, "POST", "/api/evaluate", &[], &big)).0,
        413
    );
    // An older sequence number than the newest seen is dropped, not computed.
    let (status, answer) = send(
        port,
        &request(
            port,
            "POST",
            "/api/evaluate",
            &[],
            evaluate_body(0, LEAD).as_bytes(),
        ),
    );
    assert_eq!(status, 200);
    assert!(answer.contains("\"superseded\":true"), "{answer}");
}

fn post_json(port: u16, path: &str, body: &str) -> (u16, serde_json::Value) {
    let (status, answer) = send(port, &request(port, "POST", path, &[], body.as_bytes()));
    let value = serde_json::from_str(&answer).unwrap_or_else(|_| panic!("{status}: {answer}"));
    (status, value)
}

/// The poles z = exp(sT) of s = −ζωn ± jωn√(1 − ζ²), the upper one.
fn z_pole(zeta: f64, wn: f64, t: f64) -> (f64, f64) {
    let (re, im) = (-zeta * wn * t, wn * (1.0 - zeta * zeta).sqrt() * t);
    (re.exp() * im.cos(), re.exp() * im.sin())
}

fn has_pole(poles: &serde_json::Value, (re, im): (f64, f64), tolerance: f64) -> bool {
    poles.as_array().unwrap().iter().any(|p| {
        (p["re"].as_f64().unwrap() - re).abs() < tolerance
            && (p["im"].as_f64().unwrap() - im).abs() < tolerance
    })
}

/// Part II on the nominal model: `/api/start` offers `servolab run`'s designs; a placed design
/// with a current estimator puts the closed-loop and the estimator poles at exp(sT) of the
/// ζ/ωn asked for (closed form, 1e-9 and 1e-6), runs on the model and the rig, and saves as
/// the lab file that reads back with the gains and the RMS shown (the shortest round-trip
/// digits: exact); a wrong pole count is the core's clear 422, a second save without replace a
/// 400.
#[test]
fn state_space_designs_poles_figures_and_save() {
    let port = start();
    let (status, start) = send(port, &request(port, "GET", "/api/start", &[], b""));
    assert_eq!(status, 200);
    let start: serde_json::Value = serde_json::from_str(&start).unwrap();
    let names: Vec<&str> = start["state_space"]["designs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "pole placement, N̄",
            "pole placement, feed-forward",
            "pole placement, integral",
            "LQR"
        ]
    );
    let spec = r#"{"gain":{"kind":"pole_placement","poles":[{"kind":"damping_frequency","zeta":0.7,"wn_rad_s":12}]},"estimator":"current","estimator_source":{"source":"poles","poles":[{"kind":"damping_frequency","zeta":0.7,"wn_rad_s":40}]},"integral":null,"feedforward":"trajectory","friction_feedforward_v":null}"#;
    let body = format!(r#"{{"seq":5,"spec":{spec},"rig":{{"enabled":true,"vary":0,"seed":0}}}}"#);
    let (status, e) = post_json(port, "/api/ss/evaluate", &body);
    assert_eq!(status, 200, "{e}");
    let t = 0.04;
    assert!(
        has_pole(&e["closed_loop_poles"], z_pole(0.7, 12.0, t), 1e-9),
        "{}",
        e["closed_loop_poles"]
    );
    assert!(
        has_pole(&e["estimator_poles"], z_pole(0.7, 40.0, t), 1e-6),
        "{}",
        e["estimator_poles"]
    );
    let rms = e["headline"]["rms_model_counts"].as_f64().unwrap();
    assert!(
        rms > 0.0 && e["headline"]["rms_rig_counts"].as_f64().unwrap() > 0.0,
        "{e}"
    );
    for (panel, count) in [("poles", 2), ("bode", 2), ("step", 1), ("run", 3)] {
        assert_eq!(
            e["panels"][panel].as_array().unwrap().len(),
            count,
            "{panel}"
        );
    }
    assert_eq!(e["file_name"], "<initials>sst.m");
    // The Bode panels are the loop broken at the plant input, with the headline's PM and Ms.
    let bode = |e: &serde_json::Value| e["panels"]["bode"].to_string();
    let shown = bode(&e);
    let number = servolab_report::format::number;
    let pm = e["headline"]["phase_margin_deg"].as_f64().unwrap();
    let ms = e["headline"]["sensitivity_peak"].as_f64().unwrap();
    for text in [
        "loop broken at the plant input".to_string(),
        format!("PM {}°", number(pm, 3)),
        format!("(Ms {})", number(ms, 3)),
    ] {
        assert!(shown.contains(&text), "no {text} in the Bode panels");
    }
    // Another ωn: another loop, another Bode diagram.
    let faster = spec.replace(r#""wn_rad_s":12"#, r#""wn_rad_s":16"#);
    let body =
        format!(r#"{{"seq":6,"spec":{faster},"rig":{{"enabled":false,"vary":0,"seed":0}}}}"#);
    let (status, other) = post_json(port, "/api/ss/evaluate", &body);
    assert_eq!(status, 200, "{other}");
    assert_eq!(other["panels"]["bode"].as_array().unwrap().len(), 2);
    assert_ne!(
        bode(&other),
        shown,
        "the Bode panels did not change with ωn"
    );
    assert_ne!(
        other["headline"]["phase_margin_deg"],
        e["headline"]["phase_margin_deg"]
    );

    let dir = tempfile::tempdir().unwrap();
    let folder = serde_json::to_string(dir.path().to_str().unwrap()).unwrap();
    let save = format!(r#"{{"spec":{spec},"initials":"ab","folder":{folder}}}"#);
    let (status, saved) = post_json(port, "/api/ss/save", &save);
    assert_eq!(status, 200, "{saved}");
    let path = dir.path().join("absst.m");
    assert_eq!(saved["m_file"], path.display().to_string());
    let back = servolab::statespace::mfile::read(&path).unwrap();
    assert_eq!(back.predicted_rms_error_counts, Some(rms));
    let shown: Vec<f64> = e["gain"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(back.design.gain.iter().copied().collect::<Vec<_>>(), shown);
    let (status, again) = post_json(port, "/api/ss/save", &save);
    assert_eq!(status, 400, "{again}");

    let three = spec.replace(
        r#"{"kind":"damping_frequency","zeta":0.7,"wn_rad_s":12}"#,
        r#"{"kind":"damping_frequency","zeta":0.7,"wn_rad_s":12},{"kind":"s_plane","re":-30,"im":0}"#,
    );
    let body = format!(r#"{{"seq":7,"spec":{three},"rig":{{"enabled":false,"vary":0,"seed":0}}}}"#);
    let (status, refused) = post_json(port, "/api/ss/evaluate", &body);
    assert_eq!(status, 422, "{refused}");
    assert!(
        refused["error"]
            .as_str()
            .unwrap()
            .contains("give exactly 2"),
        "{refused}"
    );
}

#[test]
fn a_busy_port_is_a_clear_error() {
    let first = Studio::bind(&StudioConfig {
        port: 0,
        ..StudioConfig::default()
    })
    .unwrap();
    let port = first.local_addr().port();
    let second = Studio::bind(&StudioConfig {
        port,
        ..StudioConfig::default()
    })
    .unwrap_err();
    assert!(matches!(second, StudioError::PortInUse { port: p } if p == port));
    assert!(second.to_string().contains("--port"), "{second}");
}

/// One random request: a malformed one of several kinds, or (one in a hundred) a real one.
fn random_request(rng: &mut ChaCha8Rng, port: u16, seq: &mut u64) -> (Vec<u8>, bool) {
    let paths = [
        "/",
        "/api/evaluate",
        "/api/gain",
        "/api/form",
        "/api/save",
        "/api/ss/evaluate",
        "/api/ss/save",
        "/api/start",
        "/studio.js",
        "/x",
        "/api/evaluate/../x",
        "//",
    ];
    let path = paths[rng.random_range(0..paths.len())];
    let method = ["GET", "POST", "PUT", "DELETE", "OPTIONS"][rng.random_range(0..5)];
    let raw = match rng.random_range(0..100) {
        0 => {
            *seq += 1;
            let controller = format!(
                r#"{{"kind":"lead","a":{},"b":{},"K":{}}}"#,
                rng.random_range(-1.5..1.5),
                rng.random_range(-1.5..1.5),
                rng.random_range(-1.0..1.0)
            );
            request(
                port,
                "POST",
                "/api/evaluate",
                &[],
                evaluate_body(*seq, &controller).as_bytes(),
            )
        }
        1 => {
            // A real Part II design with random poles, estimator and structure.
            *seq += 1;
            let spec = random_spec(rng);
            let body = format!(
                r#"{{"seq":{},"spec":{spec},"rig":{{"enabled":{},"vary":{},"seed":{}}}}}"#,
                *seq,
                rng.random_bool(0.5),
                rng.random_range(0.0..0.5),
                rng.random_range(0..100)
            );
            request(port, "POST", "/api/ss/evaluate", &[], body.as_bytes())
        }
        2..=30 => {
            let mut body = vec![0u8; rng.random_range(0..512)];
            rng.fill_bytes(&mut body);
            request(port, method, path, &[], &body)
        }
        31..=60 => {
            // Valid JSON of the wrong shape or with values out of range.
            let bodies = [
                r#"{"seq":1}"#.to_string(),
                r#"{"seq":-1,"controller":{"kind":"lead"},"rig":{}}"#.to_string(),
                format!(r#"{{"seq":{},"controller":{{"kind":"pid","b1":1e308,"b2":-1e308,"K":1}},"rig":{{"enabled":true,"vary":0.9,"seed":1}}}}"#, u64::MAX),
                r#"{"controller":{"kind":"p","K":1},"damping_ratio":2}"#.to_string(),
                r#"{"kind":"lead","damping_ratio":0.7,"natural_frequency_rad_s":1e9}"#.to_string(),
                r#"{"controller":{"kind":"lead","a":0,"b":0,"K":1},"initials":"../x","folder":"/"}"#.to_string(),
                r#"[1,2,3]"#.to_string(),
                r#"null"#.to_string(),
                format!(r#"{{"seq":1,"spec":{},"rig":{{"enabled":true,"vary":0,"seed":0}}}}"#, random_spec(rng)).replace("0.", "9e9"),
                r#"{"seq":2,"spec":{"gain":{"kind":"lqr","state_max":[],"command_max_v":0},"estimator":"reduced","estimator_source":{"source":"kalman","noise":{"process_variance_v2":-1,"measurement_variance_counts2":0}},"integral":"none","feedforward":"nbar","friction_feedforward_v":null},"rig":{"enabled":true,"vary":0,"seed":0}}"#.to_string(),
                format!(r#"{{"spec":{},"initials":"../x","folder":"/"}}"#, random_spec(rng)),
                format!(r#"{{"seq":1,"controller":{LEAD},"move":{{"kind":"zero","index":7,"z":[0.5,0]}},"rig":{{"enabled":false,"vary":0,"seed":0}}}}"#),
            ];
            let body = &bodies[rng.random_range(0..bodies.len())];
            request(port, "POST", path, &[], body.as_bytes())
        }
        61..=75 => {
            // Truncated JSON.
            let full = evaluate_body(1, LEAD);
            let cut = rng.random_range(0..full.len());
            request(port, "POST", path, &[], &full.as_bytes()[..cut])
        }
        76..=85 => {
            let hosts = [
                "evil.example",
                "127.0.0.1",
                "localhost:1",
                "",
                "127.0.0.1:80\r\nX: y",
            ];
            let host = hosts[rng.random_range(0..hosts.len())];
            request(port, method, path, &[("Host", host)], b"{}")
        }
        _ => {
            // Raw garbage, not HTTP at all, or a lying Content-Length.
            let mut raw = vec![0u8; rng.random_range(1..256)];
            rng.fill_bytes(&mut raw);
            if rng.random_bool(0.5) {
                let mut lie = format!("POST /api/evaluate HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nConnection: close\r\nContent-Length: 10\r\n\r\n{{").into_bytes();
                lie.truncate(lie.len().min(raw.len() + 40));
                return (lie, true);
            }
            raw
        }
    };
    (raw, false)
}

/// A random Part II design as the page sends it: poles by ζ/ωn (some far off or unstable) or
/// Bryson's maxima (some zero or negative), any estimator with poles or Kalman noise, integral
/// action or not, either reference input; lists of the wrong length are the core's to refuse.
fn random_spec(rng: &mut ChaCha8Rng) -> String {
    let pair = |rng: &mut ChaCha8Rng| {
        format!(
            r#"{{"kind":"damping_frequency","zeta":{},"wn_rad_s":{}}}"#,
            rng.random_range(-0.5..1.5),
            rng.random_range(-5.0..200.0)
        )
    };
    let real = |rng: &mut ChaCha8Rng| {
        format!(
            r#"{{"kind":"{}","re":{},"im":0}}"#,
            ["s_plane", "z_plane"][rng.random_range(0..2)],
            rng.random_range(-60.0..1.2)
        )
    };
    let list = |rng: &mut ChaCha8Rng| {
        let n = rng.random_range(0..4);
        let items: Vec<String> = (0..n)
            .map(|_| {
                if rng.random_bool(0.6) {
                    pair(rng)
                } else {
                    real(rng)
                }
            })
            .collect();
        format!("[{}]", items.join(","))
    };
    let gain = if rng.random_bool(0.7) {
        format!(r#"{{"kind":"pole_placement","poles":{}}}"#, list(rng))
    } else {
        let n = rng.random_range(1..4);
        let maxima: Vec<String> = (0..n)
            .map(|_| rng.random_range(-10.0..3000.0).to_string())
            .collect();
        format!(
            r#"{{"kind":"lqr","state_max":[{}],"command_max_v":{}}}"#,
            maxima.join(","),
            rng.random_range(-1.0..10.0)
        )
    };
    let source = if rng.random_bool(0.5) {
        format!(r#"{{"source":"poles","poles":{}}}"#, list(rng))
    } else {
        format!(
            r#"{{"source":"kalman","noise":{{"process_variance_v2":{},"measurement_variance_counts2":{}}}}}"#,
            rng.random_range(-0.1..1.0),
            rng.random_range(-0.1..1.0)
        )
    };
    format!(
        r#"{{"gain":{gain},"estimator":"{}","estimator_source":{source},"integral":{},"feedforward":"{}","friction_feedforward_v":{}}}"#,
        ["none", "prediction", "current", "reduced"][rng.random_range(0..4)],
        ["null", r#""conditional_integration""#, r#""none""#][rng.random_range(0..3)],
        ["nbar", "trajectory"][rng.random_range(0..2)],
        ["null", "0.15", "-1"][rng.random_range(0..3)]
    )
}

#[test]
fn ten_thousand_random_and_malformed_requests() {
    let port = start();
    let mut rng = ChaCha8Rng::seed_from_u64(16);
    let mut seq = 1_000;
    let started = Instant::now();
    let mut counts = std::collections::BTreeMap::new();
    for i in 0..REQUESTS {
        let (raw, half_close) = random_request(&mut rng, port, &mut seq);
        let (status, body) = exchange(port, &raw, half_close);
        assert!(status < 500, "request {i} got {status}: {body}");
        *counts.entry(status).or_insert(0usize) += 1;
        assert!(
            started.elapsed() < FUZZ_BUDGET,
            "{i} requests took over {FUZZ_BUDGET:?}"
        );
    }
    let (status, _) = send(port, &request(port, "GET", "/api/start", &[], b""));
    assert_eq!(status, 200, "the server no longer answers");
    eprintln!(
        "{REQUESTS} requests in {:.1} s; statuses (0: connection closed without a reply): {counts:?}",
        started.elapsed().as_secs_f64()
    );
}
