//! A regolith bed a scene file lays out itself (`[bed]` with `pad_radius_m`,
//! `container_radius_m`, `depth_m` and `zones`) rather than naming one of the settled sizes:
//! the study's stepwise-graded bed at whatever scale a lander needs.
//!
//! The zones run finest first, each the region within `rho_m` of the axis and `depth_m` of
//! the surface less the finer zones' ([`super::graded`]); the last, without bounds, fills
//! the rest of the container. The bed is settled and cached like every other
//! ([`super::bed_cache::cached`]), under a name made of a checksum of its numbers.

use serde::{Deserialize, Serialize};

/// Most zones a bed may have.
pub const MAX_ZONES: usize = 4;

/// Most grains a bed may hold, estimated before it is poured: the study's fine bed of
/// 90,176 grains takes tens of minutes to settle, so this is hours.
pub const MAX_GRAINS: f64 = 400_000.0;

/// Settled packing fraction the grain estimate assumes (the scenes' beds settle at 0.55-0.6).
const PACKING: f64 = 0.58;

/// A bed's geometry, m; compared and hashed by its bits, so that it can key the bed cache.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct CustomBed {
    /// The lander's plate (footpad) radius: the footprint the bed is placed under.
    pub pad_radius: f64,
    /// Radius of the container.
    pub container_radius: f64,
    /// Settled depth aimed at.
    pub depth: f64,
    /// (grain radius, rho bound, depth bound) of each zone, finest first; the last zone's
    /// bounds are infinite. Only the first `zone_count` are used.
    pub zones: [[f64; 3]; MAX_ZONES],
    /// How many zones.
    pub zone_count: u8,
    /// A raised middle part: its radius and settled height above the rest of the surface;
    /// zero height: none.
    pub raised: [f64; 2],
    /// The grains' rolling friction: the study's 0.2 ([`DEFAULT_ROLLING_FRICTION`]), or
    /// another where a coarse-grained bed is recalibrated to a finer one's bearing (the
    /// coarse-graining rule keeps density, friction and restitution; rolling friction is
    /// what it tunes).
    pub rolling_friction: f64,
    /// Longest the damped pour may settle, s of simulated time ([`DEFAULT_SETTLE_S`]): a
    /// deep bed's top grains fall through the settling's damping at its terminal speed and
    /// need longer.
    pub settle_s: f64,
}

/// The grains' rolling friction unless a bed says otherwise: the study's regolith's.
pub const DEFAULT_ROLLING_FRICTION: f64 = 0.2;

/// Longest the pour of a bed settles, s of simulated time, unless a scene file's bed says
/// otherwise: what every named bed was settled with.
pub const DEFAULT_SETTLE_S: f64 = 10.0;

/// Longest settling a bed may ask for, s: six times the default, hours for a large bed.
pub const MAX_SETTLE_S: f64 = 60.0;

impl CustomBed {
    /// The used zones, finest first.
    pub fn zones(&self) -> &[[f64; 3]] {
        &self.zones[..self.zone_count as usize]
    }

    /// The raised middle part, if the bed has one.
    pub fn raised(&self) -> Option<super::graded::Raised> {
        (self.raised[1] != 0.0).then_some(super::graded::Raised {
            radius: self.raised[0],
            height: self.raised[1],
        })
    }

    fn bits(&self) -> Vec<u64> {
        let mut b = vec![
            self.pad_radius.to_bits(),
            self.container_radius.to_bits(),
            self.depth.to_bits(),
            self.zone_count as u64,
        ];
        for z in self.zones() {
            b.extend(z.iter().map(|x| x.to_bits()));
        }
        // A flat bed keeps the name it had before beds could be raised.
        if self.raised().is_some() {
            b.extend(self.raised.iter().map(|x| x.to_bits()));
        }
        // And so does a bed of the study's grains.
        if self.rolling_friction.to_bits() != DEFAULT_ROLLING_FRICTION.to_bits() {
            b.push(self.rolling_friction.to_bits());
        }
        // And a bed settled for the default time.
        if self.settle_s.to_bits() != DEFAULT_SETTLE_S.to_bits() {
            b.push(self.settle_s.to_bits());
        }
        b
    }

    /// A short stable name: a CRC-32 of the numbers (file names of the bed cache).
    pub fn name(&self) -> String {
        let bytes: Vec<u8> = self.bits().iter().flat_map(|b| b.to_le_bytes()).collect();
        format!("custom-{:08x}", crc32fast::hash(&bytes))
    }

