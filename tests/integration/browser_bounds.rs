//! The design bounds in the page (issue 35): a bound set in the path or the motion form is
//! sent as the engine's option, every listed result obeys it, and each result shows which
//! bound it is at the limit of.

use serde_json::Value;

use crate::browser::{browser_test, example};

/// Records every path query the page sends and the answer it gets.
const CAPTURE: &str = r#"
window.__calls = [];
const original = window.fetch;
window.fetch = async (route, init) => {
  const response = await original(route, init);
  if (String(route).includes('/api/query/path')) {
    const answer = await response.clone().json();
    window.__calls.push({ body: JSON.parse(init.body), answer });
  }
  return response;
};
"#;

/// The bound: Table 6.2's own four-bar (links 11, 6, 8, 10) has a ratio of 1.83.
const RATIO: f64 = 1.5;

/// Longest link over shortest of a path answer's mechanism, from its dimensions; `None` for
/// the types the bound does not apply to.
fn link_ratio(m: &Value) -> Option<f64> {
    let f = |v: &Value| v.as_f64().expect("a number");
    let links = match m["type"].as_str()? {
        "four-bar" => {
            let [a, b] = [&m["ground"][0], &m["ground"][1]];
            vec![
                (f(&a[0]) - f(&b[0])).hypot(f(&a[1]) - f(&b[1])),
                f(&m["crank"]),
                f(&m["coupler"]),
                f(&m["rocker"]),
            ]
        }
        "trammel" => vec![f(&m["semi_axes"][0]), f(&m["semi_axes"][1])],
        _ => return None,
    };
    let longest = links.iter().cloned().fold(0.0, f64::max);
    let shortest = links.iter().cloned().fold(f64::INFINITY, f64::min);
    Some(longest / shortest)
}

#[test]
fn a_link_ratio_bound_set_in_the_page_holds_for_every_listed_result() {
    browser_test("bounds", async |app| {
        app.open("path").await?;
        app.js(CAPTURE).await?;
        app.find("#path-bounds summary").await?.click().await?;
        app.find("#path-bound-ratio")
            .await?
            .send_keys(RATIO.to_string())
            .await?;
        app.find("#path-file")
            .await?
            .send_keys(example("table6.2-closed.csv"))
            .await?;
        app.wait_for(
            "window.__calls.length && document.querySelector('#path-results tr[data-rank=\"1\"]')",
            "the bounded answer listed",
        )
        .await?;
        app.step("bounded answer");
        let call = app
            .js("return window.__calls[window.__calls.length - 1];")
            .await?;
        // The page sends exactly the engine's option, and no bound it was not given.
        let options = &call["body"]["options"];
        assert_eq!(options["max_link_ratio"], RATIO, "{options}");
        for other in ["pivots_in", "grashof", "min_transmission", "types"] {
            assert!(options.get(other).is_none(), "{other} sent: {options}");
        }
        let results = call["answer"]["results"].as_array().expect("results");
        assert!(!results.is_empty(), "no result within the bound");
        let rows = app
            .js("return [...document.querySelectorAll('#path-results tr[data-rank]')].map((tr) => [tr.dataset.rank, tr.querySelector('td.active-bounds').textContent]);")
            .await?;
        let rows = rows.as_array().expect("rows");
        assert_eq!(rows.len(), results.len(), "every result listed");
        let mut bounded = 0;
        for (r, row) in results.iter().zip(rows) {
            assert_eq!(row[0], r["rank"].to_string(), "{row}");
            if let Some(ratio) = link_ratio(&r["mechanism"]) {
                bounded += 1;
                assert!(
                    ratio <= RATIO * (1.0 + 1e-9),
                    "rank {}: a {} of link ratio {ratio} over the bound {RATIO}",
                    r["rank"],
                    r["mechanism"]["type"]
                );
                let reported = r["design"]["link_ratio"].as_f64().expect("its link ratio");
                assert!(
                    (reported - ratio).abs() <= 1e-9 * ratio,
                    "rank {}",
                    r["rank"]
                );
            }
            // The active bounds the row shows are those the engine reports.
            let active: Vec<&str> = r["design"]["active"]
                .as_array()
                .map(|a| a.iter().filter_map(Value::as_str).collect())
                .unwrap_or_default();
            let shown = row[1].as_str().expect("text");
            if active.contains(&"max_link_ratio") {
                assert!(shown.contains("link ratio"), "rank {}: {shown}", r["rank"]);
                let ratio = r["design"]["link_ratio"].as_f64().expect("its link ratio");
                assert!(ratio >= RATIO * 0.98, "active at {ratio}");
            } else {
                assert!(!shown.contains("link ratio"), "rank {}: {shown}", r["rank"]);
            }
        }
        assert!(bounded > 0, "no listed result has a link ratio to check");
        app.screenshot("bounded").await
    });
}

/// Records every motion query the page sends and the answer it gets.
const MOTION_CAPTURE: &str = r#"
window.__calls = [];
const original = window.fetch;
window.fetch = async (route, init) => {
  const response = await original(route, init);
  if (String(route).includes('/api/query/motion')) {
    const answer = await response.clone().json();
    window.__calls.push({ body: JSON.parse(init.body), answer });
  }
  return response;
};
"#;

