//! Contact laws between spheres, and between a sphere and a body surface.

pub(crate) mod block;
mod hertz_mindlin;
mod rolling;

pub use hertz_mindlin::{
    hertz_mindlin, normal_energy, ContactHistory, ContactKinematics, ContactOutput,
};
