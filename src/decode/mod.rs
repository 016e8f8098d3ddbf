//! Decoding JSON documents (scenarios on the command line, request bodies in the service): errors
//! name the field they occurred in. A document-layer module, so the service and the command line
//! share it without the service depending on the command line.

use serde::de::DeserializeOwned;
use serde_path_to_error::Segment;

mod objects_only;

use crate::error::{FieldPath, FieldSegment, InvalidInput};
use crate::scenario::Scenario;
use objects_only::ObjectsOnly;

/// Decodes a scenario document. A syntax or type error is reported as an [`InvalidInput`] whose
/// field is the path reached in the document, e.g. `robots[0].speed: invalid type: string "fast",
/// expected f64 at line 7 column 24`. Only the shape is checked here; the geometric and range
/// rules are the planner's validation.
pub fn parse_scenario(text: &str) -> Result<Scenario, InvalidInput> {
    parse_document(text.as_bytes())
}

/// Decodes any JSON document, reporting a syntax or type error with the path reached in it (as
/// [`parse_scenario`] does); trailing data after the document is an error too.
/// Structs are accepted only as JSON objects ([`ObjectsOnly`]), never in serde's sequence form.
pub fn parse_document<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, InvalidInput> {
    let mut deserializer = serde_json::Deserializer::from_slice(bytes);
    let document: T = serde_path_to_error::deserialize(ObjectsOnly(&mut deserializer)).map_err(|error| {
        let field = field_path(error.path());
        InvalidInput::new(field, message(bytes, &error.into_inner()))
    })?;
    deserializer
        .end()
        .map_err(|error| InvalidInput::new(FieldPath::root(), error.to_string()))?;
    Ok(document)
}

/// The decoder's message, saying so when the failure is a non-finite number (`NaN`,
/// `Infinity`, or a literal beyond the range of `f64`), which JSON cannot carry.
fn message(bytes: &[u8], error: &serde_json::Error) -> String {
    let text = error.to_string();
    if text.starts_with("number out of range") || non_finite_literal_at(bytes, error.line(), error.column()) {
        format!("non-finite numbers are not allowed, every number must be a finite JSON number: {text}")
    } else {
        text
    }
}

/// Does a `NaN` or `Infinity` literal (any case, signed) start at or just before `line`:`column`
/// (both 1-based, as serde_json reports them)?
fn non_finite_literal_at(bytes: &[u8], line: usize, column: usize) -> bool {
    if line == 0 {
        return false;
    }
    let line_start = if line == 1 {
        0
    } else {
        match bytes
            .iter()
            .enumerate()
            .filter(|&(_, &byte)| byte == b'\n')
            .nth(line - 2)
        {
            Some((newline, _)) => newline + 1,
            None => return false,
        }
    };
    let at = line_start + column.saturating_sub(1);
    (at.saturating_sub(2)..=at).any(|start| {
        let rest = bytes.get(start..).unwrap_or_default();
        let rest = rest
            .strip_prefix(b"-")
            .or_else(|| rest.strip_prefix(b"+"))
            .unwrap_or(rest);
        [&b"nan"[..], b"infinity", b"inf"]
            .iter()
            .any(|word| rest.len() >= word.len() && rest[..word.len()].eq_ignore_ascii_case(word))
    })
}

