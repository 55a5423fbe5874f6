//! Scenes: builders that turn a description into a world.

pub mod bench;
pub mod footpad;
pub mod pack;
