//! A map's change stream as Server-Sent Events: `GET /v1/maps/{map_id}/events`.
//!
//! Every change of a map's schedule is an event in the store, numbered per map in commit order
//! (written by whichever replica made it, in the change's own transaction), so a stream reads
//! the events after the last one it sent, sends them, and looks again every
//! [`POLL_INTERVAL`]. A client that reconnects with `Last-Event-ID` resumes after that event.

use std::collections::VecDeque;
use std::convert::Infallible;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

use axum::extract::{Path, RawQuery, State};
use axum::http::HeaderMap;
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use futures_util::stream;
use serde::Deserialize;
use tokio::sync::OwnedSemaphorePermit;
use tokio::time::Instant;
use utoipa::IntoParams;

use crate::api::auth::Caller;
use crate::api::extract::parse_query;
use crate::api::problem::{ApiError, Problem};
use crate::api::reservation_types::event_document;
use crate::api::state::AppState;
use crate::store::ScheduleEvent;

/// How often an open stream looks for new events (and so the longest a change waits to be sent,
/// whichever replica made it).
pub const POLL_INTERVAL: Duration = Duration::from_millis(200);
/// Events read from the store at once.
const BATCH: usize = 200;
/// A comment line is sent after this long without events, so proxies keep the connection.
const KEEP_ALIVE: Duration = Duration::from_secs(15);

/// Where a stream starts and whether it stays open.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct EventsQuery {
    /// Send the events after this sequence number (default 0: every event still kept). A
    /// `Last-Event-ID` header, as an `EventSource` sends when it reconnects, takes precedence.
    #[serde(default)]
    #[param(minimum = 0)]
    pub after: Option<u64>,
    /// `false`: send the events there are now and close; default `true`: stay open and send
    /// each change as it is committed, until the server's `--event-stream-seconds` (300).
    #[serde(default)]
    pub follow: Option<bool>,
}

/// Stream a map's reservation changes.
///
/// Server-Sent Events, one per change of the map's schedule in commit order: `granted`,
/// `replaced`, `progress`, `at_risk`, `released`, `expired` (the event's `event:` field). Each
/// event's `id:` is its sequence number on the map and its `data:` one `ScheduleEventDocument`
/// (`#/components/schemas/ScheduleEventDocument`) as JSON.
/// With PostgreSQL, changes made by every replica reach every stream. Reconnect with the
/// `Last-Event-ID` header (or `?after=`) to resume after the last event received; events are kept
/// as long as ended reservations (`--retention-seconds`). The stream closes after the server's
/// `--event-stream-seconds`.
#[utoipa::path(
    get,
    path = "/v1/maps/{map_id}/events",
    tag = "reservations",
    params(
        ("map_id" = String, Path, description = "Id returned by POST /v1/maps"),
        ("Last-Event-ID" = Option<String>, Header, nullable = false, pattern = "^[0-9]{1,18}$", description = "Resume after this event (the `id:` of the last event received)"),
        EventsQuery,
    ),
    security((), ("api_key" = [])),
    responses(
        (status = 200, description = "The change stream", content_type = "text/event-stream", body = String),
        (status = 400, description = "Malformed `Last-Event-ID`, `after` or `follow` (`parameter` names it)", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "API keys are configured and none valid was given", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "Unknown map", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "The server's most open streams are open (see Retry-After)", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn map_events(
    State(state): State<AppState>,
    Path(map_id): Path<String>,
    _caller: Caller,
    headers: HeaderMap,
    RawQuery(query): RawQuery,
) -> Result<Response, ApiError> {
    let query: EventsQuery = parse_query(query.as_deref())?;
    let after = match headers.get("last-event-id") {
        Some(value) => parse_event_id(value.to_str().ok())?,
        None => query.after.unwrap_or(0),
    };
    let after = i64::try_from(after).map_err(|_| ApiError::MalformedParameter {
        parameter: "after".to_owned(),
        message: "is larger than any event's sequence number".to_owned(),
    })?;
    state.workspace(&map_id).await?;
    let permit = Arc::clone(&state.event_streams)
        .try_acquire_owned()
        .map_err(|_| ApiError::Saturated(1))?;
    let follow = query.follow.unwrap_or(true);
    let until = Instant::now() + Duration::from_secs(state.config.event_stream_seconds);
    let stream = Stream {
        state,
        map_id,
        after,
        pending: VecDeque::new(),
        follow,
        until,
        _permit: permit,
    };
    let events = stream::unfold(stream, |mut stream| async move {
        let event = stream.next().await?;
        Some((Ok::<_, Infallible>(event), stream))
    });
    Ok(Sse::new(events)
        .keep_alive(KeepAlive::new().interval(KEEP_ALIVE))
        .into_response())
}

/// A `Last-Event-ID` value: the decimal sequence number of an event.
fn parse_event_id(value: Option<&str>) -> Result<u64, ApiError> {
    value
        .filter(|text| !text.is_empty() && text.len() <= 18 && text.bytes().all(|byte| byte.is_ascii_digit()))
        .and_then(|text| text.parse().ok())
        .ok_or_else(|| ApiError::MalformedParameter {
            parameter: "Last-Event-ID".to_owned(),
            message: "must be the id of an event received, a number of 1 to 18 digits".to_owned(),
        })
}

/// One open stream: what it has sent, what it has read and not sent yet, and when it closes.
struct Stream {
    state: AppState,
    map_id: String,
    /// Sequence number of the last event sent.
    after: i64,
    pending: VecDeque<ScheduleEvent>,
    follow: bool,
    until: Instant,
    /// The stream's place among the server's most open streams.
    _permit: OwnedSemaphorePermit,
}

impl Stream {
    /// The next event to send; `None` when the stream is done (caught up without `follow`, past
    /// its time, the server shutting down, or the store failing).
    async fn next(&mut self) -> Option<Event> {
        loop {
            if let Some(event) = self.pending.pop_front() {
                self.after = event.sequence;
                return Some(sse_event(&event));
            }
            if Instant::now() >= self.until || self.state.shutting_down.load(Ordering::Relaxed) {
                return None;
            }
            let (map_id, after) = (self.map_id.clone(), self.after);
            match self
                .state
                .with_fleet(move |fleet| fleet.events_after(&map_id, after, BATCH))
                .await
            {
                Ok(events) if events.is_empty() => {
                    if !self.follow {
                        return None;
                    }
                    tokio::time::sleep_until(self.until.min(Instant::now() + POLL_INTERVAL)).await;
                }
                Ok(events) => self.pending.extend(events),
                Err(error) => {
                    tracing::warn!(%error, map_id = %self.map_id, "reading the change stream failed; closing it");
                    return None;
                }
            }
        }
    }
}

/// The Server-Sent Event of `event`.
fn sse_event(event: &ScheduleEvent) -> Event {
    let document = event_document(event);
    let data = serde_json::to_string(&document).unwrap_or_default();
    Event::default()
        .id(event.sequence.to_string())
        .event(event.kind.name())
        .data(data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_event_id_is_a_plain_decimal_number() {
        assert_eq!(parse_event_id(Some("42")).unwrap(), 42);
        for bad in [
            None,
            Some(""),
            Some("-1"),
            Some("4x"),
            Some("1234567890123456789"),
        ] {
            assert!(parse_event_id(bad).is_err(), "{bad:?}");
        }
    }
}
