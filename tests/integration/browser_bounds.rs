//! The design bounds in the page (issue 35): a bound set in the path form is sent as the
//! engine's option, every listed result obeys it, and each result shows which bound it is at
//! the limit of.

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
