//! The bed catalogue: the named regolith beds (their pad, container, grains and zones) and
//! the parameters that identify one settled bed.

use serde::{Deserialize, Serialize};

use super::custom_bed::CustomBed;
use super::graded;
use crate::engine::material::Material;
use crate::engine::EngineError;

/// Grain radius, m.
pub const GRAIN_RADIUS: f64 = 0.005;

/// Bed size.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum BedSize {
    /// A pad of 0.1 m radius over a bed of a few thousand grains.
    Full,
    /// A pad of 0.03 m radius over a few hundred grains, for fast tests.
    Tiny,
    /// The 0.1 m pad over a bed as deep as [`BedSize::Full`]'s and 1.5 times as wide
    /// (6,400 grains), for the cost-against-size benchmark (`touchdown bench scaling`).
    Wide,
    /// The same twice as wide (12,000 grains, a container of 2.6 pad radii).
    Large,
    /// The [`BedSize::Wide`] container filled this many times as deep (2 to 4), for the
    /// depth study of `touchdown scaling`.
    Deep(u8),
    /// A bed this many tenths of a metre deep (2 to 6) whose grains coarsen away from the
    /// pad, as the study's bed did: 5 mm grains within 1.5 pad radii of the axis and one
    /// pad radius of the surface, 10 mm grains elsewhere; its container 1.9 pad radii out.
    Zoned(u8),
    /// [`BedSize::Deep`]`(k)` (k = 1: [`BedSize::Wide`]) with grains (and pad) ten times
    /// stiffer, 500 MPa: does the depth dependence come from the softened grains?
    Stiff(u8),
    /// The `fine` level's bed, the study's: a container five footprint radii across (the
    /// study's five times the lander's radial size), 3.5 deep (0.354 m settled, of the
    /// four aimed at: the lattice fills less than its nominal packing at the wall and the
    /// zones' edges), grains growing stepwise away from the pad ([`FINE_ZONES`]): 90,176
    /// grains under the 0.1 m pad.
    Fine,
    /// The same rule under the tiny scenes' 0.03 m pad ([`FINE_TINY_ZONES`]), for tests.
    FineTiny,
    /// [`BedSize::Fine`] coarse-grained: the same container, depth and zones, every grain
    /// [`COARSE_GRAIN_FACTOR`] times the fine bed's radius, of the same density, friction
    /// and restitution, with the rolling friction recalibrated to the fine bed's bearing
    /// ([`COARSE_GRAINED_ROLLING_FRICTION`]).
    CoarseGrained,
    /// [`BedSize::FineTiny`] coarse-grained by the same rule, for tests.
    CoarseGrainedTiny,
    /// A graded bed a scene file lays out itself ([`CustomBed`]).
    Custom(CustomBed),
}

/// Young's modulus of the [`BedSize::Stiff`] beds' grains over the scenes'.
const STIFF_FACTOR: f64 = 10.0;

/// Grains of a stepwise-coarsened bed ([`BedSize::Zoned`]): the fine zone's extent in pad
/// radii (radially, and down from the surface) and the coarse grains' size over the fine.
const ZONED_FINE_RADIAL: f64 = 1.5;
const ZONED_FINE_DEPTH: f64 = 1.0;
const ZONED_COARSE: f64 = 2.0;

/// The [`BedSize::Fine`] bed's zones, in pad radii (radially, and down from the surface):
/// 2.5 mm grains within 1.5 and 1 (they hold the footprint and its sinkage), 5 mm within 2
/// and 2, 10 mm to the wall (2.5) and the floor (4). (grain radius m, rho, depth).
pub const FINE_ZONES: [(f64, f64, f64); 3] =
    [(0.0025, 1.5, 1.0), (0.005, 2.0, 2.0), (0.01, 2.5, 4.0)];
/// The [`BedSize::FineTiny`] bed's zones under the 0.03 m pad, the same way: 2.5 mm grains
/// (the fine bed's finest) within 1.5 and 1 pad radii, 5 mm to the wall and the floor.
pub const FINE_TINY_ZONES: [(f64, f64, f64); 2] = [(0.0025, 1.5, 1.0), (0.005, 2.5, 4.0)];

/// Grain radius of the coarse-grained beds over the fine beds', zone by zone. Two keeps the
/// finest grains 20 across the 0.1 m pad and cuts the grains eightfold (90,176 to 11,027).
pub const COARSE_GRAIN_FACTOR: f64 = 2.0;

