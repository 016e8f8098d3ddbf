//! A request's memory budget: the most bytes its configuration space (inflation pieces, partial
//! unions, rings) and its visibility graph may take, estimated from their point, vertex and edge
//! counts at [`BYTES_PER_UNIT`] each. Checked before each stage from what its input implies and
//! while it grows, so a hostile map is refused (`limit-exceeded`) instead of exhausting memory.

use crate::error::{LimitError, PlanError};

/// Estimated bytes per unit of geometry: a ring or piece point, a graph vertex or edge, with their
/// share of the index structures built around them.
pub const BYTES_PER_UNIT: u64 = 64;

/// The most estimated bytes one request may use; [`MemoryBudget::UNLIMITED`] by default.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MemoryBudget {
    bytes: u64,
}

impl Default for MemoryBudget {
    fn default() -> Self {
        Self::UNLIMITED
    }
}

impl MemoryBudget {
    /// No limit.
    pub const UNLIMITED: Self = Self { bytes: u64::MAX };

    /// A budget of `mib` mebibytes.
    pub fn mib(mib: u64) -> Self {
        Self {
            bytes: mib.saturating_mul(1 << 20),
        }
    }

    /// Most units ([`BYTES_PER_UNIT`] each) that fit.
    pub fn units(&self) -> usize {
        usize::try_from(self.bytes / BYTES_PER_UNIT).unwrap_or(usize::MAX)
    }

    /// [`PlanError::LimitExceeded`] naming `stage` when `units` do not fit.
    pub fn check(&self, units: usize, stage: &'static str) -> Result<(), PlanError> {
        if *self == Self::UNLIMITED || units <= self.units() {
            return Ok(());
        }
        Err(LimitError::Memory {
            stage,
            needed_mib: (units as u64).saturating_mul(BYTES_PER_UNIT) >> 20,
            budget_mib: self.bytes >> 20,
        }
        .into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_budget_admits_what_fits_and_names_the_stage_otherwise() {
        let budget = MemoryBudget::mib(1);
        assert_eq!(budget.units(), (1 << 20) / 64);
        assert!(budget.check(budget.units(), "the union").is_ok());
        let Err(PlanError::LimitExceeded(error)) = budget.check(budget.units() * 3, "the union") else {
            panic!("over the budget");
        };
        assert_eq!(
            error,
            LimitError::Memory {
                stage: "the union",
                needed_mib: 3,
                budget_mib: 1
            }
        );
        let message = error.to_string();
        assert!(
            message.starts_with("the union would need about 3 MiB"),
            "{message}"
        );
        assert!(MemoryBudget::UNLIMITED.check(usize::MAX, "x").is_ok());
    }
}
