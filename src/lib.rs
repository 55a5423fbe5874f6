//! Touchdown: a DEM contact model of a lunar lander's crushable honeycomb buffer landing on
//! regolith, packaged as an FMI 2.0 co-simulation FMU.
#![warn(missing_docs)]

pub mod engine;
pub mod world;

pub use world::{World, WorldSettings};
