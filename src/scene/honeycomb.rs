//! Hexagonal aluminium honeycomb as bonded spheres, built from a datasheet's numbers.
//!
//! # Lattice
//! Cells are regular hexagons of side `s = D / sqrt(3)` with two walls parallel to x, the
//! ribbon (L) direction; W is y and T (the cell axis, the core's height) is z. Particles of
//! radius `r = s / (2 n)`, `n` particles per cell side, sit on the wall centre lines every
//! `2r` (a node at every hexagon vertex and `n - 1` between) and are stacked every `2r` up
//! the height, `round(H / 2r)` layers, so the modelled height is `2 r layers`. A particle
//! is bonded to its neighbours along its wall and to those above and below it (pairs found
//! by [`BondSet::bond_within`] with a gap of 0.1 r, filtered to exactly those pairs): a
//! block of `S` wall segments, `C` columns and `N` layers has `S N + C (N - 1)` bonds.
//! The block is the part of the tiling whose segments lie wholly inside the footprint
//! `[-Lx/2, Lx/2] x [-Ly/2, Ly/2]`, centred on a cell; pieces cut off from the main block
//! at its rim are dropped.
//!
//! # Double walls
//! The walls parallel to L are two foils glued together. They are modelled with the same
//! single row of particles as the other walls, and their bonds (and mass) are those of a
//! wall of thickness `2t`: twice the axial stiffness, eight times the bending stiffness of a
//! single foil, as a glued pair behaves.
//!
//! # Mass
//! Each particle carries the foil it stands for: a column of nodes carries
//! `a = sum over its wall segments of (segment length / 2) t_wall` of foil per unit height
//! (so `2 r t` on a single wall, `4 r t` on a double one and `4 r t` at a vertex), and a
//! particle `rho_foil a 2r` of it, rho_foil = 2680 kg/m3. The lattice's mass is thus the real
//! core's: `rho_foil` times the foil volume, which for a block of whole cells is
//! `1.5396 (t/s) rho_foil` times its volume (Gibson & Ashby, physics.md section 1). Each
//! particle's density follows from its mass; the material's density, used only for the
//! Rayleigh time step, is the mean (total mass over total sphere volume).
//!
//! # Bonds
//! A bond joins two particles `2r` apart across a strip of wall `2r` wide and of thickness
//! `t_e` (the wall's `t` or `2t` along a wall; `a / 2r` up a column). Its axial stiffness
//! `S_n A` must be that strip's, `E t_e 2r / 2r = E t_e`, so the wall's in-plane stiffness
//! per unit length is `E t`; its bending stiffness `S_n I 2r` must be the strip's plate
//! bending stiffness `E 2r t_e^3 / 12`. Both hold with a bond radius and stiffness per area
//! that depend on the foil only:
//!
//! ```text
//! I / A = R_B^2 / 4 = t_e^2 / 12   =>   R_B = t_e / sqrt(3)
//! S_n = E t_e / (pi R_B^2) = 3 E / (pi t_e),      S_t = S_n / (2 (1 + nu))
//! ```
//!
//! (`radius_scale` multiplies R_B while keeping `S_n A = E t_e`, a calibration knob.)
//! The strengths are given as foil stresses: a bond carries the force of its strip, so its
//! strength in bond stress is the foil stress times `2 r t_e / A`; a bond then breaks in
//! tension at the foil's tensile strength and under a bending moment of
//! `0.29 r t_e^2 sigma` (a strip's first-yield moment is `0.33 r t_e^2 sigma`). The
//! defaults start from 5052-H39's flow stress (215-270 MPa): 240 MPa in tension and
//! 240 / sqrt(3) MPa in shear; `touchdown calibrate` is where they are meant to be tuned.

use std::collections::HashMap;

use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use super::cobweb::Die;
use super::core::Core;
use crate::engine::bond::{BondParams, BondSet};
use crate::engine::material::{Material, RollingModel};
use crate::engine::particles::ParticleSet;
use crate::engine::EngineError;

