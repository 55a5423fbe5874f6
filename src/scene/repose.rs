//! The angle of repose by the lifting-cylinder test: grains poured into a tube standing on
//! the floor, the tube lifted slowly, the heap left behind measured.
//!
//! A grain is a sphere, or with [`ReposeSpec::aspect`] a rigid two-sphere clump: two
//! spheres of the grain radius, overlapping, held by a parallel bond far stiffer and
//! stronger than anything the heap asks of it (its contact force idles while it holds, as
//! every bonded pair's does). Real regolith grains are angular and elongated; spheres roll
//! where they would interlock, which is what the clump restores. Each sphere keeps a whole
//! sphere's mass (the overlap counted twice): a heap's angle does not depend on the density.

use rand::{Rng, SeedableRng};
use serde::Serialize;

use crate::engine::body::{Body, BodySet, Shape};
use crate::engine::bond::{BondParams, BondSet};
use crate::engine::material::{Material, RollingArm};
use crate::engine::particles::{ParticleSet, FIXED};
use crate::engine::EngineError;
use crate::scene::pack::random_pack;
use crate::scene::regolith::settle;
use crate::world::{World, WorldSettings};

/// A repose test's set-up.
#[derive(Clone, Debug)]
pub struct ReposeSpec {
    /// Grain material.
    pub material: Material,
    /// Grain radius, m.
    pub radius: f64,
    /// Number of grains.
    pub grains: usize,
    /// Tube radius in grain radii.
    pub tube_radii: f64,
    /// Lifting speed, m/s.
    pub lift_speed: f64,
    /// Gravity, m/s2.
    pub gravity: f64,
    /// Seed of the pour.
    pub seed: u64,
    /// Lever arm of the rolling torque between grains.
    pub arm: RollingArm,
    /// Length over width of a two-sphere grain, in (1, 2] (its spheres' centres
    /// `2 r (aspect - 1)` apart); `None`: a sphere.
    pub aspect: Option<f64>,
}

/// Bonds a clump's two spheres: stiff (the grain's modulus over a diameter), strong (the
/// grain's modulus: the heap loads it a million times less) and damped at half critical on
/// its stretching mode (undamped, only its neighbours' contacts would calm the stiff pair's
/// ringing; one pour so read 25.6 deg against 27.2 damped, aspect 1.5, lifted at 0.05 m/s).
fn clump_bond(m: &Material, r: f64) -> BondParams {
    let s_n = m.young / (2.0 * r);
    let area = std::f64::consts::PI * r * r;
    let mass = m.density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    // The pair's stretching frequency (reduced mass m / 2); zeta = tau omega / 2.
    let omega = (2.0 * s_n * area / mass).sqrt();
    BondParams {
        radius_multiplier: 1.0,
        normal_stiffness: s_n,
        shear_stiffness: s_n / (2.0 * (1.0 + m.poisson)),
        tensile_strength: m.young,
        shear_strength: m.young,
        plastic_moment: f64::INFINITY,
        damping_time: 2.0 * CLUMP_DAMPING / omega,
    }
}

/// Damping ratio of a clump's bond on its stretching mode.
const CLUMP_DAMPING: f64 = 0.5;

/// What the test measured.
#[derive(Clone, Debug, Serialize)]
pub struct ReposeResult {
    /// Angle of repose, degrees.
    pub angle_deg: f64,
    /// Heap height at the axis, m.
    pub height_m: f64,
    /// Heap base radius, m.
    pub base_radius_m: f64,
    /// Surface profile: radial distance, m, and surface height, m.
    pub profile: Vec<(f64, f64)>,
    /// Free spheres in the heap (the fixed base layer not counted): two per clump.
    pub grains: usize,
    /// Simulated time, s.
    pub sim_time_s: f64,
}

