//! Reading JSON documents (scenarios on the command line, request bodies in the service):
//! decoding errors name the field they occurred in.

use serde::de::DeserializeOwned;
use serde_path_to_error::Segment;

use crate::error::{FieldPath, FieldSegment, InvalidInput};
use crate::scenario::Scenario;

/// Decodes a scenario document. A syntax or type error is reported as an [`InvalidInput`] whose
/// field is the path reached in the document, e.g. `robots[0].speed: invalid type: string "fast",
/// expected f64 at line 7 column 24`. Only the shape is checked here; the geometric and range
/// rules are the planner's validation.
pub fn parse_scenario(text: &str) -> Result<Scenario, InvalidInput> {
    parse_document(text.as_bytes())
}

/// Decodes any JSON document, reporting a syntax or type error with the path reached in it (as
/// [`parse_scenario`] does); trailing data after the document is an error too.
pub fn parse_document<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, InvalidInput> {
    let mut deserializer = serde_json::Deserializer::from_slice(bytes);
    let document: T = serde_path_to_error::deserialize(&mut deserializer).map_err(|error| {
        let field = field_path(error.path());
        InvalidInput::new(field, error.into_inner().to_string())
    })?;
    deserializer
        .end()
        .map_err(|error| InvalidInput::new(FieldPath::root(), error.to_string()))?;
    Ok(document)
}

fn field_path(path: &serde_path_to_error::Path) -> FieldPath {
    FieldPath(
        path.iter()
            .map(|segment| match segment {
                Segment::Seq { index } => FieldSegment::Index(*index),
                Segment::Map { key } => FieldSegment::Key(key.clone()),
                Segment::Enum { variant } => FieldSegment::Key(variant.clone()),
                Segment::Unknown => FieldSegment::Key("?".to_owned()),
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Algorithm;

    const MINIMAL: &str = r#"{
        "workspace": {"bounds": {"min": [0.0, 0.0], "max": [10.0, 9.0]}},
        "robots": [{"id": "R1", "start": [0.5, 0.5], "goal": [9.5, 8.5]}]
    }"#;

    #[test]
    fn minimal_document_takes_the_defaults() {
        let scenario = parse_scenario(MINIMAL).unwrap();
        assert_eq!(scenario.algorithm, Algorithm::Mrpp);
        assert_eq!(scenario.robots[0].speed, 1.0);
        assert_eq!(scenario.robots[0].radius, 0.0);
        assert!(scenario.workspace.obstacles.is_empty());
        assert_eq!(scenario.parameters.arc_segments, 32);
    }

    #[test]
    fn type_error_names_the_field_path() {
        let text = MINIMAL.replace(r#""goal": [9.5, 8.5]"#, r#""goal": [9.5, 8.5], "speed": "fast""#);
        let error = parse_scenario(&text).unwrap_err();
        assert_eq!(error.field.to_string(), "robots[0].speed");
        assert!(
            error.to_string().starts_with("robots[0].speed: invalid type"),
            "{error}"
        );
    }

    #[test]
    fn unknown_fields_and_algorithms_are_rejected_with_their_place() {
        let text = MINIMAL.replace(r#""robots""#, r#""algorithm": "rrt", "robots""#);
        let error = parse_scenario(&text).unwrap_err();
        assert_eq!(error.field.to_string(), "algorithm");
        assert!(error.message.contains("unknown variant"), "{error}");

        let text = MINIMAL.replace(r#""min""#, r#""minimum": [0, 0], "min""#);
        let error = parse_scenario(&text).unwrap_err();
        assert_eq!(error.field.to_string(), "workspace.bounds.minimum");
    }

    #[test]
    fn syntax_errors_and_trailing_garbage_are_rejected() {
        assert!(parse_scenario(&MINIMAL[..60]).is_err());
        let error = parse_scenario(&format!("{MINIMAL} {{}}")).unwrap_err();
        assert_eq!(error.field, FieldPath::root());
        assert!(parse_scenario("").is_err());
    }
}