/// The path of the failing field; segments serde could not name (a key cut off by the end of a
/// truncated document) are left out.
fn field_path(path: &serde_path_to_error::Path) -> FieldPath {
    FieldPath(
        path.iter()
            .filter_map(|segment| match segment {
                Segment::Seq { index } => Some(FieldSegment::Index(*index)),
                Segment::Map { key } => Some(FieldSegment::Key(key.clone())),
                Segment::Enum { variant } => Some(FieldSegment::Key(variant.clone())),
                Segment::Unknown => None,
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
    fn structs_in_sequence_form_are_rejected() {
        let error =
            parse_scenario(r#"[{"bounds": {"min": [0, 0], "max": [1, 1]}}, [], "mrpp", {}]"#).unwrap_err();
        assert_eq!(error.field, FieldPath::root());
        assert!(
            error
                .message
                .starts_with("invalid type: sequence, expected struct Scenario"),
            "{error}"
        );
        let nested = MINIMAL.replace(r#"{"min": [0.0, 0.0], "max": [10.0, 9.0]}"#, "[[0, 0], [10, 9]]");
        let error = parse_scenario(&nested).unwrap_err();
        assert_eq!(error.field.to_string(), "workspace.bounds");
        assert!(error.message.contains("expected struct Bounds"), "{error}");
        let robot = MINIMAL.replace(
            r#"{"id": "R1", "start": [0.5, 0.5], "goal": [9.5, 8.5]}"#,
            r#"["R1", [0.5, 0.5], [9.5, 8.5]]"#,
        );
        let error = parse_scenario(&robot).unwrap_err();
        assert_eq!(error.field.to_string(), "robots[0]");
        let workspace: Result<crate::scenario::Workspace, _> = parse_document(br#"[[[0,0],[5,5]],[]]"#);
        assert!(workspace
            .unwrap_err()
            .message
            .contains("expected struct Workspace"));
    }

    #[test]
    fn points_must_be_two_numbers() {
        let three = MINIMAL.replace("[0.5, 0.5]", "[0.5, 0.5, 1.0]");
        let error = parse_scenario(&three).unwrap_err();
        assert_eq!(error.field.to_string(), "robots[0].start");
        assert!(
            error.message.starts_with("invalid length 3, expected [x, y]"),
            "{error}"
        );
        let one = MINIMAL.replace("[9.5, 8.5]", "[9.5]");
        let error = parse_scenario(&one).unwrap_err();
        assert_eq!(error.field.to_string(), "robots[0].goal");
        assert!(
            error.message.starts_with("invalid length 1, expected [x, y]"),
            "{error}"
        );
        let text = MINIMAL.replace("[0.5, 0.5]", "\"here\"");
        let error = parse_scenario(&text).unwrap_err();
        assert!(
            error
                .message
                .starts_with("invalid type: string \"here\", expected [x, y]"),
            "{error}"
        );
        let vertex = MINIMAL.replace(
            r#""max": [10.0, 9.0]}"#,
            r#""max": [10.0, 9.0]}, "obstacles": [{"id": "O", "vertices": [[1, 1], [2, 1], [2, 2, 2]]}]"#,
        );
        let error = parse_scenario(&vertex).unwrap_err();
        assert_eq!(error.field.to_string(), "workspace.obstacles[0].vertices[2]");
        assert!(
            error.message.starts_with("invalid length 3, expected [x, y]"),
            "{error}"
        );
    }

    #[test]
    fn a_truncated_document_names_the_last_field_it_reached() {
        let error = parse_scenario(
            r#"{"workspace": {"bounds": {"min": [0, 0], "max": [1, 1]}, "obstacles": [{"id": "a", "#,
        )
        .unwrap_err();
        assert_eq!(error.field.to_string(), "workspace.obstacles[0]");
        assert!(!error.to_string().contains('?'), "{error}");
    }

    #[test]
    fn non_finite_literals_say_that_numbers_must_be_finite() {
        for literal in ["NaN", "Infinity", "-Infinity", "1e400", "-inf"] {
            let text = MINIMAL.replace("[9.5, 8.5]", &format!("[9.5, {literal}]"));
            let error = parse_scenario(&text).unwrap_err();
            assert!(
                error.message.starts_with("non-finite numbers are not allowed"),
                "{literal}: {error}"
            );
        }
        let error = parse_scenario(&MINIMAL.replace("[9.5, 8.5]", "[9.5, x]")).unwrap_err();
        assert!(!error.message.contains("non-finite"), "{error}");
    }

    #[test]
    fn syntax_errors_and_trailing_garbage_are_rejected() {
        assert!(parse_scenario(&MINIMAL[..60]).is_err());
        let error = parse_scenario(&format!("{MINIMAL} {{}}")).unwrap_err();
        assert_eq!(error.field, FieldPath::root());
        assert!(parse_scenario("").is_err());
    }
}
