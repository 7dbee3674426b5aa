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
        let curve = |s: &crate::spec::Section, element: &str| {
            let rig = self
                .kinematic_rig(s.id)
                .map_err(|e| super::kinematics::message(&e))?;
            trike_kinematics::analysis::envelope::velocity_ratio_curve(&rig, element)
                .map_err(|e| e.to_string())
        };
        crate::springs::size_springs_with(&self.spec, band_hz, opt, &curve).map_err(|message| {
            ApiError::Analysis {
                file: self.path.clone(),
                message,
            }
        })
    }
}