/// Rolling friction of the coarse-grained beds' grains (the study's grains: 0.2). The
/// coarse-graining rule keeps the grains' density, friction 0.44 and restitution 0.7 and
/// changes their size; larger grains under the same pad give way more easily (the cobweb
/// lander's peak overload well under the fine bed's at the study's 0.2), so the rolling
/// friction, which the rule leaves free, is fitted to the fine bed's landings.
pub const COARSE_GRAINED_ROLLING_FRICTION: f64 = 0.3;

impl BedSize {
    /// Radius of the scene's footpad (and of the lander's bearing area), m.
    pub fn pad_radius(self) -> f64 {
        self.dims().0
    }

    /// Radius of the bed's container, m.
    pub fn container_radius(self) -> f64 {
        self.dims().1
    }

    /// (pad radius m, container radius m, grains).
    pub(super) fn dims(self) -> (f64, f64, usize) {
        match self {
            BedSize::Full => (0.1, 0.13, 3000),
            BedSize::Tiny => (0.03, 0.045, 300),
            // Grains in proportion to the container's area: the same depth.
            BedSize::Wide => (0.1, 0.19, 6400),
            BedSize::Large => (0.1, 0.26, 12_000),
            BedSize::Deep(k) => (0.1, 0.19, 6400 * k.clamp(1, 4) as usize),
            // The grain count follows from the depth: see `zoned_grains`.
            BedSize::Zoned(_) => (0.1, 0.19, 0),
            BedSize::Stiff(k) => (0.1, 0.19, 6400 * k.clamp(1, 4) as usize),
            BedSize::Fine => (0.1, 0.1 * FINE_ZONES[2].1, 0),
            BedSize::FineTiny => (0.03, 0.03 * FINE_TINY_ZONES[1].1, 0),
            BedSize::CoarseGrained => (0.1, 0.1 * FINE_ZONES[2].1, 0),
            BedSize::CoarseGrainedTiny => (0.03, 0.03 * FINE_TINY_ZONES[1].1, 0),
            BedSize::Custom(c) => (c.pad_radius, c.container_radius, 0),
        }
    }

    /// The graded zones (finest first) and settled depth (m) of a bed built that way.
    pub(super) fn graded(self) -> Option<(Vec<graded::Zone>, f64)> {
        let pad_r = self.pad_radius();
        let zones_scaled = |table: &[(f64, f64, f64)], grain: f64| -> (Vec<graded::Zone>, f64) {
            let z = table
                .iter()
                .map(|&(radius, rho, depth)| graded::Zone {
                    radius: radius * grain,
                    rho: rho * pad_r,
                    depth: depth * pad_r,
                })
                .collect();
            (z, table[table.len() - 1].2 * pad_r)
        };
        let zones = |table: &[(f64, f64, f64)]| zones_scaled(table, 1.0);
        match self {
            BedSize::Zoned(k) => {
                let depth = 0.1 * k.clamp(2, 6) as f64;
                let z = vec![
                    graded::Zone {
                        radius: GRAIN_RADIUS,
                        rho: ZONED_FINE_RADIAL * pad_r,
                        depth: ZONED_FINE_DEPTH * pad_r,
                    },
                    graded::Zone {
                        radius: ZONED_COARSE * GRAIN_RADIUS,
                        rho: f64::INFINITY,
                        depth: f64::INFINITY,
                    },
                ];
                Some((z, depth))
            }
            BedSize::Fine => Some(zones(&FINE_ZONES)),
            BedSize::FineTiny => Some(zones(&FINE_TINY_ZONES)),
            BedSize::CoarseGrained => Some(zones_scaled(&FINE_ZONES, COARSE_GRAIN_FACTOR)),
            BedSize::CoarseGrainedTiny => Some(zones_scaled(&FINE_TINY_ZONES, COARSE_GRAIN_FACTOR)),
            BedSize::Custom(c) => {
                let zs = c.zones();
                let z = zs
                    .iter()
                    .enumerate()
                    .map(|(k, z)| {
                        let last = k + 1 == zs.len();
                        graded::Zone {
                            radius: z[0],
                            rho: if last { f64::INFINITY } else { z[1] },
                            depth: if last { f64::INFINITY } else { z[2] },
                        }
                    })
                    .collect();
                Some((z, c.depth))
            }
            _ => None,
        }
    }