/// Longest over shortest link of a four-bar in the general form: its ground, crank and the
/// two links of its first dyad (coupler and rocker).
fn four_bar_linkage_ratio(l: &Value) -> f64 {
    let at = |i: &Value| {
        let p = &l["joints"][i.as_u64().expect("a joint index") as usize];
        (p[0].as_f64().expect("x"), p[1].as_f64().expect("y"))
    };
    let d = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).hypot(a.1 - b.1);
    let dyad = &l["dyads"][0];
    let links = [
        d(at(&l["fixed"][0]), at(&l["fixed"][1])),
        d(at(&l["crank"][0]), at(&l["crank"][1])),
        d(at(&dyad[0]), at(&dyad[1])),
        d(at(&dyad[0]), at(&dyad[2])),
    ];
    let longest = links.iter().cloned().fold(0.0, f64::max);
    let shortest = links.iter().cloned().fold(f64::INFINITY, f64::min);
    longest / shortest
}

/// The link ratios of an answer's results that have one, by rank.
fn ratios(answer: &Value) -> Vec<(u64, f64)> {
    answer["results"]
        .as_array()
        .expect("results")
        .iter()
        .filter_map(|r| Some((r["rank"].as_u64()?, r["design"]["link_ratio"].as_f64()?)))
        .collect()
}

#[test]
fn a_link_ratio_bound_set_in_the_motion_form_holds_for_every_listed_result() {
    browser_test("motion-bounds", async |app| {
        app.open("motion").await?;
        app.js(MOTION_CAPTURE).await?;
        let select = app.find("#motion-example").await?;
        thirtyfour::components::SelectElement::new(&select)
            .await?
            .select_by_value("ch7.6-crank-rocker-motion.csv")
            .await?;
        app.wait_for(
            "window.__calls.length === 1 && document.querySelector('#motion-results tr[data-rank=\"1\"]')",
            "the unbounded answers",
        )
        .await?;
        let free = app.js("return window.__calls[0].answer;").await?;
        // A bound just above the best four-bar's link ratio, which some answers are over.
        let all: Vec<f64> = ratios(&free).into_iter().map(|(_, r)| r).collect();
        let four_bar = free["results"]
            .as_array()
            .expect("results")
            .iter()
            .find(|r| r["type"] == "four-bar")
            .and_then(|r| r["design"]["link_ratio"].as_f64())
            .expect("a four-bar with a link ratio among the answers");
        let bound = four_bar * (1.0 + 1e-6);
        assert!(
            all.iter().any(|&r| r > bound),
            "no answer is over {bound}: {all:?}"
        );
        // The form's foot is under the window's lower edge: opened, typed and run by script.
        app.js(&format!(
            "document.querySelector('#motion-bounds').open = true;
             document.querySelector('#motion-bound-ratio').value = '{bound}';
             document.querySelector('#motion-run').click();"
        ))
        .await?;
        app.wait_for(
            "window.__calls.length === 2 && document.querySelector('#motion-results tr[data-rank=\"1\"]')",
            "the bounded answers listed",
        )
        .await?;
        app.step("bounded motion answers");
        let call = app.js("return window.__calls[1];").await?;
        let options = &call["body"]["options"];
        assert_eq!(options["max_link_ratio"].as_f64(), Some(bound), "{options}");
        for other in ["pivots_in", "grashof", "min_transmission", "types"] {
            assert!(options.get(other).is_none(), "{other} sent: {options}");
        }
        let answer = &call["answer"];
        let results = answer["results"].as_array().expect("results");
        assert!(!results.is_empty(), "no motion result within the bound");
        let rows = app
            .js("return [...document.querySelectorAll('#motion-results tr[data-rank]')].map((tr) => [tr.dataset.rank, tr.querySelector('td.active-bounds').textContent]);")
            .await?;
        let rows = rows.as_array().expect("rows");
        assert_eq!(rows.len(), results.len(), "every result listed");
        let mut checked = 0;
        for (r, row) in results.iter().zip(rows) {
            assert_eq!(row[0], r["rank"].to_string(), "{row}");
            let Some(ratio) = r["design"]["link_ratio"].as_f64() else {
                continue;
            };
            assert!(
                ratio <= bound * (1.0 + 1e-9),
                "rank {}: a {} of link ratio {ratio} over the bound {bound}",
                r["rank"],
                r["type"]
            );
            if r["type"] == "four-bar" {
                let linkage = &r["mechanism"]["linkage"];
                assert!(linkage.is_object(), "rank {}: no linkage", r["rank"]);
                let own = four_bar_linkage_ratio(linkage);
                assert!(
                    (own - ratio).abs() <= 1e-6 * ratio,
                    "rank {}: its linkage's ratio {own}, reported {ratio}",
                    r["rank"]
                );
                checked += 1;
            }
            let active = r["design"]["active"]
                .as_array()
                .is_some_and(|a| a.iter().any(|x| x == "max_link_ratio"));
            let shown = row[1].as_str().expect("text");
            assert_eq!(
                shown.contains("link ratio"),
                active,
                "rank {}: {shown}",
                r["rank"]
            );
        }
        assert!(
            checked > 0,
            "no listed four-bar to check against its linkage"
        );
        app.screenshot("bounded").await
    });
}
