//! The general linkage form of every revolute answer, re-simulated from `linkage` alone
//! (README, "The general linkage form"): it gives the answer's reported fit, its named
//! dimensions, and passes through the task poses as the verification reports.

use std::path::Path;

use kinatlas::kinematics::geom::Point;
use kinatlas::kinematics::linkage::Linkage;
use kinatlas::shape::curve::rms_radius;
use kinatlas::shape::distance::rms_distance;
use serde_json::Value;

use crate::common::{kinatlas, tiny_library};

/// Crank steps per turn of the re-simulation: fine enough that the polyline's own error
/// (its sagitta) is far below the tolerance below.
const SAMPLES: usize = 1 << 15;

/// How closely a re-simulated fit must equal the reported one, in task RMS radii: the
/// reported fit is measured on a polyline of the curve (2048 input steps, long ones
/// subdivided), whose chords lie off the true curve by their sagitta, up to about 1e-5 of
/// the path's size where it turns fastest; the re-simulation is finer still.
const FIT_TOLERANCE: f64 = 1e-5;

fn example(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("library/examples")
        .join(name)
}

fn answer(args: &[&str]) -> Value {
    let dir = tempfile::tempdir().unwrap();
    let mut all: Vec<&str> = args.to_vec();
    all.extend(["--json", "--library", tiny_library().to_str().unwrap()]);
    let out = kinatlas(dir.path(), &all);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn linkage_of(doc: &Value) -> Option<Linkage> {
    let l: Linkage = serde_json::from_value(doc.get("linkage")?.clone()).unwrap();
    l.validate().unwrap();
    Some(l)
}

fn pt(v: &Value) -> Point {
    Point::new(v[0].as_f64().unwrap(), v[1].as_f64().unwrap())
}

fn joint(l: &Linkage, i: usize) -> Point {
    Point::new(l.joints[i][0], l.joints[i][1])
}

/// The traced point's curve over the circuit through the reference.
fn traced(l: &Linkage) -> Vec<Point> {
    let trace = l.circuit(SAMPLES).expect("the reference closes");
    let path = trace.points(l.point);
    // Continuous: no step longer than a few times the mean, except beside a toggle, where
    // the point moves as the square root of the input's distance to it (the trace bisects
    // onto the toggle, so its last step is at most one input step).
    let size = (0..l.joints.len())
        .map(|i| (joint(l, i) - joint(l, 0)).norm())
        .fold(0.0, f64::max);
    let steps: Vec<f64> = path.windows(2).map(|w| (w[1] - w[0]).norm()).collect();
    let mean = steps.iter().sum::<f64>() / steps.len() as f64;
    let toggle = 2.0 * size * (std::f64::consts::TAU / SAMPLES as f64).sqrt();
    let longest = steps.iter().cloned().fold(0.0, f64::max);
    assert!(
        longest <= (20.0 * mean).max(toggle),
        "a jump of {longest} (mean {mean}, toggle allowance {toggle})"
    );
    path
}

/// A four-bar document's named fields as its general form has them.
fn check_four_bar_fields(m: &Value, l: &Linkage) {
    assert_eq!((l.fixed.clone(), l.crank), (vec![0, 1], [0, 2]));
    if l.joints.len() == 4 {
        // A coupler point on A or B is traced on that joint.
        assert_eq!(l.dyads, vec![[3, 2, 1]]);
        assert!(l.point == 2 || l.point == 3);
    } else {
        assert_eq!(l.point, 4);
        assert_eq!(l.dyads, vec![[3, 2, 1], [4, 2, 3]]);
    }
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
    let (a0, b0, a, b) = (joint(l, 0), joint(l, 1), joint(l, 2), joint(l, 3));
    assert!((a0 - pt(&m["ground"][0])).norm() < 1e-12);
    assert!((b0 - pt(&m["ground"][1])).norm() < 1e-12);
    assert!(close((a - a0).norm(), m["crank"].as_f64().unwrap()));
    assert!(close((b - a).norm(), m["coupler"].as_f64().unwrap()));
    assert!(close((b - b0).norm(), m["rocker"].as_f64().unwrap()));
    // The coupler point in the coupler frame (origin A, x-axis toward B).
    let (e, p) = ((b - a) / (b - a).norm(), joint(l, l.point) - a);
    let uv = [p.dot(&e), e.x * p.y - e.y * p.x];
    assert!(close(uv[0], m["coupler_point"][0].as_f64().unwrap()));
    assert!(close(uv[1], m["coupler_point"][1].as_f64().unwrap()));
}

/// A six-bar document's dimensions as its general form has them: the base four-bar's
/// pivots and links, the dyad's links and the traced point's distances on the dyad's link.
fn check_six_bar_fields(m: &Value, l: &Linkage) {
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + b.abs());
    let d = |i: usize, j: usize| (joint(l, i) - joint(l, j)).norm();
    let f = &m["four_bar"];
    let num = |v: &Value| v.as_f64().unwrap();
    let stephenson = m["type"] == "stephenson-iii";
    // Stephenson III: [A0, B0, C0, A, B, C, D, P]; Watt I: [A0, B0, A, B, C, E, D, P].
    let (a, b, c, e) = if stephenson {
        (3, 4, 5, 2)
    } else {
        (2, 3, 4, 5)
    };
    assert_eq!(pt(&f["ground"][0]), joint(l, 0));
    assert_eq!(pt(&f["ground"][1]), joint(l, 1));
    assert!(close(d(0, a), num(&f["crank"])));
    assert!(close(d(a, b), num(&f["coupler"])));
    assert!(close(d(1, b), num(&f["rocker"])));
    let uv = [num(&f["coupler_point"][0]), num(&f["coupler_point"][1])];
    assert!(close(d(a, c), uv[0].hypot(uv[1])));
    assert!(close(d(c, 6), num(&m["link_c"])));
    assert!(close(d(e, 6), num(&m["link_e"])));
    let point = [num(&m["point"][0]), num(&m["point"][1])];
    assert!(close(d(c, 7), point[0].hypot(point[1])));
    if stephenson {
        assert_eq!(pt(&m["anchor"]), joint(l, 2));
    } else {
        let anchor = [num(&m["anchor"][0]), num(&m["anchor"][1])];
        assert!(close(d(1, e), anchor[0].hypot(anchor[1])));
    }
}

