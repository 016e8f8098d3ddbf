//! When a request arrived: stamped by the outermost layer as soon as its head is parsed, before
//! the body is read. Request deadlines count from here, so a slow upload and time in the planning
//! queue use up the client's `deadline_ms` as well.

use std::convert::Infallible;
use std::time::Instant;

use axum::extract::{FromRequestParts, Request};
use axum::http::request::Parts;
use axum::middleware::Next;
use axum::response::Response;

/// The instant the request arrived (the extractor falls back to now when no layer stamped it).
#[derive(Debug, Clone, Copy)]
pub struct Arrival(pub Instant);

/// Middleware: stamps [`Arrival`] into the request's extensions.
pub async fn stamp(mut request: Request, next: Next) -> Response {
    request.extensions_mut().insert(Arrival(Instant::now()));
    next.run(request).await
}

impl<S: Send + Sync> FromRequestParts<S> for Arrival {
    type Rejection = Infallible;

    async fn from_request_parts(parts: &mut Parts, _state: &S) -> Result<Self, Self::Rejection> {
        Ok(parts
            .extensions
            .get::<Arrival>()
            .copied()
            .unwrap_or_else(|| Arrival(Instant::now())))
    }
}
