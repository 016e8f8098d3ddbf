//! The browser workbench (`/`, `/workbench`, `/workbench/`): plain ES modules and CSS embedded in the binary
//! (assets/workbench) and the example scenarios (examples/*.json), each served at its own path
//! with its content type. Nothing is fetched from the network; the page talks only to the public
//! API. Like the Swagger UI at `/docs`, these pages are not API operations and are not in the
//! OpenAPI document; they need no API key and do not take a planning slot.

use axum::http::header;
use axum::response::IntoResponse;
use axum::routing::get;
use axum::Router;

use crate::api::state::AppState;

/// One embedded file of the workbench.
#[derive(Debug, Clone, Copy)]
pub struct Asset {
    /// Where it is served.
    pub path: &'static str,
    pub content_type: &'static str,
    pub body: &'static [u8],
}

const HTML: &str = "text/html; charset=utf-8";
const JAVASCRIPT: &str = "text/javascript; charset=utf-8";
const CSS: &str = "text/css; charset=utf-8";
const JSON: &str = "application/json";
const SVG: &str = "image/svg+xml";

/// The page itself, served at `/`, `/workbench` and `/workbench/`.
pub const INDEX: Asset = Asset {
    path: "/workbench",
    content_type: HTML,
    body: include_bytes!("../../../assets/workbench/index.html"),
};

macro_rules! asset {
    ($name:literal, $content_type:expr) => {
        Asset {
            path: concat!("/workbench/", $name),
            content_type: $content_type,
            body: include_bytes!(concat!("../../../assets/workbench/", $name)),
        }
    };
}

/// Every file of the workbench but the page, and the examples it loads.
pub const ASSETS: &[Asset] = &[
    asset!("style.css", CSS),
    asset!("favicon.svg", SVG),
    asset!("app.js", JAVASCRIPT),
    asset!("api.js", JAVASCRIPT),
    asset!("model.js", JAVASCRIPT),
    asset!("map.js", JAVASCRIPT),
    asset!("editor.js", JAVASCRIPT),
    asset!("params.js", JAVASCRIPT),
    asset!("results.js", JAVASCRIPT),
    asset!("playback.js", JAVASCRIPT),
    asset!("chart.js", JAVASCRIPT),
    asset!("dom.js", JAVASCRIPT),
    asset!("reservations.js", JAVASCRIPT),
    Asset {
        path: "/workbench/examples/paper.json",
        content_type: JSON,
        body: include_bytes!("../../../examples/paper.json"),
    },
    Asset {
        path: "/workbench/examples/warehouse-500.json",
        content_type: JSON,
        body: include_bytes!("../../../examples/warehouse-500.json"),
    },
];

/// Where the page is served.
pub const PAGE_PATHS: [&str; 3] = ["/", "/workbench", "/workbench/"];

/// The workbench's routes: the page at each of [`PAGE_PATHS`], each asset at its path.
pub fn router() -> Router<AppState> {
    let router = PAGE_PATHS.iter().fold(Router::new(), |router, &path| {
        router.route(path, get(|| serve(INDEX)))
    });
    ASSETS.iter().fold(router, |router, &asset| {
        router.route(asset.path, get(move || serve(asset)))
    })
}

/// `asset` with its content type; revalidated on each load so a new binary's files are used.
async fn serve(asset: Asset) -> impl IntoResponse {
    (
        [
            (header::CONTENT_TYPE, asset.content_type),
            (header::CACHE_CONTROL, "no-cache"),
            (header::X_CONTENT_TYPE_OPTIONS, "nosniff"),
        ],
        asset.body,
    )
}