/// Runs the test. `progress(stage, t)` reports the stage ("pour", "lift", "rest") and time.
pub fn run(
    spec: &ReposeSpec,
    progress: &mut dyn FnMut(&str, f64),
) -> Result<(ReposeResult, World), EngineError> {
    if !(spec.radius.is_finite() && spec.radius > 0.0) {
        return Err(EngineError::InvalidParameter(
            "repose radius must be positive".into(),
        ));
    }
    if spec.grains < 50 {
        return Err(EngineError::InvalidParameter(
            "repose needs at least 50 grains to make a heap".into(),
        ));
    }
    if !(spec.gravity.is_finite() && spec.gravity > 0.0) {
        return Err(EngineError::InvalidParameter(
            "repose needs gravity > 0".into(),
        ));
    }
    if let Some(a) = spec.aspect {
        if !(a.is_finite() && a > 1.0 && a <= 2.0) {
            return Err(EngineError::InvalidParameter(format!(
                "repose aspect (a two-sphere grain's length over its width) must lie in \
                 (1, 2], got {a}"
            )));
        }
    }
    let r = spec.radius;
    // Half the distance between a clump's sphere centres, and the radius that holds it.
    let half_gap = spec.aspect.map_or(0.0, |a| r * (a - 1.0));
    let r_grain = r + half_gap;
    let tube = spec.tube_radii * r;
    // Pour column: packed loosely (0.25) in a square prism inside the tube.
    let side = tube * std::f64::consts::SQRT_2 * 0.98;
    let grain_volume = 4.0 / 3.0 * std::f64::consts::PI * r_grain.powi(3);
    let height = spec.grains as f64 * grain_volume / (0.25 * side * side) + 2.0 * r_grain;
    let centres = random_pack(
        spec.grains,
        r_grain,
        [-0.5 * side, -0.5 * side, 0.0],
        [0.5 * side, 0.5 * side, height],
        spec.seed,
        5000,
    )?;
    if centres.len() < spec.grains {
        return Err(EngineError::InvalidParameter(
            "repose: grains do not fit the pour column".into(),
        ));
    }
    let (mats, id) = crate::scene::regolith::grain_table(&spec.material, spec.arm)?;
    let mut ps = ParticleSet::new();
    // A rough base: one layer of fixed grains on a square lattice, as heap tests glue grains
    // to the base plate; on a bare plane the foot of the heap rolls away and the angle
    // comes out low.
    let base_radius = 5.0 * tube;
    let pitch = 2.0 * r * 1.02;
    let nb = (base_radius / pitch).ceil() as i64;
    for a in -nb..=nb {
        for b in -nb..=nb {
            let (x, y) = (a as f64 * pitch, b as f64 * pitch);
            if x.hypot(y) <= base_radius {
                let k = ps.add([x, y, r], [0.0; 3], r, spec.material.density, id)?;
                ps.flags[k] |= FIXED;
            }
        }
    }
    let mut bonds = BondSet::new();
    let bond = clump_bond(&spec.material, r);
    // The clumps' axes: uniform on the sphere, from the pour's seed.
    let mut rng = rand_pcg::Pcg64::seed_from_u64(spec.seed);
    for c in centres {
        let c = [c[0], c[1], c[2] + 2.0 * r_grain];
        if spec.aspect.is_none() {
            ps.add(c, [0.0; 3], r, spec.material.density, id)?;
            continue;
        }
        let z: f64 = rng.gen_range(-1.0..1.0);
        let phi: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
        let s = (1.0 - z * z).sqrt();
        let u = [s * phi.cos(), s * phi.sin(), z];
        let at = |sign: f64| [0, 1, 2].map(|k| c[k] + sign * half_gap * u[k]);
        let a = ps.add(at(-1.0), [0.0; 3], r, spec.material.density, id)?;
        let b = ps.add(at(1.0), [0.0; 3], r, spec.material.density, id)?;
        bonds.add(&ps, a, b, &bond)?;
    }
    let mut bodies = BodySet::default();
    bodies.add(Body::kinematic("floor", Shape::Plane, id, [0.0; 3]))?;
    let tube_h = height + 4.0 * r;
    let tube_id = bodies.add(Body::kinematic(
        "tube",
        Shape::Cylinder {
            radius: tube,
            half_height: 0.5 * tube_h,
            wall: true,
        },
        id,
        [0.0, 0.0, 0.5 * tube_h],
    ))?;
    let settings = WorldSettings {
        gravity: [0.0, 0.0, -spec.gravity],
        max_impact_speed: 2.0,
        ledger: false,
        ..Default::default()
    };
    let mut w = World::new(mats, ps, bonds, bodies, settings)?;
    let fall = (2.0 * height / spec.gravity).sqrt();
    settle(&mut w, 10.0 * fall, &mut |t, _| progress("pour", t));
    // Lift until the tube's lower rim clears the top of the heap, then let it come to rest.
    w.bodies_mut().bodies[tube_id].vel = [0.0, 0.0, spec.lift_speed];
    let top = w.particles().pos.iter().map(|p| p[2]).fold(0.0, f64::max) + r;
    let lift_time = top / spec.lift_speed;
    let chunk = ((0.01 / w.dt()) as u64).max(1);
    let t0 = w.time();
    while w.time() - t0 < lift_time {
        w.step_n(chunk);
        progress("lift", w.time() - t0);
    }
    w.bodies_mut().bodies[tube_id].vel = [0.0; 3];
    // Park the tube far above so it can touch nothing.
    let mut b = w.bodies().bodies[tube_id].pos;
    b[2] += 10.0 * tube_h;
    let rot = w.bodies().bodies[tube_id].rot;
    w.bodies_mut().bodies[tube_id].set_pose(b, rot);
    settle(&mut w, 10.0 * fall, &mut |t, _| progress("rest", t));
    let res = measure(&w, r);
    Ok((
        ReposeResult {
            sim_time_s: w.time(),
            ..res
        },
        w,
    ))
}

