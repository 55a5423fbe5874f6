//! LanderBody: the lander as a 6-DOF rigid body, an FMI 2.0 co-simulation FMU whose outputs are Touchdown.fmu's inputs and whose inputs are its outputs, so a system model connects the two name to name.
#![warn(missing_docs)]

pub mod body;
pub mod ctypes;
pub mod exports;
pub mod instance;
mod state;
pub mod variables;