/// Closed paths traced by six-bars of the tiny preset's with six-bars, written as CSV:
/// where the top answer is a six-bar (a four-bar that traces the same curve as exactly
/// ranks first, having fewer dimensions), its `linkage`, re-simulated alone, gives the fit
/// it reports, and its named dimensions are the linkage's; of each family's first entries,
/// at least two are answered by six-bars.
#[test]
fn a_six_bar_answer_re_simulated_from_its_linkage_gives_its_reported_fit() {
    use kinatlas::library::atlas::Atlas;
    use kinatlas::library::family::six_bar_of;
    use kinatlas::shape::curve::Curve;
    use num_complex::Complex64;

    let library = crate::common::tiny_six_bar_library();
    let atlas = Atlas::open(library).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for (family, turn) in [("stephenson-iii", 0.7), ("watt-i", -2.0)] {
        let mut six_bars = 0;
        for pick in 0..8u32 {
            let info = atlas
                .info()
                .families
                .iter()
                .find(|f| f.name == family)
                .unwrap()
                .clone();
            let entry = atlas.entries(&[info.first_entry + pick]).pop().unwrap();
            let six_bar = six_bar_of(entry.family.six_bar().unwrap(), &entry.params)
                .unwrap()
                .transformed(Complex64::from_polar(3.0, turn), Complex64::new(5.0, -2.0))
                .unwrap();
            let points = Curve::closed(six_bar.circuit(4096).unwrap().points)
                .unwrap()
                .resample(100)
                .unwrap()
                .points()
                .to_vec();
            let mut text = String::from("x,y\n");
            for p in &points {
                text.push_str(&format!("{},{}\n", p.x, p.y));
            }
            let file = dir.path().join(format!("{family}.csv"));
            std::fs::write(&file, text).unwrap();
            let out = kinatlas(
                dir.path(),
                &[
                    "query",
                    "path",
                    file.to_str().unwrap(),
                    "--closed",
                    "--json",
                    "--library",
                    library.to_str().unwrap(),
                ],
            );
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
            let top = &doc["results"][0];
            let m = &top["mechanism"];
            if m["type"] != "stephenson-iii" && m["type"] != "watt-i" {
                continue;
            }
            six_bars += 1;
            let l = linkage_of(m).expect("a six-bar answer carries its linkage");
            check_six_bar_fields(m, &l);
            let reported = top["fit_error"].as_f64().unwrap();
            let fit = rms_distance(&points, &traced(&l), true) / rms_radius(&points);
            assert!(
                (fit - reported).abs() <= FIT_TOLERANCE,
                "{family}: {fit} re-simulated, {reported} reported"
            );
            assert!(reported <= 3e-3, "{family}: fit {reported}");
        }
        assert!(
            six_bars >= 2,
            "{family}: {six_bars} of 8 answered by six-bars"
        );
    }
}

