//! The OpenAPI document, derived by utoipa from the real handlers and request/response types.
//! It is committed at `openapi/openapi.json`; a test fails when the code generates another one.

use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::{Modify, OpenApi};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::routes::{health, maps, plan, reservations};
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
        (name = "reservations", description = "The fleet manager's schedule: reserve one robot at a time \
                                               against every active reservation of the map"),
        (name = "operations", description = "Health, readiness and metrics"),
    ),
    modifiers(&ApiKeyScheme)
)]
struct ApiDoc;

/// The `api_key` security scheme: `Authorization: Bearer <key>`, required by the reservation
/// endpoints when the server has keys configured.
struct ApiKeyScheme;

impl Modify for ApiKeyScheme {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        let components = openapi.components.get_or_insert_with(Default::default);
        components.add_security_scheme(
            "api_key",
            SecurityScheme::Http(
                HttpBuilder::new()
                    .scheme(HttpAuthScheme::Bearer)
                    .description(Some("A fleet's API key (FLEETPLAN_API_KEYS or --api-keys-file)"))
                    .build(),
            ),
        );
    }
}

/// The documented API routes (everything but the documentation itself).
pub fn api_router() -> OpenApiRouter<AppState> {
    OpenApiRouter::with_openapi(ApiDoc::openapi())
        .routes(routes!(plan::plan))
        .routes(routes!(plan::compare))
        .routes(routes!(maps::register_map))
        .routes(routes!(maps::get_map))
        .routes(routes!(maps::get_graph))
        .routes(routes!(
            reservations::create_reservation,
            reservations::list_reservations
        ))
        .routes(routes!(
            reservations::get_reservation,
            reservations::cancel_reservation
        ))
        .routes(routes!(reservations::complete_reservation))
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
