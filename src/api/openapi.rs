//! The OpenAPI document, derived by utoipa from the real handlers and request/response types.
//! It is committed at `openapi/openapi.json`; a test fails when the code generates another one.

use serde_json::{json, Value};
use utoipa::openapi::link::LinkBuilder;
use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::{Modify, OpenApi};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::routes::{events, health, maps, plan, reservations};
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
    components(schemas(crate::api::reservation_types::ScheduleEventDocument)),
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
        .routes(routes!(reservations::report_progress))
        .routes(routes!(events::map_events))
        .routes(routes!(health::healthz))
        .routes(routes!(health::readyz))
        .routes(routes!(health::metrics))
}

/// The whole OpenAPI document: the routes' own answers plus the ones every operation can give.
pub fn openapi_document() -> utoipa::openapi::OpenApi {
    let (_, mut document) = api_router().split_for_parts();
    add_common_responses(&mut document);
    add_links(&mut document);
    add_request_examples(&mut document);
    document
}

/// A small map: a 10 m × 9 m floor with one square obstacle in the middle.
fn example_workspace() -> Value {
    json!({
        "bounds": {"min": [0.0, 0.0], "max": [10.0, 9.0]},
        "obstacles": [{"id": "O1", "vertices": [[4.0, 3.0], [6.0, 3.0], [6.0, 6.0], [4.0, 6.0]]}]
    })
}

/// A robot that can cross [`example_workspace`] around its obstacle.
fn example_robot(id: &str, start: [f64; 2], goal: [f64; 2]) -> Value {
    json!({"id": id, "start": start, "goal": goal, "radius": 0.2, "speed": 1.0})
}

/// Request examples that the server accepts, for the operations with a body (the reservation
/// one needs a registered map, so it fits any map containing the points).
fn add_request_examples(document: &mut utoipa::openapi::OpenApi) {
    let plan = json!({
        "workspace": example_workspace(),
        "robots": [
            example_robot("R1", [1.0, 4.0], [9.0, 5.0]),
            example_robot("R2", [9.0, 1.0], [1.0, 8.0])
        ],
        "algorithm": "mrpp",
        "parameters": {"coordination": "reservations"},
        "deadline_ms": 2000
    });
    let reservation = json!({
        "fleet": "alpha",
        "robot": example_robot("R1", [1.0, 4.0], [9.0, 5.0]),
        "algorithm": "mrpp",
        "hold_at_goal": 30.0,
        "horizon": 600.0,
        "deadline_ms": 2000
    });
    let examples = [
        ("/v1/maps", example_workspace()),
        ("/v1/plan", plan.clone()),
        ("/v1/compare", plan),
        ("/v1/maps/{map_id}/reservations", reservation),
    ];
    for (path, example) in examples {
        let body = document
            .paths
            .paths
            .get_mut(path)
            .and_then(|item| item.post.as_mut())
            .and_then(|operation| operation.request_body.as_mut());
        if let Some(content) = body.and_then(|body| body.content.get_mut("application/json")) {
            content.example = Some(example);
        }
    }
}

/// OpenAPI links: from a registered map to what can be done with its id, and from a new
/// reservation to reading, cancelling and completing it.
fn add_links(document: &mut utoipa::openapi::OpenApi) {
    let map_id = "$response.body#/map_id";
    let by_map_id = |operation: &str, description: &str| {
        LinkBuilder::new()
            .operation_id(operation)
            .parameter("map_id", map_id)
            .description(description)
            .build()
    };
    let map_links = || {
        [
            ("GetMap", by_map_id("get_map", "The registered map")),
            ("GetGraph", by_map_id("get_graph", "Its roadmap")),
            (
                "CreateReservation",
                by_map_id("create_reservation", "Reserve a robot's route on it"),
            ),
            (
                "ListReservations",
                by_map_id("list_reservations", "Its active reservations"),
            ),
            (
                "Plan",
                LinkBuilder::new()
                    .operation_id("plan")
                    .request_body(Some(json!({"map_id": map_id})))
                    .description("Plan a fleet on it (map_id instead of workspace)")
                    .build(),
            ),
            (
                "Compare",
                LinkBuilder::new()
                    .operation_id("compare")
                    .request_body(Some(json!({"map_id": map_id})))
                    .description("Compare the planners on it")
                    .build(),
            ),
        ]
    };
    let reservation_id = "$response.body#/id";
    let by_reservation_id = |operation: &str, description: &str| {
        LinkBuilder::new()
            .operation_id(operation)
            .parameter("reservation_id", reservation_id)
            .description(description)
            .build()
    };
    let reservation_links = || {
        [
            (
                "GetReservation",
                by_reservation_id("get_reservation", "The reservation"),
            ),
            (
                "CancelReservation",
                by_reservation_id("cancel_reservation", "Cancel it"),
            ),
            (
                "CompleteReservation",
                by_reservation_id("complete_reservation", "Complete it"),
            ),
            (
                "ReportProgress",
                by_reservation_id("report_progress", "Report the robot's progress"),
            ),
        ]
    };
    let responses = [
        ("/v1/maps", "201", map_links().to_vec()),
        ("/v1/maps", "200", map_links().to_vec()),
        (
            "/v1/maps/{map_id}/reservations",
            "201",
            reservation_links().to_vec(),
        ),
    ];
    for (path, status, links) in responses {
        let response = document
            .paths
            .paths
            .get_mut(path)
            .and_then(|item| item.post.as_mut())
            .and_then(|operation| operation.responses.responses.get_mut(status));
        if let Some(utoipa::openapi::RefOr::T(response)) = response {
            for (name, link) in links {
                response.links.insert(name.to_owned(), link.into());
            }
        }
    }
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
    spell_link_fields(&text)
}

/// utoipa 5.5 writes a link's fields in snake case (`operation_id`, `request_body`,
/// `operation_ref`); OpenAPI spells them in camel case, and no other key of the document has
/// these names.
fn spell_link_fields(text: &str) -> String {
    text.replace("\"operation_id\": ", "\"operationId\": ")
        .replace("\"operation_ref\": ", "\"operationRef\": ")
        .replace("\"request_body\": ", "\"requestBody\": ")
}