    /// The bed's grains: the scenes' regolith, ten times as stiff in a [`BedSize::Stiff`]
    /// bed, with the bed's rolling friction.
    pub fn grain_material(self) -> Material {
        Material {
            young: regolith().young
                * if matches!(self, BedSize::Stiff(_)) {
                    STIFF_FACTOR
                } else {
                    1.0
                },
            rolling_friction: self.grain_rolling_friction(),
            ..regolith()
        }
    }

    /// Rolling friction of the bed's grains.
    pub fn grain_rolling_friction(self) -> f64 {
        match self {
            BedSize::CoarseGrained | BedSize::CoarseGrainedTiny => COARSE_GRAINED_ROLLING_FRICTION,
            BedSize::Custom(c) => c.rolling_friction,
            _ => regolith().rolling_friction,
        }
    }

    /// Longest its pour settles, s simulated: a scene file's bed may ask for longer.
    pub fn settle_s(self) -> f64 {
        match self {
            BedSize::Custom(c) => c.settle_s,
            _ => super::custom_bed::DEFAULT_SETTLE_S,
        }
    }

    /// The raised middle part of a laid-out bed that has one.
    pub(super) fn raised(self) -> Option<graded::Raised> {
        match self {
            BedSize::Custom(c) => c.raised(),
            _ => None,
        }
    }

    /// The bed's name, as scene files (`[bed] size`) and the bed cache's file names give it.
    pub fn name(self) -> String {
        match self {
            BedSize::Full => "full".into(),
            BedSize::Tiny => "tiny".into(),
            BedSize::Wide => "wide".into(),
            BedSize::Large => "large".into(),
            BedSize::Deep(k) => format!("deep{k}"),
            BedSize::Zoned(k) => format!("zoned{k}"),
            BedSize::Stiff(k) => format!("stiff{k}"),
            BedSize::Fine => "fine".into(),
            BedSize::FineTiny => "fine-tiny".into(),
            BedSize::CoarseGrained => "coarse-grained".into(),
            BedSize::CoarseGrainedTiny => "coarse-grained-tiny".into(),
            BedSize::Custom(c) => c.name(),
        }
    }

    /// Whether this is a `fine` level's bed.
    pub fn is_fine(self) -> bool {
        matches!(self, BedSize::Fine | BedSize::FineTiny)
    }

    /// The `coarse` level's bed for a scene on this one: the scenes' beds ([`BedSize::Full`]
    /// and [`BedSize::Tiny`]) coarse-grained from the fine level's under the same pad, the
    /// rung recalibrated to fine's landings; any other bed (a study's, or one a scene file
    /// lays out) is taken as named.
    pub fn coarse(self) -> BedSize {
        match self {
            BedSize::Full => BedSize::CoarseGrained,
            BedSize::Tiny => BedSize::CoarseGrainedTiny,
            other => other,
        }
    }

    /// This graded bed enlarged `scale` times in radius and depth about the same pad, as a
    /// laid-out bed ([`CustomBed`]): the same zones of grains under the footprint (the last
    /// fills the larger rest), the same grains and rolling friction, a pour allowed
    /// `scale` times as long to settle (its top grains fall that much further). What the
    /// convergence check (`touchdown study --bed-scale`) lands on; a scale of 1 is the bed
    /// itself.
    pub fn scaled(self, scale: f64) -> Result<BedSize, String> {
        if !(scale.is_finite() && (1.0..=4.0).contains(&scale)) {
            return Err(format!(
                "bed scale must lie in [1, 4] (the bed enlarged in depth and radius), got {scale}"
            ));
        }
        if scale == 1.0 {
            return Ok(self);
        }
        let (zones, depth) = self.graded().ok_or_else(|| {
            format!(
                "bed '{}' is not graded in zones, so it has no enlarged form: a bed scale \
                 applies to the coarse-grained, fine and laid-out beds",
                self.name()
            )
        })?;
        if zones.len() > super::custom_bed::MAX_ZONES {
            return Err(format!(
                "bed '{}' has too many zones to enlarge",
                self.name()
            ));
        }
        let (pad, container, _) = self.dims();
        let mut c = CustomBed {
            pad_radius: pad,
            container_radius: container * scale,
            depth: depth * scale,
            zones: [[0.0; 3]; super::custom_bed::MAX_ZONES],
            zone_count: zones.len() as u8,
            raised: match self {
                BedSize::Custom(c) => c.raised,
                _ => [0.0; 2],
            },
            rolling_friction: self.grain_rolling_friction(),
            settle_s: self.settle_s() * scale,
        };
        for (k, z) in zones.iter().enumerate() {
            c.zones[k] = if k + 1 == zones.len() {
                [z.radius, f64::INFINITY, f64::INFINITY]
            } else {
                [z.radius, z.rho, z.depth]
            };
        }
        c.validate()?;
        Ok(BedSize::Custom(c))
    }