    /// Grains the bed will hold, estimated from each zone's settled volume.
    pub fn estimated_grains(&self) -> f64 {
        let zs = self.zones();
        let region = |k: usize| -> f64 {
            if k + 1 == zs.len() {
                std::f64::consts::PI * self.container_radius.powi(2) * self.depth
            } else {
                let rho = zs[k][1].min(self.container_radius);
                std::f64::consts::PI * rho * rho * zs[k][2].min(self.depth)
            }
        };
        let mut n = 0.0;
        let mut inner = 0.0;
        let (raised_r, raised_h) = (self.raised[0].min(self.container_radius), self.raised[1]);
        let mut inner_disk = 0.0;
        for (k, z) in zs.iter().enumerate() {
            let v = region(k);
            let grain = 4.0 / 3.0 * std::f64::consts::PI * z[0].powi(3);
            n += (v - inner).max(0.0) * PACKING / grain;
            inner = v;
            // The raised part is as graded as the surface under it, zone by zone outwards.
            let rho = if k + 1 == zs.len() {
                raised_r
            } else {
                zs[k][1].min(raised_r)
            };
            let disk = std::f64::consts::PI * rho * rho * raised_h;
            n += (disk - inner_disk).max(0.0) * PACKING / grain;
            inner_disk = disk.max(inner_disk);
        }
        n
    }

    /// Checks the bed, naming the scene file's key at fault.
    pub fn validate(&self) -> Result<(), String> {
        let pos = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("{key} must be a positive length in m, got {v}"))
            }
        };
        pos("bed.pad_radius_m", self.pad_radius)?;
        pos("bed.container_radius_m", self.container_radius)?;
        pos("bed.depth_m", self.depth)?;
        // Past 1 a grain resists rolling more than a lever of its own radius could carry.
        if !(0.0..=1.0).contains(&self.rolling_friction) {
            return Err(format!(
                "bed.rolling_friction must lie in [0, 1], got {}",
                self.rolling_friction
            ));
        }
        if !(self.settle_s.is_finite() && self.settle_s > 0.0 && self.settle_s <= MAX_SETTLE_S) {
            return Err(format!(
                "bed.settle_s must lie in (0, {MAX_SETTLE_S}] s of simulated time, got {}",
                self.settle_s
            ));
        }
        let zs = self.zones();
        if zs.is_empty() || zs.len() > MAX_ZONES {
            return Err(format!(
                "bed.zones: give 1 to {MAX_ZONES} zones, got {}",
                zs.len()
            ));
        }
        for (k, z) in zs.iter().enumerate() {
            pos(&format!("bed.zones[{k}].grain_radius_m"), z[0])?;
            if k + 1 < zs.len() {
                pos(&format!("bed.zones[{k}].rho_m"), z[1])?;
                pos(&format!("bed.zones[{k}].depth_m"), z[2])?;
            }
            if k > 0 {
                let p = zs[k - 1];
                if z[0] <= p[0] {
                    return Err(format!(
                        "bed.zones[{k}].grain_radius_m {} m is not coarser than zone {}'s {} m: \
                         zones run finest first",
                        z[0],
                        k - 1,
                        p[0]
                    ));
                }
                if k + 1 < zs.len() && (z[1] <= p[1] || z[2] <= p[2]) {
                    return Err(format!(
                        "bed.zones[{k}]: rho_m and depth_m must exceed zone {}'s ({} m, {} m): \
                         each zone holds the finer ones",
                        k - 1,
                        p[1],
                        p[2]
                    ));
                }
            }
        }
        let coarsest = zs[zs.len() - 1][0];
        if self.container_radius < self.pad_radius + 2.0 * coarsest {
            return Err(format!(
                "bed.container_radius_m {} m leaves less than a coarse grain's width between \
                 the pad ({} m) and the wall: it must be at least {} m",
                self.container_radius,
                self.pad_radius,
                self.pad_radius + 2.0 * coarsest
            ));
        }
        if self.depth < 4.0 * coarsest {
            return Err(format!(
                "bed.depth_m {} m is less than two coarse grains deep: it must be at least {} m",
                self.depth,
                4.0 * coarsest
            ));
        }
        if let Some(r) = self.raised() {
            pos("bed.raised.radius_m", r.radius)?;
            pos("bed.raised.height_m", r.height)?;
            if r.radius < self.pad_radius {
                return Err(format!(
                    "bed.raised.radius_m {} m is smaller than the pad ({} m): the pad lands on \
                     the raised part, not on its rim",
                    r.radius, self.pad_radius
                ));
            }
            if r.radius > self.container_radius - 2.0 * coarsest {
                return Err(format!(
                    "bed.raised.radius_m {} m leaves less than a coarse grain's width to the \
                     wall: it must be at most {} m",
                    r.radius,
                    self.container_radius - 2.0 * coarsest
                ));
            }
            if r.height > self.depth {
                return Err(format!(
                    "bed.raised.height_m {} m is more than the bed's depth ({} m)",
                    r.height, self.depth
                ));
            }
        }
        let n = self.estimated_grains();
        if n > MAX_GRAINS {
            return Err(format!(
                "bed: about {n:.0} grains, more than {MAX_GRAINS:.0} (the study's fine bed, \
                 90,176 grains, settles in 23 minutes on two cores): coarsen its zones or \
                 shrink it"
            ));
        }
        Ok(())
    }
}

