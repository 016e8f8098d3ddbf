//! Optional API keys, each bound to a fleet, for the reservation endpoints. Keys come from
//! `FLEETPLAN_API_KEYS` and/or a file; only their SHA-256 digests are kept, compared in constant
//! time (`subtle`), so neither a key's bytes nor its length leak through timing, and no key is
//! ever logged (the `Authorization` header is marked sensitive in the trace layer).

use axum::extract::FromRequestParts;
use axum::http::header::AUTHORIZATION;
use axum::http::request::Parts;
use sha2::{Digest, Sha256};
use subtle::ConstantTimeEq;

use super::problem::ApiError;
use super::state::AppState;

/// The configured keys: (digest of the key, fleet).
#[derive(Debug, Clone, Default)]
pub struct ApiKeys {
    keys: Vec<([u8; 32], String)>,
}

/// Why the key configuration could not be read.
#[derive(Debug, thiserror::Error)]
pub enum KeyConfigError {
    #[error("API key entry {entry} of {source_name} is not `fleet:key` with both parts non-empty")]
    Malformed { source_name: String, entry: usize },
    #[error("cannot read the API key file {path}: {error}")]
    Unreadable { path: String, error: std::io::Error },
}

fn digest(key: &str) -> [u8; 32] {
    Sha256::digest(key.as_bytes()).into()
}

impl ApiKeys {
    /// Keys from comma-separated `fleet:key` pairs (`list`) and a file of one pair per line.
    pub fn load(list: Option<&str>, file: Option<&std::path::Path>) -> Result<Self, KeyConfigError> {
        let mut keys = ApiKeys::default();
        if let Some(list) = list {
            keys.add_entries(list.split(','), "FLEETPLAN_API_KEYS")?;
        }
        if let Some(path) = file {
            let text = std::fs::read_to_string(path).map_err(|error| KeyConfigError::Unreadable {
                path: path.display().to_string(),
                error,
            })?;
            let lines = text.lines().map(|line| line.split('#').next().unwrap_or(""));
            keys.add_entries(lines, &path.display().to_string())?;
        }
        Ok(keys)
    }

    fn add_entries<'a>(
        &mut self,
        entries: impl Iterator<Item = &'a str>,
        source: &str,
    ) -> Result<(), KeyConfigError> {
        for (index, entry) in entries.enumerate() {
            let entry = entry.trim();
            if entry.is_empty() {
                continue;
            }
            match entry.split_once(':') {
                Some((fleet, key)) if !fleet.trim().is_empty() && !key.trim().is_empty() => {
                    self.keys.push((digest(key.trim()), fleet.trim().to_owned()));
                }
                _ => {
                    return Err(KeyConfigError::Malformed {
                        source_name: source.to_owned(),
                        entry: index + 1,
                    })
                }
            }
        }
        Ok(())
    }

    /// Whether any key is configured (then every reservation request needs one).
    pub fn enabled(&self) -> bool {
        !self.keys.is_empty()
    }

    /// The fleet of `key`, comparing against every configured key in constant time.
    pub fn fleet_of(&self, key: &str) -> Option<&str> {
        let presented = digest(key);
        let mut found = None;
        for (stored, fleet) in &self.keys {
            if bool::from(stored.ct_eq(&presented)) {
                found = Some(fleet.as_str());
            }
        }
        found
    }
}

/// Who is asking: with keys configured, the fleet of a valid key; without, anyone.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Caller {
    /// No keys are configured: every fleet may act.
    Anyone,
    Fleet(String),
}

impl Caller {
    /// 403 unless the caller may act for `fleet`.
    pub fn may_act_for(&self, fleet: &str) -> Result<(), ApiError> {
        match self {
            Caller::Anyone => Ok(()),
            Caller::Fleet(own) if own == fleet => Ok(()),
            Caller::Fleet(own) => Err(ApiError::Forbidden(format!(
                "the API key belongs to fleet {own:?} and cannot act for fleet {fleet:?}"
            ))),
        }
    }
}

/// The credentials of an `Authorization` value with the `Bearer` scheme, which is
/// case-insensitive (RFC 9110 §11.1): `bearer KEY` and `BEARER KEY` carry `KEY`.
fn bearer_credentials(value: &str) -> Option<&str> {
    let (scheme, credentials) = value.trim_start().split_once(' ')?;
    scheme
        .eq_ignore_ascii_case("bearer")
        .then(|| credentials.trim())
        .filter(|credentials| !credentials.is_empty())
}

impl FromRequestParts<AppState> for Caller {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &AppState) -> Result<Self, Self::Rejection> {
        if !state.keys.enabled() {
            return Ok(Caller::Anyone);
        }
        let presented = parts
            .headers
            .get(AUTHORIZATION)
            .and_then(|value| value.to_str().ok())
            .and_then(bearer_credentials)
            .ok_or_else(|| {
                ApiError::Unauthorized("an `Authorization: Bearer <key>` header is required".to_owned())
            })?;
        state
            .keys
            .fleet_of(presented)
            .map(|fleet| Caller::Fleet(fleet.to_owned()))
            .ok_or_else(|| ApiError::Unauthorized("the API key is not valid".to_owned()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_from_the_list_and_a_file_map_to_their_fleets() {
        let folder = tempfile::tempdir().unwrap();
        let file = folder.path().join("keys");
        std::fs::write(&file, "# operators\nbeta:key-b # the night shift\n\n").unwrap();
        let keys = ApiKeys::load(Some("alpha:key-a, gamma : key-c"), Some(&file)).unwrap();
        assert!(keys.enabled());
        assert_eq!(keys.fleet_of("key-a"), Some("alpha"));
        assert_eq!(keys.fleet_of("key-b"), Some("beta"));
        assert_eq!(keys.fleet_of("key-c"), Some("gamma"));
        assert_eq!(keys.fleet_of("key-"), None);
        assert_eq!(keys.fleet_of(""), None);
    }

    #[test]
    fn malformed_entries_are_refused_with_their_position() {
        let error = ApiKeys::load(Some("alpha:key-a,nokey"), None).unwrap_err();
        assert!(error.to_string().contains("entry 2"), "{error}");
        assert!(ApiKeys::load(Some(":key"), None).is_err());
        assert!(!ApiKeys::load(None, None).unwrap().enabled());
    }

    #[test]
    fn the_bearer_scheme_is_case_insensitive() {
        for value in ["Bearer key-a", "bearer key-a", "BEARER  key-a ", "bEaReR key-a"] {
            assert_eq!(bearer_credentials(value), Some("key-a"), "{value:?}");
        }
        assert_eq!(bearer_credentials("Basic key-a"), None);
        assert_eq!(bearer_credentials("Bearerkey-a"), None);
        assert_eq!(bearer_credentials("Bearer "), None);
    }

    #[test]
    fn a_fleet_may_act_only_for_itself() {
        assert!(Caller::Anyone.may_act_for("beta").is_ok());
        let alpha = Caller::Fleet("alpha".to_owned());
        assert!(alpha.may_act_for("alpha").is_ok());
        assert!(matches!(alpha.may_act_for("beta"), Err(ApiError::Forbidden(_))));
    }
}