    /// The `fine` level's bed for a scene on this one: the study's graded bed under the
    /// same pad. A scene file's own bed has none: the file already says how fine it is.
    pub fn fine(self) -> Option<BedSize> {
        match self {
            BedSize::Tiny | BedSize::FineTiny | BedSize::CoarseGrainedTiny => {
                Some(BedSize::FineTiny)
            }
            BedSize::Custom(_) => None,
            _ => Some(BedSize::Fine),
        }
    }
}

/// The bed names [`BedSize::name`] gives.
const BED_NAMES: &str = "tiny, full, wide, large, deep2..deep4, zoned2..zoned6, stiff1..stiff4, \
                         fine, fine-tiny, coarse-grained, coarse-grained-tiny";

impl std::str::FromStr for BedSize {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let numbered = |prefix: &str, lo: u8, hi: u8| -> Option<Result<u8, String>> {
            let k = s.strip_prefix(prefix)?;
            Some(match k.parse::<u8>() {
                Ok(k) if (lo..=hi).contains(&k) => Ok(k),
                _ => Err(format!(
                    "'{s}': {prefix} beds run from {prefix}{lo} to {prefix}{hi}"
                )),
            })
        };
        Ok(match s {
            "full" => BedSize::Full,
            "tiny" => BedSize::Tiny,
            "wide" => BedSize::Wide,
            "large" => BedSize::Large,
            "fine" => BedSize::Fine,
            "fine-tiny" => BedSize::FineTiny,
            "coarse-grained" => BedSize::CoarseGrained,
            "coarse-grained-tiny" => BedSize::CoarseGrainedTiny,
            _ => {
                if let Some(k) = numbered("deep", 2, 4) {
                    BedSize::Deep(k?)
                } else if let Some(k) = numbered("zoned", 2, 6) {
                    BedSize::Zoned(k?)
                } else if let Some(k) = numbered("stiff", 1, 4) {
                    BedSize::Stiff(k?)
                } else {
                    return Err(format!("unknown bed '{s}'; the beds are {BED_NAMES}"));
                }
            }
        })
    }
}

/// What a footpad scene is built from; equal parameters give a bit-identical world.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FootpadParams {
    /// Random seed of the grain placement.
    pub seed: u64,
    /// Terrain slope, deg: the terrain is tilted about the world y axis.
    pub slope_deg: f64,
    /// Gravity, m/s2 (magnitude, pointing down the world z axis).
    pub gravity: f64,
    /// Bed size.
    pub size: BedSize,
}

impl Default for FootpadParams {
    fn default() -> Self {
        Self {
            seed: 1,
            slope_deg: 0.0,
            gravity: 1.62,
            size: BedSize::Full,
        }
    }
}

impl FootpadParams {
    /// The tiny bed with this seed, flat, under lunar gravity.
    pub fn tiny(seed: u64) -> Self {
        Self {
            seed,
            size: BedSize::Tiny,
            ..Default::default()
        }
    }

    /// Checks the ranges, naming the parameter.
    pub fn validate(&self) -> Result<(), EngineError> {
        if let BedSize::Custom(c) = &self.size {
            c.validate().map_err(EngineError::InvalidParameter)?;
        }
        if !(self.slope_deg.is_finite() && self.slope_deg.abs() <= 30.0) {
            return Err(EngineError::InvalidParameter(format!(
                "slope must lie in [-30, 30] deg, got {}",
                self.slope_deg
            )));
        }
        if self.gravity == 0.0 {
            return Err(EngineError::InvalidParameter(
                "gravity 0: this scene lies on a regolith bed, which is poured and settled \
                 under gravity and cannot settle without it; give a gravity above 0, or use \
                 a scene without a bed (hex-block)"
                    .into(),
            ));
        }
        if !(self.gravity.is_finite() && self.gravity > 0.0 && self.gravity <= 30.0) {
            return Err(EngineError::InvalidParameter(format!(
                "gravity must lie in (0, 30] m/s2, got {}",
                self.gravity
            )));
        }
        Ok(())
    }
}

