//! Idempotent requests: the first answer to a key is recorded with the booking it made and
//! replayed to every retry of the same request.

use sha2::{Digest, Sha256};

use super::error::FleetError;
use super::Fleet;
use crate::map_hash::hex;
use crate::store::Micros;

/// An idempotency key with the request it came with.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct IdempotencyKey {
    /// Keys are scoped (by fleet): the same key in two scopes is two keys.
    pub scope: String,
    pub key: String,
    /// Hex SHA-256 of the request's canonical form.
    pub request_hash: String,
}

impl IdempotencyKey {
    /// `key` in `scope` for a request whose canonical form (the same bytes for the same request)
    /// is `canonical_request`.
    pub fn new(scope: String, key: String, canonical_request: &[u8]) -> Self {
        Self {
            scope,
            key,
            request_hash: hex(&Sha256::digest(canonical_request)),
        }
    }
}

/// The first answer to a request, recorded for replays; opaque to the fleet manager.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordedAnswer {
    pub status: u16,
    pub body: String,
}

impl Fleet<'_> {
    /// The answer first given to `key`, if recorded at or after `not_before`; refused when the
    /// key came with another request.
    pub fn replay(
        &self,
        key: &IdempotencyKey,
        not_before: Micros,
    ) -> Result<Option<RecordedAnswer>, FleetError> {
        let Some(record) = self.timed("idempotency", |store| {
            store.idempotency(&key.scope, &key.key, not_before)
        })?
        else {
            return Ok(None);
        };
        if record.request_hash != key.request_hash {
            return Err(FleetError::IdempotencyKeyReused { key: key.key.clone() });
        }
        Ok(Some(RecordedAnswer {
            status: record.status,
            body: record.body,
        }))
    }
}
