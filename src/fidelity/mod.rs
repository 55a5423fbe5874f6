//! The fidelity ladder: the analytic level (calibrated crush and bearing laws under a tilted
//! footpad, behind the DEM coupling's interface) and the switch between levels.

mod analytic;
mod bearing_law;
mod crush_law;
mod full_scale;
mod level;
mod model;
mod params;
mod patch;
mod scenes;

pub use analytic::{AnalyticModel, AnalyticParams, Buffer, MAX_SUBSTEPS};
pub use bearing_law::{ground_factor, BearingLaw, LineFit, MU_REGOLITH, UNLOAD_RATIO, V_REG};
pub use crush_law::{CrushLaw, CrushState};
pub use full_scale::FullScale;
pub use level::{Level, LEVELS};
pub use model::Model;
pub use params::{
    cobweb_crush_law, footpad_bearing_law, COBWEB_HEIGHT, COBWEB_RADIUS, FOOTPAD_BEARING,
};
pub use patch::Patch;
pub use scenes::analytic_scene;
