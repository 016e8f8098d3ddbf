//! Validation of scenario documents: every rejection names the offending field.

use crate::error::InvalidInput;
use crate::scenario::Scenario;

/// Checks everything about a scenario that does not need the configuration space: finite
/// numbers, polygon simplicity and area, bounds, unique ids, radii, speeds and parameter ranges.
pub fn validate_scenario(scenario: &Scenario) -> Result<(), InvalidInput> {
    let _ = scenario;
    unimplemented!("validate_scenario")
}
