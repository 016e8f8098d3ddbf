//! The JSON body extractor of the service: malformed JSON, wrong types, a wrong content type and
//! an oversized body are answered as problem+json (400, 415, 413), never with axum's plain-text
//! rejections; and the query-string decoder, whose errors name the parameter.

use axum::body::Bytes;
use axum::extract::rejection::{BytesRejection, FailedToBufferBody};
use axum::extract::{FromRequest, Request};
use axum::http::header;
use serde::de::DeserializeOwned;

use super::problem::ApiError;
use super::state::AppState;
use crate::decode::parse_document;
use crate::error::{FieldPath, InvalidInput};

/// A JSON request body of type `T`, decoded with the path of any failing field.
#[derive(Debug, Clone)]
pub struct JsonBody<T>(pub T);

impl<T: DeserializeOwned> FromRequest<AppState> for JsonBody<T> {
    type Rejection = ApiError;

    async fn from_request(request: Request, state: &AppState) -> Result<Self, Self::Rejection> {
        let is_json = request
            .headers()
            .get(header::CONTENT_TYPE)
            .and_then(|value| value.to_str().ok())
            .is_some_and(|value| {
                let essence = value.split(';').next().unwrap_or("").trim().to_ascii_lowercase();
                essence == "application/json" || essence.ends_with("+json")
            });
        if !is_json {
            return Err(ApiError::UnsupportedMediaType);
        }
        let limit = state.config.body_limit_bytes;
        let bytes = Bytes::from_request(request, state)
            .await
            .map_err(|rejection| match rejection {
                BytesRejection::FailedToBufferBody(FailedToBufferBody::LengthLimitError(_)) => {
                    ApiError::BodyTooLarge(limit)
                }
                other => ApiError::Malformed(InvalidInput::new(FieldPath::root(), other.body_text())),
            })?;
        parse_document(&bytes).map(JsonBody).map_err(ApiError::Malformed)
    }
}

/// Decodes the query string `query` (without the `?`; `None` when the URI has none) into `T`.
/// A parameter given twice or a value of the wrong type is a 400 `malformed-request` naming the
/// parameter (`parameter` member of the problem).
pub fn parse_query<T: DeserializeOwned>(query: Option<&str>) -> Result<T, ApiError> {
    let bytes = query.unwrap_or("").as_bytes();
    let mut seen = std::collections::HashSet::new();
    for (name, _) in form_urlencoded::parse(bytes) {
        if !seen.insert(name.clone()) {
            return Err(ApiError::MalformedParameter {
                parameter: name.into_owned(),
                message: "the query parameter is given more than once".to_owned(),
            });
        }
    }
    let deserializer = serde_urlencoded::Deserializer::new(form_urlencoded::parse(bytes));
    serde_path_to_error::deserialize(deserializer).map_err(|error| {
        let parameter = error.path().to_string();
        let parameter = if parameter.is_empty() || parameter == "." {
            "query".to_owned()
        } else {
            parameter
        };
        ApiError::MalformedParameter {
            parameter,
            message: format!("invalid query parameter: {}", error.into_inner()),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    struct Sample {
        #[serde(default)]
        radius: f64,
        #[allow(dead_code)]
        name: Option<String>,
    }

    fn parameter(query: &str) -> (String, String) {
        match parse_query::<Sample>(Some(query)) {
            Err(ApiError::MalformedParameter { parameter, message }) => (parameter, message),
            other => panic!("expected a malformed parameter, got {other:?}"),
        }
    }

    #[test]
    fn query_errors_name_their_parameter() {
        let (name, message) = parameter("radius=abc");
        assert_eq!(name, "radius");
        assert!(message.contains("invalid float literal"), "{message}");
        let (name, message) = parameter("name=a&radius=1&radius=2");
        assert_eq!(name, "radius");
        assert!(message.contains("more than once"), "{message}");
        assert_eq!(parse_query::<Sample>(Some("radius=0.5")).unwrap().radius, 0.5);
        assert_eq!(parse_query::<Sample>(None).unwrap().radius, 0.0);
    }
}
