//! The vehicle on the paper's handling routes: the route lowered for this
//! vehicle's width, the rider's gain schedule, and the runs at each speed.

use super::{ApiError, Contact, Vehicle};
use crate::routes::{RouteSetup, RouteVehicle};
use std::path::Path;
use std::sync::Arc;
use trike_dynamics::route::RouteRun;

impl Vehicle {
    /// The vehicle as the rider drives it: the dynamics model on the file's
    /// tires (the same lowering as [`Vehicle::dynamics`]), its static
    /// equilibrium, steering joint and drive wheel. Built once.
    pub fn route_vehicle(&self) -> Result<Arc<RouteVehicle>, ApiError> {
        self.route_vehicle
            .get_or_init(|| {
                let d = self.dynamics(Contact::AsFile)?;
                RouteVehicle::from_dynamics(self.name(), &d.spec, &d.model)
                    .map(Arc::new)
                    .map_err(|message| ApiError::Lowering {
                        file: self.path.clone(),
                        what: "route model".into(),
                        message,
                    })
            })
            .clone()
    }

    /// A route file read and lowered for this vehicle's width (lanes of
    /// ISO 3888 are sized from it).
    pub fn route(&self, route_file: &Path) -> Result<RouteSetup, ApiError> {
        let analysis = |message: String| ApiError::Analysis {
            file: route_file.to_path_buf(),
            message,
        };
        let veh = self.route_vehicle()?;
        let rf = crate::routes::read_route(route_file).map_err(analysis)?;
        crate::routes::setup(route_file, &rf, crate::routes::vehicle_width_m(&veh.spec))
            .map_err(analysis)
    }

    /// Drives `route` at each of `speeds_mps` with the preview rider (one
    /// gain schedule over all the speeds), on `threads` threads; results in
    /// speed order whatever the thread count. A run that fails is an `Err`
    /// in its slot (naming the route and speed) and the others go on; the
    /// outer error is a schedule that cannot be designed.
    pub fn drive(
        &self,
        route: &RouteSetup,
        speeds_mps: &[f64],
        threads: usize,
    ) -> Result<Vec<Result<RouteRun, String>>, ApiError> {
        let veh = self.route_vehicle()?;
        crate::routes::drive_with(&veh, route, speeds_mps, threads).map_err(|message| {
            ApiError::Analysis {
                file: self.path.clone(),
                message,
            }
        })
    }
}
