//! `Accept` negotiation of the planning answers (RFC 9110 §12.5.1): the JSON document, by
//! default, or the SVG drawing that the command line's `--svg` writes.

use axum::extract::FromRequestParts;
use axum::http::request::Parts;
use axum::http::{header, HeaderMap};

use crate::api::problem::ApiError;

/// Media type of the drawing.
pub const SVG: &str = "image/svg+xml";

/// How a planning answer is sent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Representation {
    Json,
    Svg,
}

/// The representation the request's `Accept` header prefers; a header that allows neither is a
/// 406 `not-acceptable` naming the header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Accepted(pub Representation);

impl<S: Send + Sync> FromRequestParts<S> for Accepted {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, _state: &S) -> Result<Self, Self::Rejection> {
        choose(&parts.headers)
            .map(Accepted)
            .ok_or(ApiError::NotAcceptable)
    }
}

/// The acceptable representation with the higher quality in `headers`' `Accept` values, JSON on
/// a tie and when no (well-formed) media range is given; `None` when both have quality 0 or are
/// not matched at all.
pub fn choose(headers: &HeaderMap) -> Option<Representation> {
    let ranges: Vec<MediaRange> = headers
        .get_all(header::ACCEPT)
        .iter()
        .filter_map(|value| value.to_str().ok())
        .flat_map(|value| value.split(','))
        .filter_map(MediaRange::parse)
        .collect();
    if ranges.is_empty() {
        return Some(Representation::Json);
    }
    let json = quality(&ranges, "application", "json");
    let svg = quality(&ranges, "image", "svg+xml");
    match (json, svg) {
        (json, svg) if json <= 0.0 && svg <= 0.0 => None,
        (json, svg) if svg > json => Some(Representation::Svg),
        _ => Some(Representation::Json),
    }
}

/// One element of an `Accept` header: `type/subtype`, lower case (`*` for a wildcard), and its
/// quality, 0–1.
#[derive(Debug, Clone, PartialEq)]
struct MediaRange {
    kind: String,
    subtype: String,
    quality: f64,
}

impl MediaRange {
    /// `None` for an empty or malformed element (it is ignored, as RFC 9110 allows).
    fn parse(element: &str) -> Option<Self> {
        let mut parts = element.split(';');
        let (kind, subtype) = parts.next()?.trim().split_once('/')?;
        let (kind, subtype) = (
            kind.trim().to_ascii_lowercase(),
            subtype.trim().to_ascii_lowercase(),
        );
        if kind.is_empty() || subtype.is_empty() || (kind == "*" && subtype != "*") {
            return None;
        }
        let mut quality = 1.0;
        for parameter in parts {
            let Some((name, value)) = parameter.split_once('=') else {
                continue;
            };
            if name.trim().eq_ignore_ascii_case("q") {
                quality = parse_quality(value.trim())?;
            }
        }
        Some(Self {
            kind,
            subtype,
            quality,
        })
    }

    /// How specifically this range names `kind/subtype`: 3 exactly, 2 as `kind/*`, 1 as `*/*`, 0
    /// not at all.
    fn specificity(&self, kind: &str, subtype: &str) -> u8 {
        match (self.kind.as_str(), self.subtype.as_str()) {
            (k, s) if k == kind && s == subtype => 3,
            (k, "*") if k == kind => 2,
            ("*", "*") => 1,
            _ => 0,
        }
    }
}

/// A `qvalue`: 0 to 1 with at most three decimals.
fn parse_quality(text: &str) -> Option<f64> {
    let (whole, decimals) = text.split_once('.').unwrap_or((text, ""));
    let well_formed = matches!(whole, "0" | "1")
        && decimals.len() <= 3
        && decimals.bytes().all(|byte| byte.is_ascii_digit());
    let quality: f64 = text.parse().ok()?;
    (well_formed && quality <= 1.0).then_some(quality)
}

/// The quality of `kind/subtype` given by its most specific range in `ranges` (0 when none
/// matches).
fn quality(ranges: &[MediaRange], kind: &str, subtype: &str) -> f64 {
    ranges
        .iter()
        .map(|range| (range.specificity(kind, subtype), range.quality))
        .filter(|&(specificity, _)| specificity > 0)
        .max_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)))
        .map_or(0.0, |(_, quality)| quality)
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::http::HeaderValue;

    fn chosen(values: &[&str]) -> Option<Representation> {
        let mut headers = HeaderMap::new();
        for value in values {
            headers.append(header::ACCEPT, HeaderValue::from_str(value).unwrap());
        }
        choose(&headers)
    }

    #[test]
    fn json_by_default_and_for_wildcards() {
        assert_eq!(chosen(&[]), Some(Representation::Json));
        assert_eq!(chosen(&[""]), Some(Representation::Json));
        assert_eq!(chosen(&["*/*"]), Some(Representation::Json));
        assert_eq!(chosen(&["application/json"]), Some(Representation::Json));
        assert_eq!(chosen(&["application/*"]), Some(Representation::Json));
        assert_eq!(
            chosen(&["image/svg+xml, application/json"]),
            Some(Representation::Json)
        );
    }

    #[test]
    fn svg_when_preferred() {
        assert_eq!(chosen(&["image/svg+xml"]), Some(Representation::Svg));
        assert_eq!(
            chosen(&["Image/SVG+XML; charset=utf-8"]),
            Some(Representation::Svg)
        );
        assert_eq!(chosen(&["image/*"]), Some(Representation::Svg));
        assert_eq!(
            chosen(&["application/json;q=0.5, image/svg+xml"]),
            Some(Representation::Svg)
        );
        assert_eq!(
            chosen(&["*/*;q=0.1", "image/svg+xml;q=0.2"]),
            Some(Representation::Svg)
        );
        assert_eq!(chosen(&["*/*, application/json;q=0"]), Some(Representation::Svg));
    }

    #[test]
    fn nothing_acceptable() {
        assert_eq!(chosen(&["text/html"]), None);
        assert_eq!(chosen(&["application/problem+json"]), None);
        assert_eq!(chosen(&["image/png, text/*"]), None);
        assert_eq!(chosen(&["image/svg+xml;q=0, application/json;q=0.000"]), None);
        assert_eq!(chosen(&["*/*;q=0"]), None);
    }

    #[test]
    fn malformed_elements_are_ignored() {
        assert_eq!(chosen(&["garbage"]), Some(Representation::Json));
        assert_eq!(chosen(&["image/svg+xml;q=2, text/html"]), None);
        assert_eq!(chosen(&["*/svg+xml"]), Some(Representation::Json));
        assert_eq!(
            chosen(&["image/svg+xml;q=0.5x, image/*"]),
            Some(Representation::Svg)
        );
    }

    #[test]
    fn qualities_follow_rfc_9110() {
        assert_eq!(parse_quality("1"), Some(1.0));
        assert_eq!(parse_quality("1.000"), Some(1.0));
        assert_eq!(parse_quality("0.125"), Some(0.125));
        assert_eq!(parse_quality("0."), Some(0.0));
        assert_eq!(parse_quality("1.5"), None);
        assert_eq!(parse_quality("0.1234"), None);
        assert_eq!(parse_quality("-0"), None);
        assert_eq!(parse_quality(""), None);
    }
}
