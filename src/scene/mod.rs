//! Scenes: builders that turn a description into a world.

pub mod bed;
pub mod bed_cache;
pub mod bed_file;
pub mod bed_folder;
pub mod bench;
pub mod calibrate;
pub mod catalog;
pub mod cobweb;
pub mod cobweb_lander;
pub mod compress;
pub mod core;
pub mod custom_bed;
pub mod file;
pub mod foils;
pub mod footpad;
pub mod four_leg;
pub mod graded;
pub mod hex_block;
pub mod honeycomb;
pub mod lander;
pub mod pack;
pub mod penetrate;
pub mod regolith;
pub mod repose;
pub mod spec;
