//! Temporary stand-in while mesh.rs is written.
use crate::engine::vec3::V3;
use serde::{Deserialize, Serialize};
/// Stub.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TriMesh {}
/// Stub.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshHit {
    /// Stub.
    pub feature: u32,
    /// Stub.
    pub point: V3,
}
impl TriMesh {
    /// Stub.
    pub fn aabb(&self) -> (V3, V3) {
        ([0.0; 3], [0.0; 3])
    }
    /// Stub.
    pub fn sphere_contacts(&self, _x: V3, _r: f64, out: &mut Vec<MeshHit>) {
        out.clear();
    }
}
