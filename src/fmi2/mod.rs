//! The FMI 2.0 co-simulation boundary: the exported C functions, the instance state machine, FMU states and the variable table.

pub mod ctypes;
pub mod exports;
mod instance;
mod log_bridge;
mod state;
pub mod variables;

pub use instance::{bits, mask, resource_path, state_name};
pub use state::FmuState;
pub use variables::{guid, model_description_xml};
