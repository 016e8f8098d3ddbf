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
                       application/problem+json documents; besides the answers each operation lists, \
                       an unknown path answers 404, a method a path does not list 405, and an internal \
                       failure 500, all as problem documents."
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

/// The whole OpenAPI document: the routes' own answers plus the ones every operation can give.
pub fn openapi_document() -> utoipa::openapi::OpenApi {
    let (_, mut document) = api_router().split_for_parts();
    add_common_responses(&mut document);
    document
}

/// Adds to every operation the answer the layers can give on any route: 500 (a handler panicked
/// or failed inside; details are logged, not returned). A 405 belongs to the methods a path does
/// not list, so it has no operation to sit on: the document's description states it.
fn add_common_responses(document: &mut utoipa::openapi::OpenApi) {
    use utoipa::openapi::{ContentBuilder, Ref, ResponseBuilder};
    let problem = |description: &str| {
        ResponseBuilder::new()
            .description(description)
            .content(
                "application/problem+json",
                ContentBuilder::new()
                    .schema(Some(Ref::from_schema_name("Problem")))
                    .build(),
            )
            .build()
    };
    for item in document.paths.paths.values_mut() {
        let operations = [
            &mut item.get,
            &mut item.put,
            &mut item.post,
            &mut item.delete,
            &mut item.patch,
        ];
        for operation in operations.into_iter().flatten() {
            let responses = &mut operation.responses.responses;
            responses
                .entry("500".to_owned())
                .or_insert_with(|| problem("Internal error (logged; no details are returned)").into());
        }
    }
}

/// The OpenAPI document as pretty-printed JSON with a trailing newline.
pub fn openapi_json() -> String {
    let document = openapi_document();
    let mut text = document.to_pretty_json().unwrap_or_else(|_| "{}".to_owned());
    text.push('\n');
    text
}
