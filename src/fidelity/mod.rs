//! The fidelity ladder's analytic level: calibrated crush and bearing laws under a tilted
//! footpad, behind the DEM coupling's interface.

mod analytic;
mod bearing_law;
mod crush_law;
pub mod master;
mod params;
mod patch;

pub use analytic::{AnalyticModel, AnalyticParams, Buffer, MAX_SUBSTEPS};
pub use bearing_law::{BearingLaw, LineFit, MU_REGOLITH, UNLOAD_RATIO, V_REG};
pub use crush_law::{CrushLaw, CrushState};
pub use params::{
    cobweb_crush_law, footpad_bearing_law, COBWEB_HEIGHT, COBWEB_RADIUS, FOOTPAD_BEARING,
};
pub use patch::Patch;