/// Foil material of a honeycomb and the bond strengths derived from it, as a TOML file holds it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FoilMaterial {
    /// Name scenes use for it.
    pub name: String,
    /// Young's modulus of the foil, Pa.
    pub young: f64,
    /// Poisson ratio of the foil.
    pub poisson: f64,
    /// Density of the solid foil, kg/m3.
    pub density: f64,
    /// Tensile strength of a bond, as a foil stress, Pa.
    pub tensile_strength: f64,
    /// Shear strength of a bond, as a foil stress, Pa.
    pub shear_strength: f64,
    /// Bond radius as a multiple of `t_e / sqrt(3)` (1: the bending stiffness of the foil).
    #[serde(default = "one")]
    pub radius_scale: f64,
    /// Restitution of particle contacts (after bonds break).
    pub restitution: f64,
    /// Sliding friction of particle contacts.
    pub friction: f64,
    /// Rolling friction of particle contacts.
    pub rolling_friction: f64,
    /// Ductile bonds: a bond bends on as a plastic hinge at the foil strip's plastic moment
    /// (tensile strength as the flow stress, times (2r) t^2 / 4) and breaks only by tension
    /// or shear, as foil folds; otherwise (the default) bending adds to the tensile stress
    /// and the bond snaps at sigma_c.
    #[serde(default)]
    pub ductile: bool,
}

fn one() -> f64 {
    1.0
}

impl FoilMaterial {
    /// Aluminium 5052-H39 foil, brittle (`al5052-brittle`): E 70 GPa, nu 0.33, 2680 kg/m3,
    /// bonds breaking at the flow stress 240 MPa in tension and 240/sqrt(3) MPa in shear
    /// (uncalibrated). The base the calibrated and time-scaled foils start from.
    pub fn al5052() -> Self {
        Self {
            name: "al5052-brittle".into(),
            young: 70e9,
            poisson: 0.33,
            density: 2680.0,
            tensile_strength: 240e6,
            shear_strength: 240e6 / 3f64.sqrt(),
            radius_scale: 1.0,
            restitution: 0.5,
            friction: 0.3,
            rolling_friction: 0.05,
            ductile: false,
        }
    }

    /// Checks every field, naming the one at fault.
    pub fn validate(&self) -> Result<(), EngineError> {
        for (field, v) in [
            ("young", self.young),
            ("density", self.density),
            ("tensile_strength", self.tensile_strength),
            ("shear_strength", self.shear_strength),
            ("radius_scale", self.radius_scale),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(EngineError::InvalidParameter(format!(
                    "foil material '{}': {field} must be positive and finite, got {v}",
                    self.name
                )));
            }
        }
        self.contact_material(self.density).validate()
    }

    /// The engine material of the particles' contacts, with the given (particle) density.
    pub fn contact_material(&self, density: f64) -> Material {
        Material {
            name: self.name.clone(),
            young: self.young,
            poisson: self.poisson,
            density,
            restitution: self.restitution,
            friction: self.friction,
            rolling_friction: self.rolling_friction,
            rolling_model: RollingModel::SpringDashpot,
        }
    }

    /// Reads a material file (TOML).
    pub fn from_toml(text: &str) -> Result<Self, String> {
        let m: Self = toml::from_str(text).map_err(|e| format!("material file: {e}"))?;
        m.validate().map_err(|e| e.to_string())?;
        Ok(m)
    }

    /// Writes the material as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("material serializes")
    }
}

/// What a honeycomb block is built from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HoneycombSpec {
    /// Cell size and foil.
    pub core: Core,
    /// Core height H (T direction), m.
    pub height: f64,
    /// Footprint (Lx along the ribbon L, Ly along W), m.
    pub footprint: [f64; 2],
    /// Particles per cell side n (r = s / 2n).
    pub per_side: usize,
    /// Walls parallel to L are two foils thick.
    pub double_walls: bool,
    /// Foil material and bond strengths.
    pub material: FoilMaterial,
    /// Random offset of each particle normal to its wall, as a fraction of r (0: perfect).
    pub imperfection: f64,
    /// Seed of the imperfection.
    pub seed: u64,
    /// A die that stamps the panel (a cobweb): only walls inside its shape are kept. The
    /// footprint should cover the die ([`Die::panel`]).
    #[serde(default)]
    pub die: Option<Die>,
}

