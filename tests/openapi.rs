//! The OpenAPI document says what the server enforces: its numeric bounds are the validation's
//! (a value at a bound is accepted, one step beyond it refused, naming the field), generic
//! instances refer to their value's schema, the request examples are valid and accepted, and
//! the links lead to operations that exist.

#[allow(dead_code)] // shared with tests/api.rs, which uses all of it
mod api_support;

use api_support::{committed_openapi, component_validator, config, Server};
use fleetplan::sample_maps::paper_scenario;
use fleetplan::validate::validate_scenario;
use fleetplan::Scenario;
use serde_json::{json, Value};

fn document() -> Value {
    serde_json::from_str(committed_openapi()).unwrap()
}

fn schema(name: &str) -> Value {
    document()["components"]["schemas"][name].clone()
}

fn next_up(value: f64) -> f64 {
    if value == 0.0 {
        f64::from_bits(1)
    } else if value > 0.0 {
        f64::from_bits(value.to_bits() + 1)
    } else {
        f64::from_bits(value.to_bits() - 1)
    }
}

fn next_down(value: f64) -> f64 {
    -next_up(-value)
}

/// The validation outcome of the paper scenario (coordination `none`, so that huge radii do not
/// trip the spacing rule) with `pointer` set to `value`: `Ok` or the dotted field of the error.
fn validate_with(pointer: &str, value: Value) -> Result<(), String> {
    let mut document = serde_json::to_value(paper_scenario()).unwrap();
    document["parameters"]["coordination"] = json!("none");
    let (parent, key) = pointer.rsplit_once('/').unwrap();
    let parent = document.pointer_mut(parent).unwrap();
    match parent {
        Value::Array(items) => items[key.parse::<usize>().unwrap()] = value,
        _ => parent[key] = value,
    }
    let scenario: Scenario = serde_json::from_value(document).map_err(|error| format!("serde: {error}"))?;
    validate_scenario(&scenario).map_err(|error| error.field.to_string())
}

/// Checks every bound that `properties` documents against the validation: at the bound (or just
/// inside an exclusive one) accepted, just beyond it refused at `field`.
fn check_bounds(
    properties: &Value,
    pointer_of: impl Fn(&str) -> String,
    field_of: impl Fn(&str) -> String,
) -> usize {
    let mut checked = 0;
    for (key, property) in properties.as_object().unwrap() {
        let integer = property["type"] == "integer";
        let pointer = pointer_of(key);
        let field = field_of(key);
        let number = |value: f64| {
            if integer {
                json!(value as i64)
            } else {
                json!(value)
            }
        };
        let step_up = |value: f64| if integer { value + 1.0 } else { next_up(value) };
        let step_down = |value: f64| if integer { value - 1.0 } else { next_down(value) };
        let mut expect = |value: f64, accepted: bool| {
            let outcome = validate_with(&pointer, number(value));
            if accepted {
                assert_eq!(outcome, Ok(()), "{field} = {value} is valid by the schema");
            } else if integer && value < 0.0 {
                assert!(outcome.unwrap_err().starts_with("serde"), "{field} = {value}");
            } else {
                assert_eq!(
                    outcome,
                    Err(field.clone()),
                    "{field} = {value} is invalid by the schema"
                );
            }
            checked += 1;
        };
        if let Some(minimum) = property["minimum"].as_f64() {
            expect(minimum, true);
            expect(step_down(minimum), false);
        }
        if let Some(minimum) = property["exclusiveMinimum"].as_f64() {
            expect(minimum, false);
            expect(step_up(minimum), true);
        }
        if let Some(maximum) = property["maximum"].as_f64() {
            expect(maximum, true);
            expect(step_up(maximum), false);
        }
    }
    checked
}

#[test]
fn the_parameters_bounds_are_the_validations() {
    let checked = check_bounds(
        &schema("Parameters")["properties"],
        |key| format!("/parameters/{key}"),
        |key| format!("parameters.{key}"),
    );
    assert!(checked >= 40, "only {checked} bounds checked");
}

#[test]
fn the_robots_bounds_are_the_validations() {
    let checked = check_bounds(
        &schema("Robot")["properties"],
        |key| format!("/robots/0/{key}"),
        |key| format!("robots[0].{key}"),
    );
    assert!(checked >= 7, "only {checked} bounds checked");
}

