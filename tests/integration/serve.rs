//! `kinatlas serve`: the API's answers are the CLI's `--json` documents; requests run in
//! parallel; every bad request gets a JSON error and the server keeps answering.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};

use serde_json::{json, Value};

use crate::common::{kinatlas, tiny_library, without_keys};

/// A running `kinatlas serve` on an ephemeral port, stopped when dropped.
pub(crate) struct Served {
    child: Child,
    pub(crate) url: String,
    agent: ureq::Agent,
}

impl Served {
    pub(crate) fn start(library: &Path, extra: &[&str]) -> Served {
        let mut child = Command::new(env!("CARGO_BIN_EXE_kinatlas"))
            .args(["serve", "--addr", "127.0.0.1:0", "--library"])
            .arg(library)
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("the binary runs");
        let stdout = child.stdout.take().expect("stdout is piped");
        let mut line = String::new();
        BufReader::new(stdout)
            .read_line(&mut line)
            .expect("the server announces itself");
        let url = line
            .split_whitespace()
            .find(|w| w.starts_with("http://"))
            .unwrap_or_else(|| panic!("no URL in {line:?}"))
            .trim_end_matches('/')
            .to_string();
        let agent = ureq::Agent::config_builder()
            .http_status_as_error(false)
            .build()
            .into();
        Served { child, url, agent }
    }

    /// The status and JSON answer of `POST route` with `body` (raw text).
    pub(crate) fn post_text(&self, route: &str, body: &str) -> (u16, Value) {
        let mut response = self
            .agent
            .post(format!("{}{route}", self.url))
            .header("content-type", "application/json")
            .send(body)
            .expect("the server answers");
        let status = response.status().as_u16();
        let text = response
            .body_mut()
            .with_config()
            .limit(1 << 30)
            .read_to_string()
            .unwrap();
        (
            status,
            serde_json::from_str(&text)
                .unwrap_or_else(|e| panic!("{route}: not JSON ({e}): {text}")),
        )
    }

    /// The answer to a request announcing a body of `length` bytes, read before any of the
    /// body is sent: an oversized body is refused from its header, so the answer must not
    /// depend on how much of it the connection takes before the server closes it.
    pub(crate) fn post_announcing(&self, route: &str, length: usize) -> (u16, Value) {
        use std::io::{Read, Write};
        let addr = self.url.trim_start_matches("http://");
        let mut stream = std::net::TcpStream::connect(addr).unwrap();
        write!(
            stream,
            "POST {route} HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\n\
             Content-Length: {length}\r\nConnection: close\r\n\r\n"
        )
        .unwrap();
        // Read the head, then exactly the announced answer: the server need not close.
        stream
            .set_read_timeout(Some(std::time::Duration::from_secs(30)))
            .unwrap();
        let (mut bytes, mut buf) = (Vec::new(), [0u8; 4096]);
        let mut more = |bytes: &mut Vec<u8>| {
            let n = stream.read(&mut buf).unwrap();
            assert!(n > 0, "the connection closed before the whole answer");
            bytes.extend_from_slice(&buf[..n]);
        };
        let (head, length) = loop {
            more(&mut bytes);
            let text = String::from_utf8_lossy(&bytes).to_string();
            if let Some((head, _)) = text.split_once("\r\n\r\n") {
                let length = head
                    .lines()
                    .find_map(|l| {
                        let l = l.to_ascii_lowercase();
                        l.strip_prefix("content-length:")
                            .map(|v| v.trim().parse::<usize>().unwrap())
                    })
                    .expect("the answer has a length");
                break (head.len() + 4, length);
            }
        };
        while bytes.len() < head + length {
            more(&mut bytes);
        }
        let answer = String::from_utf8_lossy(&bytes).to_string();
        let status = answer
            .split_whitespace()
            .nth(1)
            .and_then(|c| c.parse().ok())
            .unwrap_or(0);
        (
            status,
            serde_json::from_str(&answer[head..head + length]).unwrap(),
        )
    }

