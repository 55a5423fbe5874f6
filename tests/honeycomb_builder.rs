//! Honeycomb builder: geometry, counts and relative density against hand and analytic values.

use touchdown::scene::core::Core;
use touchdown::scene::honeycomb::{build, plan_lattice, HoneycombSpec};

fn core_18() -> Core {
    "1/8-.001".parse().unwrap()
}

/// Distance of a plan point from the nearest hexagon wall of the tiling with side `s`
/// (cell centres at (1.5 s i, sqrt(3) s (j + i/2))): on a wall the two nearest centres are
/// equally far (the walls are the centres' Voronoi edges). Returns d2 - d1.
fn off_wall(p: [f64; 2], s: f64) -> f64 {
    let dy = 3f64.sqrt() * s;
    let mut d: Vec<f64> = Vec::new();
    let i0 = (p[0] / (1.5 * s)).round() as i64;
    for i in i0 - 2..=i0 + 2 {
        let off = if i.rem_euclid(2) == 1 { 0.5 } else { 0.0 };
        let j0 = (p[1] / dy - off).round() as i64;
        for j in j0 - 2..=j0 + 2 {
            let c = [1.5 * s * i as f64, dy * (j as f64 + off)];
            d.push((p[0] - c[0]).hypot(p[1] - c[1]));
        }
    }
    d.sort_by(|a, b| a.partial_cmp(b).unwrap());
    d[1] - d[0]
}

/// Reference: a footprint that just holds one hexagon (2s x sqrt(3) s) at 2 particles per
/// side gives 6 vertices + 6 mid-wall nodes = 12 columns and 12 wall segments, 4 of them
/// doubled (the two walls parallel to L); with N = 3 layers, 12 N + 12 (N - 1) = 60 bonds.
/// Tolerance: exact.
#[test]
fn one_cell_counts_by_hand() {
    let c = core_18();
    let s = c.side();
    let spec = HoneycombSpec::new(
        c,
        6.0 * s / 4.0,
        [2.0 * s * 1.001, 3f64.sqrt() * s * 1.001],
        2,
    );
    let hc = build(&spec).unwrap();
    println!("one cell: {:?}", hc.info);
    assert_eq!(hc.info.columns, 12);
    assert_eq!(hc.info.segments, 12);
    assert_eq!(hc.segments.iter().filter(|g| g.double).count(), 4);
    assert_eq!(hc.info.layers, 3);
    assert_eq!(hc.info.particles, 36);
    assert_eq!(hc.info.bonds, 60);
    assert_eq!(hc.expected_bonds(), 60);
}

/// Reference: the tiling's geometry. Every particle lies on a wall centre line (the two
/// nearest cell centres equidistant to 1e-9 s) at a layer height r + 2 r k (to 1e-12 m);
/// every bond joins particles 2r apart (to 1e-9 r); the bond count is segments x layers +
/// columns x (layers - 1), exactly.
#[test]
fn particles_on_wall_centre_lines_and_bond_count() {
    let c = core_18();
    let s = c.side();
    for n in [1usize, 2, 3] {
        let spec = HoneycombSpec::new(c.clone(), 4e-3, [9e-3, 7e-3], n);
        let hc = build(&spec).unwrap();
        let r = hc.info.radius;
        assert!((r - s / (2.0 * n as f64)).abs() < 1e-15);
        let ps = &hc.particles;
        for i in 0..ps.len() {
            let p = ps.pos[i];
            assert!(
                off_wall([p[0], p[1]], s) < 1e-9 * s,
                "particle {i} off its wall: {p:?}"
            );
            let k = ((p[2] - r) / (2.0 * r)).round();
            assert!((p[2] - r - 2.0 * r * k).abs() < 1e-12);
            assert!(p[0].abs() <= 4.5e-3 + 1e-12 && p[1].abs() <= 3.5e-3 + 1e-12);
        }
        for b in &hc.bonds.bonds {
            let (a, d) = (ps.pos[b.i as usize], ps.pos[b.j as usize]);
            let l = ((a[0] - d[0]).powi(2) + (a[1] - d[1]).powi(2) + (a[2] - d[2]).powi(2)).sqrt();
            assert!(
                (l - 2.0 * r).abs() < 1e-9 * r,
                "bond of length {l}, 2r = {}",
                2.0 * r
            );
        }
        assert_eq!(hc.info.bonds, hc.expected_bonds(), "n = {n}");
        println!(
            "n {n}: {} particles, {} bonds, {} columns x {} layers",
            hc.info.particles, hc.info.bonds, hc.info.columns, hc.info.layers
        );
    }
}

