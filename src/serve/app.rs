//! The web app's files, embedded in the binary: nothing is fetched at run time.

use axum::extract::Path;
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};

/// Every file of the app: name, content type, content. The ES modules, the style sheet, and
/// the shipped examples (`ex-` and the file name in `library/examples/`).
const FILES: &[(&str, &str, &str)] = &[
    (
        "app.js",
        "text/javascript; charset=utf-8",
        include_str!("app/app.js"),
    ),
    (
        "util.js",
        "text/javascript; charset=utf-8",
        include_str!("app/util.js"),
    ),
    (
        "plot.js",
        "text/javascript; charset=utf-8",
        include_str!("app/plot.js"),
    ),
    (
        "task.js",
        "text/javascript; charset=utf-8",
        include_str!("app/task.js"),
    ),
    (
        "mech.js",
        "text/javascript; charset=utf-8",
        include_str!("app/mech.js"),
    ),
    (
        "edit.js",
        "text/javascript; charset=utf-8",
        include_str!("app/edit.js"),
    ),
    (
        "design.js",
        "text/javascript; charset=utf-8",
        include_str!("app/design.js"),
    ),
    (
        "analysis.js",
        "text/javascript; charset=utf-8",
        include_str!("app/analysis.js"),
    ),
    (
        "project.js",
        "text/javascript; charset=utf-8",
        include_str!("app/project.js"),
    ),
    (
        "path.js",
        "text/javascript; charset=utf-8",
        include_str!("app/path.js"),
    ),
    (
        "motion.js",
        "text/javascript; charset=utf-8",
        include_str!("app/motion.js"),
    ),
    (
        "synth.js",
        "text/javascript; charset=utf-8",
        include_str!("app/synth.js"),
    ),
    (
        "library.js",
        "text/javascript; charset=utf-8",
        include_str!("app/library.js"),
    ),
    (
        "bounds.js",
        "text/javascript; charset=utf-8",
        include_str!("app/bounds.js"),
    ),
    (
        "style.css",
        "text/css; charset=utf-8",
        include_str!("app/style.css"),
    ),
    (
        "ex-table6.2-closed.csv",
        "text/csv; charset=utf-8",
        include_str!("../../library/examples/table6.2-closed.csv"),
    ),
    (
        "ex-table6.2-open.csv",
        "text/csv; charset=utf-8",
        include_str!("../../library/examples/table6.2-open.csv"),
    ),
    (
        "ex-table6.4-open.csv",
        "text/csv; charset=utf-8",
        include_str!("../../library/examples/table6.4-open.csv"),
    ),
    (
        "ex-ch7.6-crank-rocker-motion.csv",
        "text/csv; charset=utf-8",
        include_str!("../../library/examples/ch7.6-crank-rocker-motion.csv"),
    ),
    (
        "ex-table8.2-control-positions.csv",
        "text/csv; charset=utf-8",
        include_str!("../../library/examples/table8.2-control-positions.csv"),
    ),
    (
        "ex-table9.1-control-positions.csv",
        "text/csv; charset=utf-8",
        include_str!("../../library/examples/table9.1-control-positions.csv"),
    ),
    (
        "ex-ch10.6-tangent-lines-motion.csv",
        "text/csv; charset=utf-8",
        include_str!("../../library/examples/ch10.6-tangent-lines-motion.csv"),
    ),
    (
        "ex-ch5-table5.2-positions.csv",
        "text/csv; charset=utf-8",
        include_str!("../../library/examples/ch5-table5.2-positions.csv"),
    ),
    (
        "ex-ch4.4-bezier-gripper.csv",
        "text/csv; charset=utf-8",
        include_str!("../../library/examples/ch4.4-bezier-gripper.csv"),
    ),
];

pub async fn index() -> Response {
    (
        [(header::CONTENT_TYPE, "text/html; charset=utf-8")],
        include_str!("app/index.html"),
    )
        .into_response()
}

pub async fn file(Path(name): Path<String>) -> Response {
    match FILES.iter().find(|(n, _, _)| *n == name) {
        Some((_, kind, text)) => ([(header::CONTENT_TYPE, *kind)], *text).into_response(),
        None => super::error(StatusCode::NOT_FOUND, format!("no such file: /app/{name}")),
    }
}

#[cfg(test)]
mod tests {
    use super::FILES;

    fn served(name: &str) -> bool {
        FILES.iter().any(|(n, _, _)| *n == name)
    }

    /// Every module a module imports, every file the page links and every example the app
    /// offers is one of the embedded files.
    #[test]
    fn every_file_the_app_asks_for_is_embedded() {
        let mut asked = Vec::new();
        for (name, _, text) in FILES.iter().filter(|(n, _, _)| n.ends_with(".js")) {
            for part in text.split("from './").skip(1) {
                let module = part.split('\'').next().unwrap_or_default();
                asked.push((name.to_string(), module.to_string()));
            }
            for part in text.split("file: '").skip(1) {
                let file = part.split('\'').next().unwrap_or_default();
                asked.push((name.to_string(), format!("ex-{file}")));
            }
        }
        let index = include_str!("app/index.html");
        for part in index.split("\"/app/").skip(1) {
            let file = part.split('"').next().unwrap_or_default();
            asked.push(("index.html".to_string(), file.to_string()));
        }
        assert!(asked.len() > 10, "{asked:?}");
        for (by, file) in asked {
            assert!(served(&file), "{by} asks for {file}, which is not in FILES");
        }
    }
}