    /// The status and JSON answer of a raw request: `head` (the request line and headers
    /// but `Content-Length` and `Connection`) and `body`, read to the close.
    pub(crate) fn raw(&self, head: &str, body: &str) -> (u16, Value) {
        use std::io::{Read, Write};
        let addr = self.url.trim_start_matches("http://");
        let mut stream = std::net::TcpStream::connect(addr).unwrap();
        let head = head.replace("{addr}", addr);
        write!(
            stream,
            "{head}\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
            body.len()
        )
        .unwrap();
        stream
            .set_read_timeout(Some(std::time::Duration::from_secs(60)))
            .unwrap();
        let mut answer = String::new();
        stream.read_to_string(&mut answer).unwrap();
        let status = answer
            .split_whitespace()
            .nth(1)
            .and_then(|c| c.parse().ok())
            .unwrap_or(0);
        let (_, body) = answer.split_once("\r\n\r\n").unwrap_or(("", ""));
        (
            status,
            serde_json::from_str(body).unwrap_or_else(|e| panic!("not JSON ({e}): {answer}")),
        )
    }

    pub(crate) fn post(&self, route: &str, body: &Value) -> (u16, Value) {
        self.post_text(route, &body.to_string())
    }

    pub(crate) fn get(&self, route: &str) -> (u16, Value) {
        let mut response = self
            .agent
            .get(format!("{}{route}", self.url))
            .call()
            .expect("the server answers");
        let status = response.status().as_u16();
        let text = response.body_mut().read_to_string().unwrap();
        (
            status,
            serde_json::from_str(&text).unwrap_or(Value::String(text)),
        )
    }
}

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn example(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("library/examples")
        .join(name)
        .to_str()
        .unwrap()
        .to_string()
}

fn points_of(name: &str) -> Value {
    let points = kinatlas::input::read_path(Path::new(&example(name))).unwrap();
    json!(points.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>())
}

fn poses_of(name: &str) -> Value {
    let poses = kinatlas::input::read_poses(Path::new(&example(name))).unwrap();
    json!(poses
        .iter()
        .map(|p| [p.x, p.y, p.theta])
        .collect::<Vec<_>>())
}

/// A document without its timings.
fn untimed(mut doc: Value) -> Value {
    without_keys(&mut doc, &["elapsed_ms", "query_us"]);
    doc
}

