//! Body geometry and where a sphere touches it.

use serde::{Deserialize, Serialize};

use super::mesh::{MeshHit, TriMesh};
use super::Frame;
use crate::engine::vec3::*;
use crate::engine::EngineError;

/// Geometry of a body, in its own frame (z is the axis of cylinders and disks and the
/// outward normal of a plane).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub enum Shape {
    /// The half-space z <= 0; particles live above it.
    Plane,
    /// A solid box of half extents `half`, m.
    Box {
        /// Half extents along x, y, z, m.
        half: V3,
    },
    /// A cylinder of `radius` and `half_height` about z, m. With `wall`, a thin shell with
    /// open ends (a container's side, a housing), met from either side and at its rims;
    /// otherwise a solid with flat caps.
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Half height, m.
        half_height: f64,
        /// True for a container wall.
        wall: bool,
    },
    /// A flat two-sided disk of `radius` in the plane z = 0, m.
    Disk {
        /// Radius, m.
        radius: f64,
    },
    /// A triangle mesh, two-sided.
    Mesh(TriMesh),
}

/// Where a sphere touches a body surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// Contact point on the surface, world frame, m.
    pub point: V3,
    /// Unit normal from the particle towards the body, world frame.
    pub n: V3,
    /// Overlap, m (> 0).
    pub delta: f64,
    /// Which feature (a triangle of a mesh; 0 for primitives), to keep contact history apart.
    pub feature: u32,
}