/// Depth a bed keeps under the deepest footprint, in pad radii. Under a uniformly loaded
/// circle the vertical stress falls to a tenth of the pad's pressure 3.7 radii down
/// (Boussinesq: 1 - (1 + (R/z)^2)^(-3/2) = 0.1), so the study's bed, four radii deep under
/// a pad at the surface, holds that bulb; a pad that sinks carries the bulb down with it.
pub const BULB_DEPTH_PER_PAD: f64 = 4.0;

/// A virgin pressure-sinkage curve per unit area, `p = p0 + k z + k2 z^2` (z the sinkage,
/// m): what the bed-sizing rule needs of a bearing law (the analytic level's
/// `fidelity::BearingLaw` has the same virgin curve).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VirginCurve {
    /// Pressure at the surface, Pa.
    pub p0: f64,
    /// Pressure gradient with sinkage, Pa/m.
    pub k: f64,
    /// Quadratic hardening, Pa/m2.
    pub k2: f64,
}

impl VirginCurve {
    /// Work per unit area (J/m2) of sinking virgin soil to depth `z` (m).
    pub fn work(&self, z: f64) -> f64 {
        let z = z.max(0.0);
        self.p0 * z + 0.5 * self.k * z * z + self.k2 * z * z * z / 3.0
    }
}

/// The coarse level's footpad bearing, fitted to the 0.1 m pad's DEM landings on the
/// coarse-grained bed: the sizing rule's curve here, and the virgin curve the analytic
/// level's footpad law is built from (`fidelity::footpad_bearing_law`, which says how the
/// fit is regenerated). It lives at the scene layer because scene files size beds by it.
pub const COARSE_FOOTPAD_BEARING: VirginCurve = VirginCurve {
    p0: 0.0,
    k: 9.004845114906652e4,
    k2: 1.0249987140709871e7,
};

/// Sinkage, m, at which virgin soil of curve `curve` has taken `energy` J through a
/// circular footprint of `pad_radius` m (the work of the curve over the footprint's area;
/// `None` for a non-positive or non-finite energy or pad).
pub fn sinkage_for_energy(curve: &VirginCurve, pad_radius: f64, energy: f64) -> Option<f64> {
    if !(energy.is_finite() && energy > 0.0 && pad_radius.is_finite() && pad_radius > 0.0) {
        return None;
    }
    let area = std::f64::consts::PI * pad_radius * pad_radius;
    let work = |z: f64| area * curve.work(z);
    // The virgin work grows without bound and monotonically (p >= 0): bracket, then bisect.
    let mut hi = pad_radius;
    while work(hi) < energy {
        hi *= 2.0;
        if !hi.is_finite() {
            return None;
        }
    }
    let mut lo = 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if work(mid) < energy {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi {
            break;
        }
    }
    Some(0.5 * (lo + hi))
}

/// Settled depth, m, that a bed needs under a footprint of `pad_radius` m taking an impact
/// of `energy` J: the sinkage that the coarse level's bearing ([`COARSE_FOOTPAD_BEARING`])
/// gives for that energy, plus [`BULB_DEPTH_PER_PAD`] pad radii of
/// stress bulb below it. At zero energy it is the study's four radii. The law was fitted
/// under a 0.1 m pad: Terzaghi's width term makes a smaller pad's soil softer, so for
/// smaller pads the rule's sinkage is low and the depth is the least that such a bed needs.
pub fn depth_for_impact(pad_radius: f64, energy: f64) -> Option<f64> {
    let s = sinkage_for_energy(&COARSE_FOOTPAD_BEARING, pad_radius, energy)?;
    Some(s + BULB_DEPTH_PER_PAD * pad_radius)
}

