//! The page's files, served from the binary (no network at run time): the
//! page itself, its scripts and the vendored uPlot (assets/vendor/README.md
//! has its version, licence and checksum).

use axum::Router;
use axum::http::header;
use axum::response::{Html, IntoResponse};
use axum::routing::get;

/// The page.
pub const PAGE: &str = include_str!("page.html");

/// The files under `/static/`: name, content type, text.
const FILES: [(&str, &str, &str); 8] = [
    ("api.js", JAVASCRIPT, include_str!("api.js")),
    ("app.js", JAVASCRIPT, include_str!("app.js")),
    ("builder.js", JAVASCRIPT, include_str!("builder.js")),
    ("identify.js", JAVASCRIPT, include_str!("identify.js")),
    ("plots.js", JAVASCRIPT, include_str!("plots.js")),
    ("reports.js", JAVASCRIPT, include_str!("reports.js")),
    (
        "uPlot.iife.min.js",
        JAVASCRIPT,
        include_str!("../assets/vendor/uplot/uPlot.iife.min.js"),
    ),
    (
        "uPlot.min.css",
        "text/css; charset=utf-8",
        include_str!("../assets/vendor/uplot/uPlot.min.css"),
    ),
];

const JAVASCRIPT: &str = "text/javascript; charset=utf-8";

/// `/` and every file of [`FILES`] at `/static/NAME`.
pub fn routes<S: Clone + Send + Sync + 'static>() -> Router<S> {
    FILES.iter().fold(
        Router::new().route("/", get(|| async { Html(PAGE) })),
        |router, &(name, content_type, text)| {
            router.route(
                &format!("/static/{name}"),
                get(move || async move { ([(header::CONTENT_TYPE, content_type)], text).into_response() }),
            )
        },
    )
}