impl Shape {
    /// Checks sizes are positive and finite, naming the body.
    pub fn validate(&self, name: &str) -> Result<(), EngineError> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        let ok = match self {
            Shape::Plane | Shape::Mesh(_) => true,
            Shape::Box { half } => half.iter().all(|&h| pos(h)),
            Shape::Cylinder {
                radius,
                half_height,
                ..
            } => pos(*radius) && pos(*half_height),
            Shape::Disk { radius } => pos(*radius),
        };
        if ok {
            Ok(())
        } else {
            Err(EngineError::InvalidParameter(format!(
                "body '{name}': shape sizes must be positive and finite"
            )))
        }
    }

    /// Radius of a sphere about the body origin that holds the whole shape (None: unbounded).
    pub fn bound_radius(&self) -> Option<f64> {
        match self {
            Shape::Plane => None,
            Shape::Box { half } => Some(norm(*half)),
            Shape::Cylinder {
                radius,
                half_height,
                ..
            } => Some((radius * radius + half_height * half_height).sqrt()),
            Shape::Disk { radius } => Some(*radius),
            Shape::Mesh(m) => {
                let (lo, hi) = m.aabb();
                let far = [0, 1, 2].map(|k| lo[k].abs().max(hi[k].abs()));
                Some(norm(far))
            }
        }
    }

    /// Appends the contacts of a sphere at world position `x`, radius `r`, with this shape
    /// placed at `origin` with rotation `frame`. `hits` is scratch for meshes.
    #[inline]
    pub(crate) fn sphere_contacts(
        &self,
        frame: &Frame,
        origin: V3,
        x: V3,
        r: f64,
        hits: &mut Vec<MeshHit>,
        out: &mut Vec<SurfacePoint>,
    ) {
        let rel = sub(x, origin);
        if let Some(b) = self.bound_radius() {
            if norm2(rel) > (b + r) * (b + r) {
                return;
            }
        }
        let q = frame.inv_rotate(rel);
        // Each arm gives the closest surface point `c` in the body frame and the overlap;
        // the normal is from the particle centre to `c` (or the face normal if inside).
        let mut push = |c: V3, n_local: V3, delta: f64, feature: u32| {
            if delta > 0.0 {
                out.push(SurfacePoint {
                    point: add(origin, frame.rotate(c)),
                    n: frame.rotate(n_local),
                    delta,
                    feature,
                });
            }
        };
        match self {
            Shape::Plane => {
                if q[2] < r {
                    push([q[0], q[1], 0.0], [0.0, 0.0, -1.0], r - q[2], 0);
                }
            }
            Shape::Box { half } => {
                let c = [0, 1, 2].map(|k| q[k].clamp(-half[k], half[k]));
                let d = sub(q, c);
                let dist = norm(d);
                if dist > 0.0 {
                    push(c, scale(d, -1.0 / dist), r - dist, 0);
                } else {
                    // Centre inside: leave through the nearest face.
                    let (mut k, mut depth) = (0, f64::INFINITY);
                    for a in 0..3 {
                        let dd = half[a] - q[a].abs();
                        if dd < depth {
                            depth = dd;
                            k = a;
                        }
                    }
                    let mut c = q;
                    let s = if q[k] >= 0.0 { 1.0 } else { -1.0 };
                    c[k] = s * half[k];
                    let mut n = [0.0; 3];
                    n[k] = -s;
                    push(c, n, r + depth, 0);
                }
            }
            Shape::Cylinder {
                radius,
                half_height,
                wall,
            } => {
                let rho = (q[0] * q[0] + q[1] * q[1]).sqrt();
                if *wall {
                    // A thin shell, met from either side and at its rims: the contact is
                    // with the nearest point of the generating segment (rho = R, |z| <= h),
                    // so the force is continuous wherever a particle is (a housing's rim
                    // sweeps past grains outside it).
                    if rho > 0.0 {
                        let u = [q[0] / rho, q[1] / rho, 0.0];
                        let cz = q[2].clamp(-half_height, *half_height);
                        let c = [u[0] * radius, u[1] * radius, cz];
                        let d = sub(c, q);
                        let dist = norm(d);
                        if dist > 0.0 {
                            push(c, scale(d, 1.0 / dist), r - dist, 0);
                        } else {
                            push(c, u, r, 0);
                        }
                    }
                } else {
                    let cz = q[2].clamp(-half_height, *half_height);
                    let (cx, cy) = if rho > *radius {
                        (q[0] * radius / rho, q[1] * radius / rho)
                    } else {
                        (q[0], q[1])
                    };
                    let c = [cx, cy, cz];
                    let d = sub(q, c);
                    let dist = norm(d);
                    if dist > 0.0 {
                        push(c, scale(d, -1.0 / dist), r - dist, 0);
                    } else {
                        let side = radius - rho;
                        let cap = half_height - q[2].abs();
                        if side < cap && rho > 0.0 {
                            let u = [q[0] / rho, q[1] / rho, 0.0];
                            push(
                                [u[0] * radius, u[1] * radius, q[2]],
                                scale(u, -1.0),
                                r + side,
                                0,
                            );
                        } else {
                            let s = if q[2] >= 0.0 { 1.0 } else { -1.0 };
                            push([q[0], q[1], s * half_height], [0.0, 0.0, -s], r + cap, 0);
                        }
                    }
                }
            }
            Shape::Disk { radius } => {
                let rho = (q[0] * q[0] + q[1] * q[1]).sqrt();
                let c = if rho > *radius {
                    [q[0] * radius / rho, q[1] * radius / rho, 0.0]
                } else {
                    [q[0], q[1], 0.0]
                };
                let d = sub(q, c);
                let dist = norm(d);
                if dist > 0.0 {
                    push(c, scale(d, -1.0 / dist), r - dist, 0);
                }
            }
            Shape::Mesh(m) => {
                m.sphere_contacts(q, r, hits);
                for h in hits.iter() {
                    let d = sub(q, h.point);
                    let dist = norm(d);
                    if dist > 0.0 {
                        push(h.point, scale(d, -1.0 / dist), r - dist, h.feature);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    fn contacts(s: &Shape, x: V3, r: f64) -> Vec<SurfacePoint> {
        let f = Frame::of(&UnitQuaternion::identity());
        let mut out = Vec::new();
        s.sphere_contacts(&f, [0.0; 3], x, r, &mut Vec::new(), &mut out);
        out
    }

    #[test]
    fn plane_overlap_and_normal() {
        let c = contacts(&Shape::Plane, [1.0, 2.0, 0.4], 0.5);
        assert_eq!(c.len(), 1);
        assert!((c[0].delta - 0.1).abs() < 1e-12);
        assert_eq!(c[0].n, [0.0, 0.0, -1.0]);
        assert!(contacts(&Shape::Plane, [0.0, 0.0, 0.6], 0.5).is_empty());
    }

    #[test]
    fn box_edge_and_inside() {
        let b = Shape::Box { half: [1.0; 3] };
        let c = contacts(&b, [1.2, 0.0, 1.2], 0.5);
        assert_eq!(c.len(), 1);
        assert!((c[0].delta - (0.5 - 0.08f64.sqrt())).abs() < 1e-12);
        let c = contacts(&b, [0.0, 0.0, 0.9], 0.5);
        assert!((c[0].delta - 0.6).abs() < 1e-12);
        assert_eq!(c[0].n, [0.0, 0.0, -1.0]);
    }

    #[test]
    fn wall_keeps_particles_inside() {
        let w = Shape::Cylinder {
            radius: 1.0,
            half_height: 1.0,
            wall: true,
        };
        assert!(contacts(&w, [0.0, 0.0, 0.0], 0.1).is_empty());
        let c = contacts(&w, [0.95, 0.0, 0.0], 0.1);
        assert!((c[0].delta - 0.05).abs() < 1e-12);
        assert_eq!(c[0].n, [1.0, 0.0, 0.0]);
        // From outside it pushes outwards; far outside, nothing (a housing sweeping past
        // grains must not reach them).
        let c = contacts(&w, [1.05, 0.0, 0.0], 0.1);
        assert!((c[0].delta - 0.05).abs() < 1e-12);
        assert_eq!(c[0].n, [-1.0, 0.0, 0.0]);
        assert!(contacts(&w, [1.5, 0.0, 0.0], 0.1).is_empty());
        // Below the rim, the rim's edge: overlap r - distance to the edge circle.
        let c = contacts(&w, [1.0, 0.0, -1.06], 0.1);
        assert!((c[0].delta - 0.04).abs() < 1e-12);
        assert_eq!(c[0].n, [0.0, 0.0, 1.0]);
        assert!(contacts(&w, [1.0, 0.0, -1.2], 0.1).is_empty());
    }

    #[test]
    fn disk_rim() {
        let d = Shape::Disk { radius: 1.0 };
        let c = contacts(&d, [1.1, 0.0, 0.0], 0.2);
        assert!((c[0].delta - 0.1).abs() < 1e-12);
        assert!(contacts(&d, [0.5, 0.0, 0.3], 0.2).is_empty());
    }
}