/// Lunar regolith grains, with the stiffness lowered to keep the time step affordable: the
/// study's regolith of [`crate::scene::regolith::regolith_material`].
pub fn regolith() -> Material {
    crate::scene::regolith::regolith_material()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::vec3::*;
    use rand::SeedableRng;

    #[test]
    fn zoned_lattice_puts_fine_grains_under_the_pad_and_none_overlap() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
        let (pad_r, cont_r) = (0.1, 0.26);
        let (zones, depth) = BedSize::Zoned(2).graded().unwrap();
        let g = graded::grains(&zones, cont_r, depth, None, &mut rng);
        let h = graded::pour_height(depth);
        let (fine, coarse): (Vec<_>, Vec<_>) = g.iter().partition(|(_, r)| *r == GRAIN_RADIUS);
        assert_eq!(fine.len() + coarse.len(), g.len());
        assert!(coarse
            .iter()
            .all(|(_, r)| *r == ZONED_COARSE * GRAIN_RADIUS));
        // Fine grains only in the fine zone: near the axis, in the top pad radius (stretched
        // as poured); coarse ones fill the rest and the bottom.
        let top = h - ZONED_FINE_DEPTH * pad_r * h / depth;
        for (x, _) in &fine {
            assert!(
                x[0].hypot(x[1]) < ZONED_FINE_RADIAL * pad_r && x[2] > top,
                "{x:?}"
            );
        }
        assert!(coarse.iter().any(|(x, _)| x[2] < 0.05));
        assert!(coarse
            .iter()
            .any(|(x, _)| x[0].hypot(x[1]) > 0.2 && x[2] > top));
        // Each zone holds about its volume's share at the lattice's packing (0.344).
        let vol = |r: f64| 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
        let fine_bulk = std::f64::consts::PI * (ZONED_FINE_RADIAL * pad_r).powi(2) * (h - top);
        let packing = fine.len() as f64 * vol(GRAIN_RADIUS) / fine_bulk;
        assert!((0.25..0.4).contains(&packing), "fine packing {packing}");
        // Nothing overlaps and everything is inside the container.
        for (i, (a, ra)) in g.iter().enumerate() {
            assert!(a[0].hypot(a[1]) + ra <= cont_r && a[2] - ra > 0.0);
            for (b, rb) in &g[i + 1..] {
                assert!(norm(sub(*a, *b)) >= ra + rb, "{a:?} {b:?}");
            }
        }
    }

    /// The fine bed is the study's size: about 100,000 grains (it had 100,000 of one size),
    /// a container five footprint radii across, the finest grains under the footprint.
    #[test]
    fn fine_bed_is_the_studys_size() {
        let size = BedSize::Fine;
        let pad_r = size.pad_radius();
        assert!((size.container_radius() - 2.5 * pad_r).abs() < 1e-12);
        let (zones, depth) = size.graded().unwrap();
        assert!((depth - 4.0 * pad_r).abs() < 1e-12);
        let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
        let g = graded::grains(&zones, size.container_radius(), depth, None, &mut rng);
        assert!((85_000..115_000).contains(&g.len()), "{} grains", g.len());
        let h = graded::pour_height(depth);
        let top: Vec<_> = g
            .iter()
            .filter(|(x, _)| x[0].hypot(x[1]) < pad_r && x[2] > h - 0.02)
            .collect();
        assert!(top.len() > 1000 && top.iter().all(|(_, r)| *r == FINE_ZONES[0].0));
        assert_eq!(size.fine(), Some(BedSize::Fine));
        assert_eq!(BedSize::Tiny.fine(), Some(BedSize::FineTiny));
        assert!(size.is_fine() && !BedSize::Full.is_fine());
    }

    /// The coarse-grained bed is the fine bed's layout (container, depth, zone bounds) with
    /// every grain twice the radius: about an eighth of the grains (the settled beds: 90,176
    /// and 11,027; the lattice thins at the wall and the zones' edges in proportion to the
    /// grain, so 8 within a quarter; in the tiny container, 7.5 coarse grains in radius, it
    /// thins to a tenth), and its grains carry the recalibrated rolling friction.
    #[test]
    fn coarse_grained_bed_is_the_fine_layout_with_twice_the_grain() {
        for (cg, fine) in [
            (BedSize::CoarseGrained, BedSize::Fine),
            (BedSize::CoarseGrainedTiny, BedSize::FineTiny),
        ] {
            assert_eq!(cg.pad_radius(), fine.pad_radius());
            assert_eq!(cg.container_radius(), fine.container_radius());
            let ((zc, dc), (zf, df)) = (cg.graded().unwrap(), fine.graded().unwrap());
            assert_eq!(dc, df);
            assert_eq!(zc.len(), zf.len());
            for (c, f) in zc.iter().zip(&zf) {
                assert_eq!((c.rho, c.depth), (f.rho, f.depth));
                assert_eq!(c.radius, COARSE_GRAIN_FACTOR * f.radius);
            }
            assert_eq!(cg.fine(), Some(fine));
            assert!(!cg.is_fine());
            assert_eq!(cg.name().parse::<BedSize>().unwrap(), cg);
            assert_eq!(cg.grain_rolling_friction(), COARSE_GRAINED_ROLLING_FRICTION);
        }
        assert_eq!(
            BedSize::Fine.grain_rolling_friction(),
            regolith().rolling_friction
        );
        // The coarse level coarse-grains the scenes' own beds and takes any other as named.
        assert_eq!(BedSize::Full.coarse(), BedSize::CoarseGrained);
        assert_eq!(BedSize::Tiny.coarse(), BedSize::CoarseGrainedTiny);
        for named in [
            BedSize::Fine,
            BedSize::CoarseGrained,
            BedSize::Wide,
            BedSize::Deep(2),
        ] {
            assert_eq!(named.coarse(), named);
        }
        // A laid-out bed's default rolling friction is the study's grains'.
        assert_eq!(
            crate::scene::custom_bed::DEFAULT_ROLLING_FRICTION,
            regolith().rolling_friction
        );
        let count = |size: BedSize| {
            let (zones, depth) = size.graded().unwrap();
            let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
            graded::grains(&zones, size.container_radius(), depth, None, &mut rng).len() as f64
        };
        let ratio = count(BedSize::Fine) / count(BedSize::CoarseGrained);
        assert!(
            (6.0..10.0).contains(&ratio),
            "fine / coarse-grained {ratio}"
        );
    }

    /// The convergence check's bed: the coarse level's bed 1.5 times as wide and as deep,
    /// with the same zones of finer grains under the same pad, the coarsest grains filling
    /// the rest, the pour given 1.5 times as long; 1 is the bed itself, and a bed without
    /// zones or a scale outside [1, 4] is refused.
    #[test]
    fn an_enlarged_bed_keeps_its_zones_under_the_pad() {
        let b = BedSize::CoarseGrained;
        let BedSize::Custom(c) = b.scaled(1.5).unwrap() else {
            panic!("a laid-out bed")
        };
        let (zones, depth) = b.graded().unwrap();
        let (pad, container, _) = b.dims();
        assert_eq!(c.pad_radius, pad);
        assert!((c.container_radius - 1.5 * container).abs() < 1e-12);
        assert!((c.depth - 1.5 * depth).abs() < 1e-12);
        assert_eq!(c.zones().len(), zones.len());
        for (k, z) in zones.iter().enumerate() {
            assert_eq!(c.zones()[k][0], z.radius);
            if k + 1 < zones.len() {
                assert_eq!((c.zones()[k][1], c.zones()[k][2]), (z.rho, z.depth));
            }
        }
        assert_eq!(c.rolling_friction, b.grain_rolling_friction());
        assert!((c.settle_s - 1.5 * b.settle_s()).abs() < 1e-12);
        assert_eq!(b.scaled(1.0).unwrap(), b);
        assert!(BedSize::Full
            .scaled(1.5)
            .unwrap_err()
            .contains("not graded"));
        assert!(b.scaled(0.5).unwrap_err().contains("[1, 4]"));
        assert!(b.scaled(f64::NAN).is_err());
    }
}
