//! Screening of the client's `x-request-id`: it is echoed and written into every log line of
//! the request, so only short ids of safe characters are kept; any other value is dropped
//! before the request-id layer, which then generates one (the replacement is logged).

use axum::extract::Request;
use axum::middleware::Next;
use axum::response::Response;

/// Most characters of a client's request id.
pub const MAX_REQUEST_ID_CHARS: usize = 128;

/// Marks a request whose own `x-request-id` was refused: its length in bytes (the value itself
/// is not logged).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RefusedRequestId {
    pub length: usize,
}

/// Is `value` acceptable as a request id: 1 to [`MAX_REQUEST_ID_CHARS`] characters of
/// `[A-Za-z0-9._:-]`?
pub fn is_acceptable(value: &[u8]) -> bool {
    (1..=MAX_REQUEST_ID_CHARS).contains(&value.len())
        && value
            .iter()
            .all(|&byte| byte.is_ascii_alphanumeric() || matches!(byte, b'.' | b'_' | b':' | b'-'))
}

/// Middleware: removes an unacceptable `x-request-id` (every copy of the header when any one is
/// unacceptable or there are several) and marks the request with [`RefusedRequestId`].
pub async fn screen(mut request: Request, next: Next) -> Response {
    let headers = request.headers();
    let values: Vec<&[u8]> = headers
        .get_all("x-request-id")
        .iter()
        .map(|value| value.as_bytes())
        .collect();
    let refused = match values.as_slice() {
        [] => None,
        [single] if is_acceptable(single) => None,
        all => Some(all.iter().map(|value| value.len()).sum()),
    };
    if let Some(length) = refused {
        request.headers_mut().remove("x-request-id");
        request.extensions_mut().insert(RefusedRequestId { length });
    }
    next.run(request).await
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_short_ids_of_safe_characters_are_acceptable() {
        assert!(is_acceptable(b"trace-42"));
        assert!(is_acceptable(b"a.b_c:d-E9"));
        assert!(is_acceptable("x".repeat(128).as_bytes()));
        assert!(!is_acceptable("x".repeat(129).as_bytes()));
        assert!(!is_acceptable(b""));
        assert!(!is_acceptable(b"id} level=ERROR"));
        assert!(!is_acceptable(b"a b"));
        assert!(!is_acceptable("é".as_bytes()));
    }
}