impl HoneycombSpec {
    /// A block of `core`, height and footprint in m, `per_side` particles per cell side,
    /// double ribbon walls, 5052 foil, no imperfection.
    pub fn new(core: Core, height: f64, footprint: [f64; 2], per_side: usize) -> Self {
        Self {
            core,
            height,
            footprint,
            per_side,
            double_walls: true,
            material: FoilMaterial::al5052(),
            imperfection: 0.0,
            seed: 1,
            die: None,
        }
    }

    /// A cobweb buffer: the panel of `core` stamped by `die`, stacked to `height`.
    pub fn cobweb(core: Core, height: f64, die: Die, per_side: usize) -> Self {
        let side = die.panel();
        Self {
            die: Some(die),
            ..Self::new(core, height, [side, side], per_side)
        }
    }

    /// Particle radius r = s / (2 n), m.
    pub fn radius(&self) -> f64 {
        self.core.side() / (2.0 * self.per_side as f64)
    }

    /// Checks the sizes, naming the field at fault.
    pub fn validate(&self) -> Result<(), EngineError> {
        let bad = |m: String| Err(EngineError::InvalidParameter(m));
        self.core
            .validate()
            .map_err(|e| EngineError::InvalidParameter(e.to_string()))?;
        if !(self.height.is_finite() && self.height > 0.0) {
            return bad(format!(
                "height must be positive and finite, got {} m",
                self.height
            ));
        }
        for (k, name) in ["footprint x (L)", "footprint y (W)"].iter().enumerate() {
            let v = self.footprint[k];
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("{name} must be positive and finite, got {v} m"));
            }
        }
        if self.per_side == 0 {
            return bad("resolution (particles per cell side) must be at least 1".into());
        }
        if self.per_side > 64 {
            return bad(format!(
                "resolution {} particles per cell side is more than 64",
                self.per_side
            ));
        }
        if !(self.imperfection.is_finite() && (0.0..=0.3).contains(&self.imperfection)) {
            return bad(format!(
                "imperfection must lie in [0, 0.3] (fraction of r), got {}",
                self.imperfection
            ));
        }
        let r = self.radius();
        if let Some(d) = &self.die {
            d.validate(&self.core)?;
        }
        if self.height < 2.0 * r {
            return bad(format!(
                "height {} m is less than one particle layer (2r = {} m)",
                self.height,
                2.0 * r
            ));
        }
        self.material.validate()
    }
}

/// A column of particles: one node of the wall lattice in plan.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Column {
    /// Plan position (x, y), m.
    pub xy: [f64; 2],
    /// Foil cross-section it stands for per unit height (sum of half segments times wall
    /// thickness), m.
    pub foil: f64,
}

/// A wall segment between two columns, `2r` long.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// Column indices.
    pub a: usize,
    /// Column indices.
    pub b: usize,
    /// A doubled wall (parallel to L).
    pub double: bool,
}

/// Counts and measures of a built block.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HoneycombInfo {
    /// Particle radius, m.
    pub radius: f64,
    /// Particles per cell side.
    pub per_side: usize,
    /// Layers up the height.
    pub layers: usize,
    /// Columns (lattice nodes in plan).
    pub columns: usize,
    /// Wall segments in plan.
    pub segments: usize,
    /// Particles.
    pub particles: usize,
    /// Bonds.
    pub bonds: usize,
    /// Modelled height 2 r layers, m.
    pub height: f64,
    /// Footprint, m.
    pub footprint: [f64; 2],
    /// Extent of the particle centres in plan: (x min, x max, y min, y max), m.
    pub extent: [f64; 4],
    /// Foil cross-section in plan (wall length times thickness, doubled walls twice), m2.
    pub foil_area: f64,
    /// Mass of the lattice, kg.
    pub mass: f64,
    /// Foil volume over footprint (a die's shape, for a cobweb) times modelled height.
    pub relative_density: f64,
    /// The whole-cell value 1.5396 t/s (single walls: 1.1547 t/s).
    pub nominal_relative_density: f64,
    /// Mean particle density (the material's), kg/m3.
    pub particle_density: f64,
    /// Bond radius on a single wall, m.
    pub bond_radius_single: f64,
    /// Normal stiffness per area on a single wall, Pa/m.
    pub bond_stiffness_single: f64,
    /// Tensile strength in bond stress on a single wall, Pa.
    pub bond_tensile_single: f64,
}

