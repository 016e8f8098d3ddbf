//! The OpenAPI document, derived by utoipa from the real handlers and request/response types.
//! It is committed at `openapi/openapi.json`; a test fails when the code generates another one.

use utoipa::OpenApi;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::routes::{health, maps, plan};
use super::state::AppState;

#[derive(OpenApi)]
#[openapi(
    info(
        title = "fleetplan",
        description = "Collision-free route planning for fleets of mobile robots in 2D polygonal \
                       workspaces: MRPP (visibility graph), CA and OCA (central-baseline reduced graphs), \
                       coordinated by sequential space-time reservations. Errors are RFC 9457 \
                       application/problem+json documents."
    ),
    tags(
        (name = "planning", description = "Plan fleets and compare the algorithms"),
        (name = "maps", description = "Register maps so requests can refer to them by id"),
        (name = "operations", description = "Health, readiness and metrics"),
    )
)]
struct ApiDoc;

/// The documented API routes (everything but the documentation itself).
pub fn api_router() -> OpenApiRouter<AppState> {
    OpenApiRouter::with_openapi(ApiDoc::openapi())
        .routes(routes!(plan::plan))
        .routes(routes!(plan::compare))
        .routes(routes!(maps::register_map))
        .routes(routes!(maps::get_map))
        .routes(routes!(maps::get_graph))
        .routes(routes!(health::healthz))
        .routes(routes!(health::readyz))
        .routes(routes!(health::metrics))
}

/// The OpenAPI document as pretty-printed JSON with a trailing newline.
pub fn openapi_json() -> String {
    let (_, document) = api_router().split_for_parts();
    let mut text = document.to_pretty_json().unwrap_or_else(|_| "{}".to_owned());
    text.push('\n');
    text
}