#[test]
fn points_are_two_coordinates_in_the_supported_range() {
    let point = schema("Point");
    assert_eq!(
        (point["minItems"].as_u64(), point["maxItems"].as_u64()),
        (Some(2), Some(2))
    );
    let limit = fleetplan::validate::MAX_COORDINATE;
    assert_eq!(point["items"]["minimum"].as_f64(), Some(-limit));
    assert_eq!(point["items"]["maximum"].as_f64(), Some(limit));
    assert_eq!(
        validate_with("/workspace/bounds/max", json!([10.0, limit])),
        Ok(())
    );
    assert_eq!(
        validate_with("/workspace/bounds/max", json!([10.0, next_up(limit)])),
        Err("workspace.bounds.max".to_owned())
    );
    assert_eq!(
        validate_with("/workspace/bounds/min", json!([-limit, 0.0])),
        Ok(())
    );
    assert!(validate_with("/robots/0/start", json!([0.5, 0.5, 0.5])).is_err());
    let validator = component_validator("Point");
    assert!(validator.is_valid(&json!([1.0, 2.0])));
    assert!(!validator.is_valid(&json!([1.0])));
    assert!(!validator.is_valid(&json!([1.0, 2.0, 3.0])));
}

#[test]
fn ids_and_names_must_have_a_visible_character_as_validation_requires() {
    let obstacle = component_validator("Obstacle");
    let square = json!([[1.0, 1.0], [2.0, 1.0], [2.0, 2.0]]);
    for (id, valid) in [
        ("O1", true),
        (" x ", true),
        ("", false),
        (" ", false),
        ("\u{3000}\t\u{85}", false),
        ("\u{a0}x\u{3000}", true),
        ("a\u{0}b", false),
        ("R1\u{1b}[31m", false),
        ("x\u{9f}", false),
        ("line\nbreak", false),
    ] {
        assert_eq!(
            obstacle.is_valid(&json!({"id": id, "vertices": square})),
            valid,
            "obstacle id {id:?}"
        );
        assert_eq!(
            validate_with("/workspace/obstacles/0/id", json!(id)).is_ok(),
            valid,
            "obstacle id {id:?}"
        );
    }
    assert!(!obstacle.is_valid(&json!({"id": "O", "vertices": [[1.0, 1.0], [2.0, 1.0]]})));
    let robot = |id: String| json!({"id": id, "start": [0.0, 0.0], "goal": [1.0, 1.0]});
    assert!(component_validator("Robot").is_valid(&robot("r".repeat(200))));
    assert!(!component_validator("Robot").is_valid(&robot("r".repeat(201))));
    let fleet = &schema("ReservationRequest")["properties"]["fleet"];
    assert_eq!(
        (fleet["minLength"].as_u64(), fleet["maxLength"].as_u64()),
        (Some(1), Some(200))
    );
}

#[test]
fn generic_instances_refer_to_their_values_schema() {
    for (name, value) in [
        ("PerAlgorithm_PlanResult", "PlanResult"),
        ("PerAlgorithm_RobotStatus", "RobotStatus"),
        ("PerAlgorithm_GraphSize", "GraphSize"),
        ("PerAlgorithm_ComputationTime", "ComputationTime"),
    ] {
        let schema = schema(name);
        for algorithm in ["mrpp", "ca", "oca"] {
            assert_eq!(
                schema["properties"][algorithm]["$ref"],
                format!("#/components/schemas/{value}"),
                "{name}.{algorithm}"
            );
        }
    }
}

#[test]
fn the_idempotency_key_header_is_a_plain_optional_string() {
    let document = document();
    let parameters = document["paths"]["/v1/maps/{map_id}/reservations"]["post"]["parameters"]
        .as_array()
        .unwrap();
    let header = parameters
        .iter()
        .find(|parameter| parameter["name"] == "Idempotency-Key")
        .unwrap();
    assert_eq!(header["in"], "header");
    assert_eq!(header["required"], false);
    assert_eq!(header["schema"]["type"], "string");
    assert_eq!(header["schema"]["maxLength"], 200);
}

#[test]
fn registering_a_map_documents_the_optional_key() {
    let document = document();
    assert_eq!(
        document["paths"]["/v1/maps"]["post"]["security"],
        json!([{}, {"api_key": []}])
    );
}