/// A built block: the engine sets and the lattice they came from.
#[derive(Clone, Debug)]
pub struct Honeycomb {
    /// Particles, layer by layer, each layer column by column (index = layer * columns + column).
    pub particles: ParticleSet,
    /// Bonds along the walls and up the columns.
    pub bonds: BondSet,
    /// Engine material of the particles (material id 0 in a scene that adds it first).
    pub material: Material,
    /// Plan lattice.
    pub columns: Vec<Column>,
    /// Plan wall segments.
    pub segments: Vec<Segment>,
    /// Counts and measures.
    pub info: HoneycombInfo,
}

fn find(parent: &mut [usize], mut x: usize) -> usize {
    while parent[x] != x {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    x
}

/// The plan lattice (columns and segments) of a spec; see the module docs.
pub fn plan_lattice(spec: &HoneycombSpec) -> (Vec<Column>, Vec<Segment>) {
    let s = spec.core.side();
    let n = spec.per_side;
    let r = spec.radius();
    let t = spec.core.foil;
    let [lx, ly] = spec.footprint;
    let (hx, hy) = (0.5 * lx, 0.5 * ly);
    let tol = 1e-9 * s;
    let q = 0.25 * r;
    let key = |p: [f64; 2]| -> (i64, i64) {
        (
            (p[0] / q + 0.371_3).round() as i64,
            (p[1] / q + 0.613_7).round() as i64,
        )
    };
    let die = spec.die.as_ref();
    let inside = |p: [f64; 2]| {
        p[0].abs() <= hx + tol && p[1].abs() <= hy + tol && die.is_none_or(|d| d.contains(p))
    };
    let dy = 3f64.sqrt() * s;
    let imax = (hx / (1.5 * s)).ceil() as i64 + 1;
    let jmax = (hy / dy).ceil() as i64 + 1;
    let mut nodes: Vec<[f64; 2]> = Vec::new();
    let mut node_of: HashMap<(i64, i64), usize> = HashMap::new();
    let mut seg_of: HashMap<(usize, usize), bool> = HashMap::new();
    let mut segs: Vec<(usize, usize, bool)> = Vec::new();
    let mut node = |p: [f64; 2], nodes: &mut Vec<[f64; 2]>| -> usize {
        *node_of.entry(key(p)).or_insert_with(|| {
            nodes.push(p);
            nodes.len() - 1
        })
    };
    for i in -imax..=imax {
        for j in -jmax..=jmax {
            let cx = 1.5 * s * i as f64;
            let cy = dy * (j as f64 + if i.rem_euclid(2) == 1 { 0.5 } else { 0.0 });
            for k in 0..6 {
                let a0 = k as f64 * std::f64::consts::FRAC_PI_3;
                let a1 = a0 + std::f64::consts::FRAC_PI_3;
                let p0 = [cx + s * a0.cos(), cy + s * a0.sin()];
                let p1 = [cx + s * a1.cos(), cy + s * a1.sin()];
                let double = spec.double_walls && (p1[1] - p0[1]).abs() < 1e-6 * s;
                let pts: Vec<[f64; 2]> = (0..=n)
                    .map(|m| {
                        let f = m as f64 / n as f64;
                        [p0[0] + f * (p1[0] - p0[0]), p0[1] + f * (p1[1] - p0[1])]
                    })
                    .collect();
                for w in pts.windows(2) {
                    if !(inside(w[0]) && inside(w[1])) {
                        continue;
                    }
                    let a = node(w[0], &mut nodes);
                    let b = node(w[1], &mut nodes);
                    let k2 = (a.min(b), a.max(b));
                    if let std::collections::hash_map::Entry::Vacant(e) = seg_of.entry(k2) {
                        e.insert(double);
                        segs.push((k2.0, k2.1, double));
                    }
                }
            }
        }
    }
    // Keep the largest connected piece.
    let mut parent: Vec<usize> = (0..nodes.len()).collect();
    for &(a, b, _) in &segs {
        let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
        if ra != rb {
            parent[ra] = rb;
        }
    }
    let mut size = vec![0usize; nodes.len()];
    for v in 0..nodes.len() {
        let root = find(&mut parent, v);
        size[root] += 1;
    }
    let best = (0..nodes.len()).max_by_key(|&v| (size[v], v)).unwrap_or(0);
    let mut new_of = vec![usize::MAX; nodes.len()];
    let mut columns = Vec::new();
    // Order columns by (y, x) so that layers read row by row.
    let mut order: Vec<usize> = (0..nodes.len())
        .filter(|&v| find(&mut parent, v) == best)
        .collect();
    order.sort_by(|&a, &b| {
        (nodes[a][1], nodes[a][0])
            .partial_cmp(&(nodes[b][1], nodes[b][0]))
            .unwrap()
    });
    for v in order {
        new_of[v] = columns.len();
        columns.push(Column {
            xy: nodes[v],
            foil: 0.0,
        });
    }
    let mut segments = Vec::new();
    for &(a, b, double) in &segs {
        if new_of[a] == usize::MAX {
            continue;
        }
        let (a, b) = (new_of[a], new_of[b]);
        let len = 2.0 * r;
        let tw = if double { 2.0 * t } else { t };
        columns[a].foil += 0.5 * len * tw;
        columns[b].foil += 0.5 * len * tw;
        segments.push(Segment {
            a: a.min(b),
            b: a.max(b),
            double,
        });
    }
    segments.sort_by_key(|g| (g.a, g.b));
    (columns, segments)
}

/// Builds the block: particles on the wall centre lines, bonded along the walls and up the
/// height (see the module docs). Material id 0 is given to every particle.
pub fn build(spec: &HoneycombSpec) -> Result<Honeycomb, EngineError> {
    spec.validate()?;
    let r = spec.radius();
    let m = &spec.material;
    let (mut columns, segments) = plan_lattice(spec);
    if columns.len() < 2 || segments.is_empty() {
        return Err(EngineError::InvalidParameter(format!(
            "footprint {:?} m holds no wall of a {} core: zero particles",
            spec.footprint,
            spec.core.name()
        )));
    }
    let layers = ((spec.height / (2.0 * r)).round() as usize).max(1);
    let nc = columns.len();
    let sphere = 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(spec.seed);
    // A wall direction at each column, for the imperfection (normal to it).
    let mut dir = vec![[0.0f64; 2]; nc];
    for g in &segments {
        let (a, b) = (columns[g.a].xy, columns[g.b].xy);
        let d = [b[0] - a[0], b[1] - a[1]];
        for c in [g.a, g.b] {
            if dir[c] == [0.0, 0.0] {
                let l = d[0].hypot(d[1]);
                dir[c] = [d[0] / l, d[1] / l];
            }
        }
    }
    let mut ps = ParticleSet::new();
    let mut mass = 0.0;
    for layer in 0..layers {
        for (c, col) in columns.iter().enumerate() {
            let pm = m.density * col.foil * 2.0 * r;
            mass += pm;
            let mut p = [col.xy[0], col.xy[1], r + 2.0 * r * layer as f64];
            if spec.imperfection > 0.0 {
                let a = spec.imperfection * r * rng.gen_range(-1.0..1.0);
                p[0] -= a * dir[c][1];
                p[1] += a * dir[c][0];
            }
            ps.add(p, [0.0; 3], r, pm / sphere, 0)?;
        }
    }
    let density = mass / (sphere * ps.len() as f64);
    let material = m.contact_material(density);
    // Bond only wall neighbours and column neighbours.
    let seg_double: HashMap<(usize, usize), bool> =
        segments.iter().map(|g| ((g.a, g.b), g.double)).collect();
    let filter = |i: usize, j: usize| -> bool {
        let (ci, li) = (i % nc, i / nc);
        let (cj, lj) = (j % nc, j / nc);
        (ci == cj && li.abs_diff(lj) == 1)
            || (li == lj && seg_double.contains_key(&(ci.min(cj), ci.max(cj))))
    };
    let base = BondParams {
        radius_multiplier: 0.1,
        normal_stiffness: 1.0,
        shear_stiffness: 1.0,
        tensile_strength: 1.0,
        shear_strength: 1.0,
        plastic_moment: f64::INFINITY,
        damping_time: 0.0,
    };
    let mut bonds = BondSet::new();
    bonds.bond_within(&ps, 0.1 * r, &base, &filter)?;
    let t = spec.core.foil;
    let shear_ratio = 1.0 / (2.0 * (1.0 + m.poisson));
    let props = |te: f64| -> (f64, f64, f64, f64) {
        let rb = m.radius_scale * te / 3f64.sqrt();
        let a = std::f64::consts::PI * rb * rb;
        let s_n = m.young * te / a;
        let scale = 2.0 * r * te / a;
        (
            rb,
            s_n,
            m.tensile_strength * scale,
            m.shear_strength * scale,
        )
    };
    // The plastic moment of the foil strip a bond stands for (2r wide, t_e thick).
    let plastic_moment = |te: f64| {
        if m.ductile {
            m.tensile_strength * 2.0 * r * te * te / 4.0
        } else {
            f64::INFINITY
        }
    };
    for b in &mut bonds.bonds {
        let (i, j) = (b.i as usize, b.j as usize);
        let (ci, cj) = (i % nc, j % nc);
        let te = if ci == cj {
            columns[ci].foil / (2.0 * r)
        } else if seg_double[&(ci.min(cj), ci.max(cj))] {
            2.0 * t
        } else {
            t
        };
        let (rb, s_n, sig, tau) = props(te);
        b.radius = rb;
        b.s_n = s_n;
        b.s_t = s_n * shear_ratio;
        b.sigma_c = sig;
        b.tau_c = tau;
        b.m_p = plastic_moment(te);
    }
    let foil_area: f64 = columns.iter().map(|c| c.foil).sum();
    let mut extent = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    for c in &columns {
        extent[0] = extent[0].min(c.xy[0]);
        extent[1] = extent[1].max(c.xy[0]);
        extent[2] = extent[2].min(c.xy[1]);
        extent[3] = extent[3].max(c.xy[1]);
    }
    let height = 2.0 * r * layers as f64;
    let (rb1, sn1, sig1, _) = props(t);
    let nominal = if spec.double_walls {
        spec.core.relative_density()
    } else {
        2.0 / 3f64.sqrt() * t / spec.core.side()
    };
    for c in &mut columns {
        c.foil = c.foil.max(0.0);
    }
    let info = HoneycombInfo {
        radius: r,
        per_side: spec.per_side,
        layers,
        columns: nc,
        segments: segments.len(),
        particles: ps.len(),
        bonds: bonds.len(),
        height,
        footprint: spec.footprint,
        extent,
        foil_area,
        mass,
        relative_density: foil_area
            / spec
                .die
                .as_ref()
                .map_or(spec.footprint[0] * spec.footprint[1], |d| d.area()),
        nominal_relative_density: nominal,
        particle_density: density,
        bond_radius_single: rb1,
        bond_stiffness_single: sn1,
        bond_tensile_single: sig1,
    };
    Ok(Honeycomb {
        particles: ps,
        bonds,
        material,
        columns,
        segments,
        info,
    })
}

impl Honeycomb {
    /// Expected bond count of the lattice: segments x layers + columns x (layers - 1).
    pub fn expected_bonds(&self) -> usize {
        self.info.segments * self.info.layers + self.info.columns * (self.info.layers - 1)
    }

    /// Axial stiffness of the block in T between its bottom and top layers' centres,
    /// `E foil_area / ((layers - 1) 2r)`, N/m (every column a chain of bonds `E t_e`).
    pub fn axial_stiffness(&self, young: f64) -> f64 {
        young * self.info.foil_area / ((self.info.layers as f64 - 1.0) * 2.0 * self.info.radius)
    }
}