/// Reference: Gibson & Ashby's relative density of a core with doubled ribbon walls,
/// 8/(3 sqrt 3) t/s = 1.5396 t/s (physics.md section 1), and 2/sqrt(3) t/s with single walls.
/// A window of whole lattice periods (3s x sqrt(3) s) inside the block must carry exactly
/// that mass (tolerance 0.5%). The whole cut block loses, at its rim, the last piece (< 2r)
/// of every wall that crosses the footprint's edge: a 20 x 20 mm block at 2 particles per
/// side comes out 3.9% light with double walls and 5.4% with single ones (30 mm: 5.9% and
/// 8.2%, by where the edge cuts the tiling; 40 mm at 1 per side: 10%), so its tolerance is
/// 8%; the compression test divides the force by the area a whole-cell core with the
/// lattice's foil would have, so this loss does not bias its stresses. The lattice mass equals 2680 kg/m3 times
/// the foil volume (1e-9 relative).
#[test]
fn relative_density_matches_gibson_ashby() {
    let c = core_18();
    let s = c.side();
    let t = c.foil;
    for double in [true, false] {
        let mut spec = HoneycombSpec::new(c.clone(), 2e-3, [40e-3, 40e-3], 1);
        spec.double_walls = double;
        let hc = build(&spec).unwrap();
        let mut spec2 = HoneycombSpec::new(c.clone(), 2e-3, [20e-3, 20e-3], 2);
        spec2.double_walls = double;
        let rd_block = build(&spec2).unwrap().info.relative_density;
        let want = if double {
            1.5396 * t / s
        } else {
            2.0 / 3f64.sqrt() * t / s
        };
        let h = hc.info.height;
        let ps = &hc.particles;
        let mass: f64 = ps.mass.iter().sum();
        assert!((mass - 2680.0 * hc.info.foil_area * h).abs() < 1e-9 * mass);
        assert!((mass - hc.info.mass).abs() < 1e-9 * mass);
        // Window of 3 x 4 periods, corner off any node.
        let (wx, wy) = (3.0 * 3.0 * s, 4.0 * 3f64.sqrt() * s);
        let (x0, y0) = (-0.5 * wx + 0.123 * s, -0.5 * wy + 0.0789 * s);
        let m_win: f64 = (0..ps.len())
            .filter(|&i| {
                let p = ps.pos[i];
                p[0] > x0 && p[0] < x0 + wx && p[1] > y0 && p[1] < y0 + wy
            })
            .map(|i| ps.mass[i])
            .sum();
        let rd_win = m_win / (2680.0 * wx * wy * h);
        println!(
            "double {double}: window {rd_win:.5}, block {rd_block:.5}, Gibson-Ashby {want:.5}"
        );
        assert!((rd_win / want - 1.0).abs() < 0.005);
        assert!((rd_block / want - 1.0).abs() < 0.08);
        assert!((hc.info.nominal_relative_density / want - 1.0).abs() < 1e-4);
    }
}

/// Bad inputs fail with a message naming the field.
#[test]
fn bad_inputs_name_the_field() {
    let c = core_18();
    let err = |spec: HoneycombSpec| build(&spec).unwrap_err().to_string();
    let ok = HoneycombSpec::new(c.clone(), 5e-3, [10e-3, 10e-3], 2);
    let mut s = ok.clone();
    s.height = -1e-3;
    assert!(err(s).contains("height"));
    let mut s = ok.clone();
    s.footprint = [10e-3, 0.0];
    assert!(err(s).contains("footprint y"));
    let mut s = ok.clone();
    s.per_side = 0;
    assert!(err(s).contains("resolution"));
    let mut s = ok.clone();
    s.footprint = [0.5e-3, 0.5e-3];
    assert!(err(s).contains("zero particles"));
    let mut s = ok.clone();
    s.material.tensile_strength = -1.0;
    assert!(err(s).contains("tensile_strength"));
    let mut s = ok;
    s.core.foil = -1e-5;
    assert!(err(s).contains("foil"));
    // The plan lattice alone never has a node off the footprint.
    let (cols, _) = plan_lattice(&HoneycombSpec::new(c, 5e-3, [7e-3, 5e-3], 3));
    assert!(cols
        .iter()
        .all(|c| c.xy[0].abs() <= 3.5e-3 + 1e-12 && c.xy[1].abs() <= 2.5e-3 + 1e-12));
}