#[test]
fn every_link_leads_to_an_operation_with_that_parameter() {
    let document = document();
    let mut operations = std::collections::HashMap::new();
    for item in document["paths"].as_object().unwrap().values() {
        for operation in item.as_object().unwrap().values() {
            operations.insert(
                operation["operationId"].as_str().unwrap().to_owned(),
                operation.clone(),
            );
        }
    }
    let mut links = Vec::new();
    for (path, item) in document["paths"].as_object().unwrap() {
        for operation in item.as_object().unwrap().values() {
            for (status, response) in operation["responses"].as_object().unwrap() {
                for (name, link) in response["links"].as_object().into_iter().flatten() {
                    let target = &operations[link["operationId"].as_str().unwrap()];
                    for parameter in link["parameters"]
                        .as_object()
                        .into_iter()
                        .flatten()
                        .map(|(key, _)| key)
                    {
                        assert!(
                            target["parameters"]
                                .as_array()
                                .unwrap()
                                .iter()
                                .any(|documented| documented["name"] == *parameter),
                            "{path} {status} link {name}: no parameter {parameter}"
                        );
                    }
                    links.push(format!(
                        "{path} {status} {}",
                        link["operationId"].as_str().unwrap()
                    ));
                }
            }
        }
    }
    for expected in [
        "/v1/maps 201 get_map",
        "/v1/maps 201 get_graph",
        "/v1/maps 201 plan",
        "/v1/maps 201 compare",
        "/v1/maps 201 create_reservation",
        "/v1/maps 201 list_reservations",
        "/v1/maps/{map_id}/reservations 201 get_reservation",
        "/v1/maps/{map_id}/reservations 201 cancel_reservation",
        "/v1/maps/{map_id}/reservations 201 complete_reservation",
    ] {
        assert!(
            links.iter().any(|link| link == expected),
            "missing link {expected}: {links:?}"
        );
    }
}

/// The request example of `path`'s POST, checked against the documented request schema.
fn request_example(path: &str) -> Value {
    let document = document();
    let media = &document["paths"][path]["post"]["requestBody"]["content"]["application/json"];
    let example = media["example"].clone();
    assert!(example.is_object(), "{path} has no request example");
    let validator = api_support::validator(&media["schema"]);
    assert!(
        validator.is_valid(&example),
        "{path}: the example does not match its schema"
    );
    example
}

#[tokio::test]
async fn the_request_examples_are_accepted() {
    let server = Server::start(config(|_| {})).await;
    let map = server
        .post_json("/v1/maps", "/v1/maps", &request_example("/v1/maps"))
        .await;
    assert_eq!(map.status, 201, "{}", map.text);
    let map_id = map.json["map_id"].as_str().unwrap().to_owned();
    for path in ["/v1/plan", "/v1/compare"] {
        let reply = server.post_json(path, path, &request_example(path)).await;
        assert_eq!(reply.status, 200, "{path}: {}", reply.text);
    }
    let template = "/v1/maps/{map_id}/reservations";
    let reply = server
        .post_json(
            template,
            &format!("/v1/maps/{map_id}/reservations"),
            &request_example(template),
        )
        .await;
    assert_eq!(reply.status, 201, "{}", reply.text);
    assert_eq!(reply.json["status"], "active");
}

#[test]
fn candidate_waypoints_are_always_written() {
    let scenario = Scenario {
        algorithm: fleetplan::scenario::Algorithm::Mrpp,
        ..paper_scenario()
    };
    let result = fleetplan::planner::plan(&scenario).unwrap();
    let document = serde_json::to_value(&result).unwrap();
    for robot in document["robots"].as_array().unwrap() {
        assert_eq!(robot["candidate_waypoints"], json!([]), "MRPP has no candidates");
    }
    let required = schema("RobotPlan")["required"].clone();
    assert!(required
        .as_array()
        .unwrap()
        .contains(&json!("candidate_waypoints")));
}

#[test]
fn integers_may_be_written_with_a_zero_fraction_as_json_schema_allows() {
    let parameters: fleetplan::scenario::Parameters =
        serde_json::from_value(json!({"arc_segments": 16.0, "max_expansions": 1e3})).unwrap();
    assert_eq!((parameters.arc_segments, parameters.max_expansions), (16, 1000));
    for bad in [json!(16.5), json!(-1), json!(4294967296.0), json!("16")] {
        let error = serde_json::from_value::<fleetplan::scenario::Parameters>(json!({"arc_segments": bad}));
        assert!(error.is_err(), "arc_segments {bad} was accepted");
    }
}
