//! Spring and damper sizing of a vehicle (paper §2.5) through the API.

use super::{ApiError, Vehicle};
use crate::springs::SpringsReport;
use trike_suspension::sizing::SizingOptions;

impl Vehicle {
    /// Sizes every spring and damper: the rate from the wheel stroke and
    /// from the ride-frequency band `band_hz` (Hz), the choice, ride
    /// frequency, sag, bump travel left and damper rate, with `opt`'s
    /// conventions (exact, or the paper's arithmetic). A spring that cannot
    /// be sized is listed in the report's `problems` and the others go on;
    /// the error is static loads that cannot be found.
    pub fn springs(
        &self,
        band_hz: (f64, f64),
        opt: &SizingOptions,
    ) -> Result<SpringsReport, ApiError> {
        crate::springs::size_springs(&self.spec, band_hz, opt).map_err(|message| {
            ApiError::Analysis {
                file: self.path.clone(),
                message,
            }
        })
    }
}