impl PartialEq for CustomBed {
    fn eq(&self, other: &Self) -> bool {
        self.bits() == other.bits()
    }
}

impl Eq for CustomBed {}

impl std::hash::Hash for CustomBed {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.bits().hash(state)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sinkage found takes the energy asked through the footprint, to the bisection's
    /// 1e-12 in depth (1e-9 in the energy), and the rule's depth rises with the impact.
    #[test]
    fn the_sinkage_for_an_energy_takes_that_energy() {
        let law = COARSE_FOOTPAD_BEARING;
        let area = std::f64::consts::PI * 0.1 * 0.1;
        for e in [0.5, 50.0, 518.0, 5e4] {
            let s = sinkage_for_energy(&law, 0.1, e).unwrap();
            let w = area * law.work(s);
            assert!((w / e - 1.0).abs() < 1e-9, "{e} J: {s} m takes {w} J");
        }
        let (a, b) = (
            depth_for_impact(0.1, 100.0).unwrap(),
            depth_for_impact(0.1, 200.0).unwrap(),
        );
        assert!(a > 0.4 && b > a, "{a} {b}");
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert_eq!(sinkage_for_energy(&law, 0.1, bad), None, "{bad}");
        }
    }

    fn bed() -> CustomBed {
        CustomBed {
            pad_radius: 0.03,
            container_radius: 0.075,
            depth: 0.12,
            zones: [
                [0.0025, 0.045, 0.03],
                [0.005, f64::INFINITY, f64::INFINITY],
                [0.0; 3],
                [0.0; 3],
            ],
            zone_count: 2,
            raised: [0.0; 2],
            rolling_friction: DEFAULT_ROLLING_FRICTION,
            settle_s: DEFAULT_SETTLE_S,
        }
    }

    /// The estimate against the two beds built by the same rule: fine-tiny (3,524 grains)
    /// and fine (90,176). It assumes a packing of 0.58 where the lattice settles at
    /// 0.55-0.6 and thins at the wall and the zones' edges, so within 25% (measured +9%
    /// and -0.1%).
    #[test]
    fn the_grain_estimate_is_near_the_fine_beds() {
        let n = bed().estimated_grains();
        assert!((n / 3524.0 - 1.0).abs() < 0.25, "{n}");
        assert!(bed().validate().is_ok());
        let fine = CustomBed {
            pad_radius: 0.1,
            container_radius: 0.25,
            depth: 0.4,
            zones: [
                [0.0025, 0.15, 0.1],
                [0.005, 0.2, 0.2],
                [0.01, f64::INFINITY, f64::INFINITY],
                [0.0; 3],
            ],
            zone_count: 3,
            raised: [0.0; 2],
            rolling_friction: DEFAULT_ROLLING_FRICTION,
            settle_s: DEFAULT_SETTLE_S,
        };
        let n = fine.estimated_grains();
        assert!((n / 90_176.0 - 1.0).abs() < 0.25, "{n}");
        assert!(fine.validate().is_ok());
    }

    #[test]
    fn equal_numbers_are_one_bed() {
        assert_eq!(bed(), bed());
        assert_eq!(bed().name(), bed().name());
        let mut b = bed();
        b.depth = 0.1200001;
        assert_ne!(b, bed());
        assert_ne!(b.name(), bed().name());
        // Unused zone slots do not count.
        let mut c = bed();
        c.zones[3] = [1.0; 3];
        assert_eq!(c, bed());
        // Recalibrated grains are another bed; the study's keep the name they had.
        let mut d = bed();
        d.rolling_friction = 0.3;
        assert_ne!(d, bed());
        assert_ne!(d.name(), bed().name());
        // The name the bed had before beds took a rolling friction (its cache file's).
        assert_eq!(bed().name(), "custom-8b32ad0b");
        d.rolling_friction = 1.5;
        assert!(d.validate().unwrap_err().contains("bed.rolling_friction"));
        // A longer settling is another bed; the default keeps the name.
        let mut e = bed();
        e.settle_s = 14.0;
        assert_ne!(e.name(), bed().name());
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, 61.0] {
            e.settle_s = bad;
            assert!(e.validate().unwrap_err().contains("bed.settle_s"), "{bad}");
        }
    }
}