/// Every four-bar path answer (and each cognate) re-simulated from its `linkage` alone
/// gives the fit the answer reports, on closed, open and rocking-circuit tasks.
#[test]
fn path_answers_re_simulated_from_their_linkage_give_their_reported_fit() {
    let mut checked = 0;
    for task in [
        "table6.2-closed.csv",
        "table6.2-open.csv",
        "table6.4-open.csv",
    ] {
        let file = example(task);
        let points = kinatlas::input::read_path(&file).unwrap();
        let radius = rms_radius(&points);
        let doc = answer(&["query", "path", file.to_str().unwrap(), "-k", "5"]);
        for r in doc["results"].as_array().unwrap() {
            let m = &r["mechanism"];
            let Some(l) = linkage_of(m) else {
                assert_ne!(m["type"], "four-bar", "{task}: a four-bar without linkage");
                continue;
            };
            match m["type"].as_str() {
                Some("four-bar") => check_four_bar_fields(m, &l),
                Some("stephenson-iii" | "watt-i") => check_six_bar_fields(m, &l),
                other => panic!("{task}: a {other:?} with a linkage"),
            }
            let reported = r["fit_error"].as_f64().unwrap();
            for (which, l) in std::iter::once(("itself".to_string(), l)).chain(
                r["cognates"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .enumerate()
                    .map(|(i, c)| {
                        let l = linkage_of(c).expect("a cognate carries its linkage");
                        check_four_bar_fields(c, &l);
                        (format!("cognate {i}"), l)
                    }),
            ) {
                let fit = rms_distance(&points, &traced(&l), true) / radius;
                assert!(
                    (fit - reported).abs() <= FIT_TOLERANCE,
                    "{task} rank {} {which}: {fit} re-simulated, {reported} reported",
                    r["rank"]
                );
                checked += 1;
            }
        }
    }
    assert!(checked >= 15, "{checked} answers checked");
}

/// Motion answers' four-bars and six-bars in the general form: the reference is the
/// configuration at the task's first pose, the link lengths are the mechanism's, and the
/// traced origin passes every task pose no farther than the reported deviation.
#[test]
fn motion_answers_re_simulated_from_their_linkage_follow_the_task() {
    let cases: [(&str, &[&str]); 3] = [
        ("ch7.6-crank-rocker-motion.csv", &["--grid", "40"]),
        // Two circle-guided six-bars here do not assemble at the first pose (the follower
        // dyad cannot close with the pin at its curve's point nearest the task's).
        ("ch10.6-tangent-lines-motion.csv", &["--grid", "30"]),
        (
            "table8.2-control-positions.csv",
            &["--bspline", "100", "--region=-6,-3,6,3", "--grid", "40"],
        ),
    ];
    let (mut four_bars, mut six_bars, mut late_references) = (0, 0, 0);
    for (task, options) in cases {
        let file = example(task);
        let mut args = vec!["query", "motion", file.to_str().unwrap()];
        args.extend(options);
        let doc = answer(&args);
        let poses = kinatlas::input::read_poses(&file).unwrap();
        let bspline = options.contains(&"--bspline").then_some(100);
        let motion = kinatlas::query::task_motion(poses, None, bspline).unwrap();
        let poses = motion.poses();
        assert_eq!(doc["query"]["identified_on"], poses.len(), "{task}");
        let scale = doc["query"]["scale"].as_f64().unwrap();
        for r in doc["results"].as_array().unwrap() {
            let kind = r["type"].as_str().unwrap();
            let m = &r["mechanism"];
            assert!(
                r.get("linkage").is_none(),
                "{task}: the linkage is inside mechanism"
            );
            let Some(l) = linkage_of(m) else {
                // Every four-bar and every six-bar guided on a circle or arc has its form
                // (at the first pose where it assembles); a line-guided one has none.
                let circle_guided = m["guide"].get("center").is_some();
                assert!(
                    kind != "four-bar" && !(kind == "six-bar" && circle_guided),
                    "{task}: a revolute {kind} without linkage"
                );
                continue;
            };
            let origin = |pose: &kinatlas::kinematics::geom::Pose| Point::new(pose.x, pose.y);
            let dimensions_of = |l: &Linkage, pairs: &[[usize; 2]]| -> Vec<f64> {
                pairs
                    .iter()
                    .map(|&[i, j]| (joint(l, i) - joint(l, j)).norm())
                    .collect()
            };
            let expected = match kind {
                "four-bar" => {
                    check_four_bar_fields(m, &l);
                    four_bars += 1;
                    vec![]
                }
                "six-bar" => {
                    assert_eq!(l.fixed, vec![0, 1, 5]);
                    // Traced on `O`, or on `P` or `Q` where the frame's origin is there.
                    let merged = l.joints.len() == 7 && (l.point == 4 || l.point == 6);
                    assert!(l.point == 7 || merged, "{task}: point {}", l.point);
                    check_four_bar_fields(&m["four_bar"], &{
                        let mut inner = l.clone();
                        inner.joints.truncate(5);
                        inner.fixed = vec![0, 1];
                        inner.dyads.truncate(2);
                        inner.point = 4;
                        inner
                    });
                    assert!((joint(&l, 5) - pt(&m["guide"]["center"])).norm() < 1e-12);
                    six_bars += 1;
                    vec![
                        ([5, 6], m["guide"]["radius"].as_f64().unwrap()),
                        ([4, 6], m["coupler"].as_f64().unwrap()),
                    ]
                }
                other => panic!("{task}: a {other} with a linkage"),
            };
            for ([i, j], length) in expected {
                let got = dimensions_of(&l, &[[i, j]])[0];
                assert!((got - length).abs() <= 1e-9 * length, "{task} {kind}");
            }
            let deviation = r["verification"]["position_deviation"].as_f64().unwrap() * scale;
            // The reference is at the first pose, or (where the mechanism does not assemble
            // there) at a later one.
            let first = (joint(&l, l.point) - origin(&poses[0])).norm();
            let nearest = poses
                .iter()
                .map(|pose| (joint(&l, l.point) - origin(pose)).norm())
                .fold(f64::INFINITY, f64::min);
            if r["verification"]["unassembled"] == 0 {
                assert!(first <= deviation + 1e-9 * scale, "{task} {kind}: {first}");
            } else {
                assert!(
                    nearest <= deviation + 1e-9 * scale,
                    "{task} {kind}: {nearest}"
                );
                late_references += usize::from(kind == "six-bar" && first > deviation);
            }
            // A six-bar's verification lets its follower dyad pass from one side to the
            // other where it is stretched straight (a dead centre, where both sides meet),
            // which a trace of one circuit does not follow: its poses are checked at the
            // reference only.
            let followed =
                r["verification"]["unassembled"] == 0 && r["verification"]["branch_changes"] == 0;
            if followed && kind == "four-bar" {
                let path = traced(&l);
                for (k, pose) in poses.iter().enumerate() {
                    let o = origin(pose);
                    let near = path
                        .iter()
                        .map(|p| (p - o).norm())
                        .fold(f64::INFINITY, f64::min);
                    assert!(
                        near <= deviation + 1e-4 * scale,
                        "{task} {kind} rank {}: pose {k} at {near}, deviation {deviation}",
                        r["rank"]
                    );
                }
            }
        }
    }
    assert!(
        four_bars >= 1 && six_bars >= 1,
        "{four_bars} four-bars, {six_bars} six-bars"
    );
    assert!(
        late_references >= 1,
        "no six-bar unassembled at the first pose was given its form at a later one"
    );
}

/// A synthesized four-bar's `linkage` is the design at the start of its input range: its
/// traced point there is the design's, and the trace gives the reported fit.
#[test]
fn synthesized_four_bars_carry_their_linkage() {
    let file = example("table6.2-closed.csv");
    let points = kinatlas::input::read_path(&file).unwrap();
    let doc = answer(&["synth", "fourbar", file.to_str().unwrap()]);
    let results = doc["results"].as_array().unwrap();
    assert!(!results.is_empty());
    for r in results {
        let l = linkage_of(&r["mechanism"]).expect("a synthesized four-bar has a linkage");
        check_four_bar_fields(&r["mechanism"], &l);
        let fit = rms_distance(&points, &traced(&l), true) / rms_radius(&points);
        let reported = r["fit_error"].as_f64().unwrap();
        assert!(
            (fit - reported).abs() <= 1e-3 * reported.max(1e-3),
            "rank {}: {fit} re-simulated, {reported} reported",
            r["rank"]
        );
    }
}
