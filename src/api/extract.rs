//! The JSON body extractor of the service: malformed JSON, wrong types, a wrong content type and
//! an oversized body are answered as problem+json (400, 415, 413), never with axum's plain-text
//! rejections.

use axum::body::Bytes;
use axum::extract::rejection::{BytesRejection, FailedToBufferBody};
use axum::extract::{FromRequest, Request};
use axum::http::header;
use serde::de::DeserializeOwned;

use super::problem::ApiError;
use super::state::AppState;
use crate::cli::input::parse_document;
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