/// Fits the heap's flank: the surface height in rings of one grain diameter, and a
/// least-squares line through the rings outside the top whose surface lies between 20% and
/// 80% of the heap's height (away from the flat top a short column leaves and the foot).
pub fn measure(w: &World, r: f64) -> ReposeResult {
    let p = w.particles();
    let ring = 2.0 * r;
    let mut top: Vec<f64> = Vec::new();
    for i in (0..p.len()).filter(|&i| p.flags[i] & FIXED == 0) {
        let rho = p.pos[i][0].hypot(p.pos[i][1]);
        let k = (rho / ring) as usize;
        if top.len() <= k {
            top.resize(k + 1, 0.0);
        }
        top[k] = top[k].max(p.pos[i][2] + p.radius[i]);
    }
    // Base: the first ring whose surface is under two grain diameters above the base layer.
    let base = top.iter().position(|&h| h < 6.0 * r).unwrap_or(top.len());
    let profile: Vec<(f64, f64)> = top
        .iter()
        .enumerate()
        .map(|(k, &h)| ((k as f64 + 0.5) * ring, h))
        .collect();
    let base_radius = base as f64 * ring;
    let h_max = top.iter().cloned().fold(0.0, f64::max);
    let peak = top.iter().position(|&h| h == h_max).unwrap_or(0);
    let pts: Vec<(f64, f64)> = profile[peak..base.max(peak)]
        .iter()
        .copied()
        .filter(|&(_, h)| h > 0.2 * h_max && h < 0.8 * h_max)
        .collect();
    let angle = if pts.len() >= 2 {
        let n = pts.len() as f64;
        let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
        let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
        let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
        let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
        (-sxy / sxx).atan().to_degrees()
    } else {
        f64::NAN
    };
    ReposeResult {
        angle_deg: angle,
        height_m: top.first().copied().unwrap_or(0.0),
        base_radius_m: base_radius,
        profile,
        grains: (0..p.len()).filter(|&i| p.flags[i] & FIXED == 0).count(),
        sim_time_s: w.time(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::material::MaterialTable;
    use crate::engine::vec3::{norm, sub};
    use crate::scene::regolith::regolith_material;

    fn spec(grains: usize, aspect: Option<f64>) -> ReposeSpec {
        ReposeSpec {
            material: regolith_material(),
            radius: 2.5e-3,
            grains,
            tube_radii: 6.0,
            lift_speed: 0.05,
            gravity: 1.62,
            seed: 1,
            arm: RollingArm::Radius,
            aspect,
        }
    }

    /// The flank fit reads the angle of a cone it is handed: grains on a square lattice
    /// filling a cone of 35 deg (height 30 grain radii). Tolerance 1 deg: the surface is
    /// read as the highest grain top in rings one diameter wide, a lattice's staircase
    /// of one grain per ring at most.
    #[test]
    fn the_flank_fit_reads_a_cone_s_angle() {
        let r = 2.5e-3;
        let angle = 35f64.to_radians();
        let h = 30.0 * r;
        let base = h / angle.tan();
        let mut ps = ParticleSet::new();
        let mut mats = MaterialTable::new();
        mats.add(regolith_material()).unwrap();
        let pitch = 2.0 * r;
        let n = (base / pitch).ceil() as i64;
        for i in -n..=n {
            for j in -n..=n {
                let (x, y) = (i as f64 * pitch, j as f64 * pitch);
                let top = h - x.hypot(y) * angle.tan();
                let mut z = r;
                while z + r <= top {
                    ps.add([x, y, z], [0.0; 3], r, 3100.0, 0).unwrap();
                    z += pitch;
                }
            }
        }
        let w = World::new(
            mats,
            ps,
            BondSet::new(),
            BodySet::default(),
            WorldSettings::default(),
        )
        .unwrap();
        let got = measure(&w, r).angle_deg;
        assert!((got - 35.0).abs() < 1.0, "read {got} deg");
    }

    /// A clump stays one rigid grain through the pour, the lift and the rest: every bond
    /// intact, its spheres as far apart as built (to 1% of the gap: the bond's elastic give
    /// under a heap is a millionth of that).
    #[test]
    fn clumps_stay_whole_through_the_test() {
        let aspect = 1.5;
        let (res, w) = run(&spec(60, Some(aspect)), &mut |_, _| {}).unwrap();
        assert_eq!(res.grains, 120, "two spheres a grain");
        let bonds = w.bonds();
        assert_eq!(bonds.len(), 60);
        assert_eq!(bonds.broken, 0);
        let ps = w.particles();
        let gap = 2.0 * 2.5e-3 * (aspect - 1.0);
        for b in &bonds.bonds {
            let (i, j) = (b.i as usize, b.j as usize);
            let d = norm(sub(ps.pos[i], ps.pos[j]));
            assert!((d - gap).abs() < 0.01 * gap, "{d} m apart for {gap} m");
        }
    }

    #[test]
    fn an_aspect_outside_one_to_two_is_refused() {
        for a in [1.0, 2.5, f64::NAN] {
            let Err(e) = run(&spec(60, Some(a)), &mut |_, _| {}) else {
                panic!("aspect {a} accepted");
            };
            assert!(e.to_string().contains("repose aspect"), "{e}");
        }
    }
}