fn cli_json(args: &[&str]) -> Value {
    let dir = tempfile::tempdir().unwrap();
    let mut all: Vec<&str> = args.to_vec();
    all.push("--json");
    let out = kinatlas(dir.path(), &all);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn answers_are_the_cli_documents() {
    let library = tiny_library();
    let lib = library.to_str().unwrap();
    let server = Served::start(library, &[]);
    let cases: Vec<(&str, Value, Vec<String>)> = vec![
        (
            "/api/query/path",
            json!({"points": points_of("table6.2-closed.csv")}),
            vec![
                "query".into(),
                "path".into(),
                example("table6.2-closed.csv"),
            ],
        ),
        (
            "/api/query/path",
            json!({"points": points_of("table6.2-open.csv"), "options": {"k": 3, "descriptor": "curvature"}}),
            vec![
                "query".into(),
                "path".into(),
                example("table6.2-open.csv"),
                "-k".into(),
                "3".into(),
                "--descriptor".into(),
                "curvature".into(),
            ],
        ),
        (
            "/api/query/motion",
            json!({"poses": poses_of("ch7.6-crank-rocker-motion.csv"), "options": {"grid": 30}}),
            vec![
                "query".into(),
                "motion".into(),
                example("ch7.6-crank-rocker-motion.csv"),
                "--grid".into(),
                "30".into(),
            ],
        ),
        (
            "/api/query/motion",
            json!({"poses": poses_of("table8.2-control-positions.csv"),
                   "options": {"bspline": 100, "region": [-6, -3, 6, 3], "grid": 30}}),
            vec![
                "query".into(),
                "motion".into(),
                example("table8.2-control-positions.csv"),
                "--bspline".into(),
                "100".into(),
                "--region=-6,-3,6,3".into(),
                "--grid".into(),
                "30".into(),
            ],
        ),
        (
            "/api/query/motion",
            json!({"poses": poses_of("ch10.6-tangent-lines-motion.csv"), "options": {"lines": true, "grid": 20}}),
            vec![
                "query".into(),
                "motion".into(),
                example("ch10.6-tangent-lines-motion.csv"),
                "--lines".into(),
                "--grid".into(),
                "20".into(),
            ],
        ),
        (
            "/api/synth/fourbar",
            json!({"points": points_of("table6.2-closed.csv")}),
            vec![
                "synth".into(),
                "fourbar".into(),
                example("table6.2-closed.csv"),
            ],
        ),
        (
            "/api/describe",
            json!({"points": points_of("table6.2-open.csv"), "options": {"closed": false}}),
            vec![
                "describe".into(),
                example("table6.2-open.csv"),
                "--open".into(),
            ],
        ),
        (
            "/api/compare",
            json!({"options": {"cases": 1, "references": 10, "harmonics": [3]}}),
            vec![
                "compare".into(),
                "--cases".into(),
                "1".into(),
                "--references".into(),
                "10".into(),
                "--harmonics".into(),
                "3".into(),
            ],
        ),
    ];
    for (route, body, mut args) in cases {
        if args[0] == "query" {
            args.extend(["--library".into(), lib.into()]);
        }
        let (status, doc) = server.post(route, &body);
        assert_eq!(status, 200, "{route}: {doc}");
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        assert_eq!(untimed(doc), untimed(cli_json(&args)), "{route} {args:?}");
    }
    let (status, info) = server.get("/api/library");
    assert_eq!(status, 200);
    assert_eq!(info, cli_json(&["info", "--library", lib]));
}

#[test]
fn motion_maps_come_as_numeric_grids() {
    let server = Served::start(tiny_library(), &[]);
    let (status, doc) = server.post(
        "/api/query/motion",
        &json!({"poses": poses_of("ch7.6-crank-rocker-motion.csv"), "options": {"grid": 12, "maps": true}}),
    );
    assert_eq!(status, 200, "{doc}");
    let maps = &doc["maps"];
    assert_eq!(maps["grid"], 12);
    let circle = maps["errors"]["circle"].as_array().unwrap();
    assert_eq!(circle.len(), 144);
    assert_eq!(maps["degenerate"].as_array().unwrap().len(), 144);
    // The crank pin (the frame origin) is the circle map's minimum, near the grid centre.
    let best = circle
        .iter()
        .enumerate()
        .filter_map(|(i, v)| v.as_f64().map(|v| (i, v)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    let (ix, iy) = (best.0 % 12, best.0 / 12);
    assert!((4..=7).contains(&ix) && (4..=7).contains(&iy), "{ix}, {iy}");
}

#[test]
fn parallel_requests_all_succeed() {
    let server = Served::start(tiny_library(), &[]);
    let path = json!({"points": points_of("table6.2-closed.csv")});
    let motion =
        json!({"poses": poses_of("ch7.6-crank-rocker-motion.csv"), "options": {"grid": 30}});
    std::thread::scope(|scope| {
        let slow = scope.spawn(|| server.post("/api/query/motion", &motion));
        let fast: Vec<_> = (0..16)
            .map(|_| scope.spawn(|| server.post("/api/query/path", &path)))
            .collect();
        let first = fast
            .into_iter()
            .map(|h| h.join().unwrap())
            .map(|(status, doc)| {
                assert_eq!(status, 200, "{doc}");
                doc["results"][0]["fit_error"].as_f64().unwrap()
            });
        let fits: Vec<f64> = first.collect();
        assert!(fits.iter().all(|f| *f == fits[0] && *f < 1e-3), "{fits:?}");
        let (status, doc) = slow.join().unwrap();
        assert_eq!(status, 200, "{doc}");
        assert_eq!(doc["results"][0]["type"], "four-bar");
    });
}

#[test]
fn bad_requests_get_json_errors_and_the_server_keeps_answering() {
    let server = Served::start(tiny_library(), &["--max-points", "1000"]);
    let good = json!({"points": points_of("table6.2-closed.csv")});
    let many: Vec<[f64; 2]> = (0..1001)
        .map(|i| [(i as f64).cos(), (i as f64 * 0.37).sin()])
        .collect();
    let cases: Vec<(&str, String, u16, &str)> = vec![
        ("/api/query/path", "{\"points\": [[0, 0], [1".into(), 400, "invalid JSON"),
        ("/api/motion/frames", json!({"poses": poses_of("ch7.6-crank-rocker-motion.csv"), "result": {}, "mechanism": {}}).to_string(), 400, "unknown key `mechanism`"),
        ("/api/motion/frames", json!({"poses": poses_of("ch7.6-crank-rocker-motion.csv")}).to_string(), 400, "result must be"),
        ("/api/motion/frames", json!({"poses": poses_of("ch7.6-crank-rocker-motion.csv"), "result": {"constraints": [{"family": "circle", "body_point": [0, 0], "center": [0, 0], "radius": 0, "error": 0}]}}).to_string(), 400, "positive"),
        ("/api/query/path", "[1, 2]".into(), 400, "JSON object"),
        ("/api/query/path", "{\"points\": [[0, 0], [1, 1e999], [2, 0], [3, 1], [4, 0]]}".into(), 400, "invalid JSON"),
        ("/api/query/path", "{\"points\": [[0, 0], [1, null], [2, 0], [3, 1], [4, 0]]}".into(), 400, "points[1]"),
        ("/api/query/path", "{\"points\": [[0, 0], [0, 0], [0, 0], [0, 0], [0, 0]]}".into(), 400, "all points are equal"),
        ("/api/query/path", "{\"poses\": []}".into(), 400, "unknown key `poses`; it takes points, options"),
        ("/api/query/path", json!({"points": good["points"], "option": {"k": 2}}).to_string(), 400, "unknown key `option`"),
        ("/api/query/path", "{\"options\": {}}".into(), 400, "\"points\""),
        ("/api/query/path", json!({"points": good["points"], "options": {"k": 0}}).to_string(), 400, "k must be between 1 and 100, got 0"),
        ("/api/query/path", json!({"points": good["points"], "options": {"k": 1000}}).to_string(), 400, "k must be between 1 and 100, got 1000"),
        ("/api/query/path", json!({"points": good["points"], "options": {"descriptor": "colour"}}).to_string(), 400, "colour"),
        ("/api/query/path", json!({"points": good["points"], "options": {"samples": 3}}).to_string(), 400, "unknown option `samples`"),
        ("/api/query/path", json!({"points": many}).to_string(), 413, "at most 1000"),
        // One limit, one message: beyond the task reader's own bound too.
        ("/api/query/path", json!({"points": (0..100_001).map(|i| [i, i % 7]).collect::<Vec<_>>()}).to_string(), 413, "100001 points or poses; at most 1000"),
        ("/api/query/motion", json!({"poses": (0..100_001).map(|i| [i, i % 7, 0]).collect::<Vec<_>>()}).to_string(), 413, "100001 points or poses; at most 1000"),
        ("/api/motion/point", json!({"poses": poses_of("ch7.6-crank-rocker-motion.csv"), "point": [1e200, 0]}).to_string(), 400, "point must be [x, y] of numbers of magnitude at most 1e50"),
        ("/api/query/motion", json!({"poses": poses_of("ch7.6-crank-rocker-motion.csv"), "options": {"grid": 100000}}).to_string(), 400, "grid must be between 2 and 200"),
        ("/api/query/motion", json!({"poses": poses_of("ch7.6-crank-rocker-motion.csv"), "options": {"region": [1, 2]}}).to_string(), 400, "four numbers"),
        ("/api/query/motion", json!({"poses": poses_of("ch7.6-crank-rocker-motion.csv"), "options": {"bspline": 5000}}).to_string(), 413, "at most 1000"),
        ("/api/mechanism/frames", json!({"mechanism": {"type": "crank", "center": [0, 0], "radius": -1}}).to_string(), 400, "positive"),
        ("/api/linkage/frames", "{}".into(), 400, "linkage must be a linkage in the general form"),
        ("/api/linkage/frames", json!({"linkage": {"joints": [[0, 0], [4, 0], [1, 0], [3, 2]], "fixed": [0, 1], "crank": [0, 2], "dyads": [[3, 2, 1]], "point": 3}, "frames": 5000}).to_string(), 400, "frames must be an integer between 2 and 2000"),
        ("/api/linkage/frames", json!({"linkage": {"joints": [[0, 0], [4, 0], [1, 0], [1e60, 2]], "fixed": [0, 1], "crank": [0, 2], "dyads": [[3, 2, 1]], "point": 3}}).to_string(), 400, "beyond the coordinate limit"),
        ("/api/linkage/frames", json!({"linkage": {"joints": [[0, 0], [1, 0], [1, 0], [1, 2]], "fixed": [0, 1], "crank": [0, 2], "dyads": [[3, 2, 1]], "point": 3}}).to_string(), 400, "has a link of zero length"),
        ("/api/linkage/refine", json!({"linkage": {"joints": [[0, 0], [4, 0], [1, 0], [3, 2]], "fixed": [0, 1], "crank": [0, 2], "dyads": [[3, 2, 1]], "point": 3}}).to_string(), 400, "\"points\""),
        ("/api/linkage/refine", json!({"linkage": {"joints": [[0, 0], [4, 0], [1, 0], [3, 2], [5, 3]], "fixed": [0, 1], "crank": [0, 2], "dyads": [[3, 2, 1], [4, 3, 1]], "point": 4}, "points": good["points"]}).to_string(), 400, "refine takes a four-bar"),
        ("/api/nowhere", "{}".into(), 404, "no such route"),
    ];
    for (route, body, status, message) in cases {
        let (got, doc) = server.post_text(route, &body);
        let error = doc["error"]
            .as_str()
            .unwrap_or_else(|| panic!("{route}: no error in {doc}"));
        assert_eq!(
            got,
            status,
            "{route} {}: {error}",
            &body[..body.len().min(80)]
        );
        assert!(
            error.contains(message),
            "{route}: {error:?} lacks {message:?}"
        );
        // Still serving.
        let (ok, doc) = server.post("/api/query/path", &good);
        assert_eq!(ok, 200, "{doc}");
    }
    let (status, doc) = server.post_announcing("/api/query/path", 9 << 20);
    assert_eq!(status, 413, "{doc}");
    assert!(
        doc["error"].as_str().unwrap().contains("request body"),
        "{doc}"
    );
    let (ok, doc) = server.post("/api/query/path", &good);
    assert_eq!(ok, 200, "{doc}");
    let (status, _) = server.get("/api/nowhere");
    assert_eq!(status, 404);
}

/// The most expensive motion body the server's limits allow: B-spline samples and grid at
/// their bounds.
fn expensive_motion() -> String {
    json!({
        "poses": poses_of("ch7.6-crank-rocker-motion.csv"),
        "options": {"bspline": 20000, "grid": 200, "maps": true}
    })
    .to_string()
}

/// Workers of a server on this machine: requests computing at once.
fn workers() -> usize {
    kinatlas::serve::WORKERS_PER_CORE * std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Regression test: a request past `--timeout` kept computing and held its worker, so the
/// cheap requests after it were refused too.
#[test]
fn a_request_past_its_time_stops_and_frees_its_worker() {
    let server = Served::start(tiny_library(), &["--timeout", "1"]);
    let body = expensive_motion();
    for (status, doc) in at_once(&server, "/api/query/motion", &body) {
        assert_eq!(status, 503, "{doc}");
        assert!(
            doc["error"]
                .as_str()
                .unwrap()
                .contains("longer than the server's limit of 1 s"),
            "{doc}"
        );
    }
    // Every worker is free again: as many cheap requests at once as there are workers are
    // all answered (a worker still held would refuse one), each well within the second
    // even in a debug build on a loaded machine.
    let body = json!({"points": points_of("table6.2-closed.csv")}).to_string();
    for (status, doc) in at_once(&server, "/api/describe", &body) {
        assert_eq!(status, 200, "{doc}");
    }
}

/// As many `body` posts to `route` at once as the server has workers, and their answers.
fn at_once(server: &Served, route: &str, body: &str) -> Vec<(u16, Value)> {
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers())
            .map(|_| scope.spawn(|| server.post_text(route, body)))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    })
}

/// A client that closes its connection abandons its request: the work stops and the worker
/// is free for the next one.
#[test]
fn a_client_that_goes_away_frees_its_worker() {
    use std::io::Write;
    let server = Served::start(tiny_library(), &["--timeout", "600"]);
    let addr = server.url.trim_start_matches("http://").to_string();
    let body = expensive_motion();
    let gone: Vec<std::net::TcpStream> = (0..workers())
        .map(|_| {
            let mut stream = std::net::TcpStream::connect(&addr).unwrap();
            write!(
                stream,
                "POST /api/query/motion HTTP/1.1\r\nHost: {addr}\r\n\
                 Content-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
                body.len()
            )
            .unwrap();
            stream
        })
        .collect();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    drop(gone);
    let start = std::time::Instant::now();
    let (status, doc) = server.post(
        "/api/query/path",
        &json!({"points": points_of("table6.2-closed.csv")}),
    );
    assert_eq!(status, 200, "{doc}");
    assert!(start.elapsed().as_secs_f64() < 2.0, "{:?}", start.elapsed());
}

#[test]
fn cross_site_and_non_json_requests_are_refused_with_json_errors() {
    let server = Served::start(tiny_library(), &[]);
    let good = json!({"points": points_of("table6.2-closed.csv")}).to_string();
    let post = "POST /api/query/path HTTP/1.1\r\nHost: {addr}";
    let cases: Vec<(String, &str, u16, &str)> = vec![
        (format!("{post}\r\nContent-Type: text/plain"), &good, 415, "Content-Type: application/json, got `text/plain`"),
        (post.to_string(), &good, 415, "got no Content-Type"),
        (format!("{post}\r\nContent-Type: application/x-www-form-urlencoded"), &good, 415, "application/json"),
        (format!("{post}\r\nContent-Type: application/json\r\nOrigin: http://evil.example"), &good, 403, "cross-site request refused: Origin `http://evil.example`"),
        (format!("{post}\r\nContent-Type: application/json\r\nOrigin: null"), &good, 403, "Origin `null`"),
        ("POST /api/query/path HTTP/1.1\r\nHost: rebound.example:7878\r\nContent-Type: application/json".into(), &good, 403, "Host `rebound.example:7878` is not this server"),
        ("GET /api/library HTTP/1.1\r\nHost: rebound.example".into(), "", 403, "is not this server"),
        ("GET /api/query/path HTTP/1.1\r\nHost: {addr}".into(), "", 405, "GET is not allowed on /api/query/path; it takes POST"),
        ("POST /api/library HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json".into(), "{}", 405, "it takes GET"),
        ("DELETE /api/compare HTTP/1.1\r\nHost: {addr}".into(), "", 405, "DELETE is not allowed"),
    ];
    for (head, body, status, message) in cases {
        let (got, doc) = server.raw(&head, body);
        assert_eq!(got, status, "{head}: {doc}");
        let error = doc["error"]
            .as_str()
            .unwrap_or_else(|| panic!("{head}: {doc}"));
        assert!(
            error.contains(message),
            "{head}: {error:?} lacks {message:?}"
        );
    }
    // The page's own requests: same origin, JSON, by any loopback name of the port.
    let port = server.url.rsplit(':').next().unwrap().to_string();
    for host in [
        "{addr}".to_string(),
        format!("localhost:{port}"),
        format!("[::1]:{port}"),
    ] {
        let head = format!(
            "POST /api/query/path HTTP/1.1\r\nHost: {host}\r\nOrigin: http://{host}\r\n\
             Content-Type: application/json; charset=utf-8"
        );
        let (status, doc) = server.raw(&head, &good);
        assert_eq!(status, 200, "{host}: {doc}");
    }
}

#[test]
fn idle_and_dribbling_connections_are_closed() {
    use std::io::{Read, Write};
    let server = Served::start(tiny_library(), &[]);
    let addr = server.url.trim_start_matches("http://").to_string();
    let closed_after = |dribble: bool| {
        let mut stream = std::net::TcpStream::connect(&addr).unwrap();
        stream
            .set_read_timeout(Some(std::time::Duration::from_millis(500)))
            .unwrap();
        let start = std::time::Instant::now();
        if dribble {
            stream
                .write_all(b"POST /api/query/path HTTP/1.1\r\n")
                .unwrap();
        }
        let mut buf = [0u8; 1024];
        loop {
            assert!(start.elapsed().as_secs() < 30, "still open after 30 s");
            match stream.read(&mut buf) {
                Ok(_) => return start.elapsed(),
                Err(e) if e.kind() == std::io::ErrorKind::ConnectionReset => {
                    return start.elapsed()
                }
                Err(_) => {
                    if dribble {
                        // One header byte at a time, each within the read timeout.
                        if stream.write_all(b"X").is_err() {
                            return start.elapsed();
                        }
                    }
                }
            }
        }
    };
    std::thread::scope(|scope| {
        let idle = scope.spawn(|| closed_after(false));
        let dribbling = scope.spawn(|| closed_after(true));
        for (what, took) in [("idle", idle), ("dribbling", dribbling)] {
            let took = took.join().unwrap().as_secs_f64();
            assert!((4.0..10.0).contains(&took), "{what}: closed after {took} s");
        }
    });
    // Still serving.
    let (status, doc) = server.post(
        "/api/query/path",
        &json!({"points": points_of("table6.2-closed.csv")}),
    );
    assert_eq!(status, 200, "{doc}");
}

/// The page's editing routes on a path answer: its linkage re-simulated fits the task as the
/// answer says, a moved pivot fits worse, and the refinement from there recovers the fit.
#[test]
fn an_answers_linkage_re_simulates_to_its_fit_and_refines_back_after_an_edit() {
    let server = Served::start(tiny_library(), &[]);
    let points = points_of("table6.2-closed.csv");
    let (status, answer) = server.post("/api/query/path", &json!({"points": points}));
    assert_eq!(status, 200, "{answer}");
    let best = &answer["results"][0];
    let linkage = best["mechanism"]["linkage"].clone();
    let (status, frames) = server.post(
        "/api/linkage/frames",
        &json!({"linkage": linkage, "points": points, "frames": 60}),
    );
    assert_eq!(status, 200, "{frames}");
    let fit = frames["fit_error"].as_f64().unwrap();
    let reported = best["fit_error"].as_f64().unwrap();
    assert!(
        (fit - reported).abs() <= 1e-9 * reported,
        "re-simulated {fit}, answered {reported}"
    );
    assert_eq!(frames["type"], "four-bar");
    assert_eq!(frames["grashof"], best["mechanism"]["grashof"]);
    assert_eq!(frames["frames"].as_array().unwrap().len(), 60);
    assert_eq!(frames["frames"][0]["joints"], linkage["joints"]);
    assert_eq!(frames["verification"]["verified"], true);
    assert_eq!(frames["plates"], json!([[2, 3, 4]]));
    // The rocker's pivot moved by 2% of the ground line.
    let mut edited = linkage.clone();
    let ground = (linkage["joints"][1][0].as_f64().unwrap()
        - linkage["joints"][0][0].as_f64().unwrap())
    .hypot(linkage["joints"][1][1].as_f64().unwrap() - linkage["joints"][0][1].as_f64().unwrap());
    edited["joints"][1][0] = json!(linkage["joints"][1][0].as_f64().unwrap() + 0.02 * ground);
    let (status, moved) = server.post(
        "/api/linkage/frames",
        &json!({"linkage": edited, "points": points}),
    );
    assert_eq!(status, 200, "{moved}");
    let worse = moved["fit_error"].as_f64().unwrap();
    assert!(worse > 2.0 * fit, "moved {worse}, answer {fit}");
    let (status, refined) = server.post(
        "/api/linkage/refine",
        &json!({"linkage": edited, "points": points}),
    );
    assert_eq!(status, 200, "{refined}");
    assert_eq!(refined["improved"], true);
    assert_eq!(refined["start_fit_error"].as_f64().unwrap(), worse);
    let back = refined["fit_error"].as_f64().unwrap();
    // No worse to the fit's resolution: two refinements to one optimum from different
    // starts stop within a step gaining 1e-7 of the squares, a few parts in a million apart.
    assert!(back <= fit * (1.0 + 1e-5), "refined {back}, answer {fit}");
    // The refined linkage re-simulates to the fit the refinement reports.
    let (status, again) = server.post(
        "/api/linkage/frames",
        &json!({"linkage": refined["linkage"], "points": points}),
    );
    assert_eq!(status, 200, "{again}");
    assert_eq!(again["fit_error"].as_f64().unwrap(), back);
    assert_eq!(refined["mechanism"]["type"], "four-bar");
}
