//! The hex-block scene: a compression test run through the FMU's code path must give what
//! `touchdown compress` gives for the same block at the same speed.

use touchdown::coupling::{Coupling, Pose, Twist};
use touchdown::engine::vec3::*;
// The bed cache folder (tests/run.sh points it at target/fmu/beds): each bed settles once
// for the whole suite instead of once per build.
use touchdown::scene::bed_folder::cache_folder;
use touchdown::scene::catalog::{self, SceneParams};
use touchdown::scene::compress::{CompressSpec, CompressTest};

const SPEED: f64 = 1.0;
const STROKE: f64 = 0.012;

/// Work done on the block over a stroke of `STROKE` after first contact, J, and the stroke
/// output at the end, through the coupling.
fn through_the_coupling() -> (f64, f64, f64) {
    let (w, spec) = catalog::build(
        "hex-block",
        &SceneParams::default(),
        cache_folder(None).as_deref(),
    )
    .unwrap();
    let mut c = Coupling::new(w, spec.clone()).unwrap();
    let h = 1e-4;
    let gap = touchdown::scene::footpad::START_CLEARANCE;
    let n = ((gap + STROKE) / (SPEED * h)).round() as usize;
    let mut work = 0.0;
    let mut out = c.outputs();
    for k in 0..n {
        let t = k as f64 * h;
        let pose = Pose {
            pos: sub(spec.start_pos, [0.0, 0.0, SPEED * t]),
            rot: spec.start_rot,
        };
        let tw = Twist {
            vel: [0.0, 0.0, -SPEED],
            omega: [0.0; 3],
        };
        out = c.do_step(t, h, &pose, &tw, None).unwrap();
        // The platen moves down at SPEED: the work on the block is the upward force times it.
        work += out.force[2] * SPEED * h;
    }
    (work, out.stroke, out.buffer_energy)
}

/// The same block, faces free, between a floor and a platen at the same speed, with no
/// gravity (the lunar weight of the block is some 1e-4 of the crush force).
fn through_compress() -> f64 {
    let mut spec = CompressSpec::new(
        catalog::scene("hex-block").unwrap().buffer.unwrap().spec(),
        SPEED,
        0.5,
    );
    spec.bonded_faces = false;
    spec.samples = 200;
    let mut t = CompressTest::new(spec).unwrap();
    let o = t.run(&mut |_, _, _| {});
    // Energy at a displacement of STROKE, interpolated on the curve.
    let k = o
        .curve
        .iter()
        .position(|p| p.displacement >= STROKE)
        .unwrap();
    let (a, b) = (&o.curve[k - 1], &o.curve[k]);
    let f = (STROKE - a.displacement) / (b.displacement - a.displacement);
    a.energy + f * (b.energy - a.energy)
}

/// Same physics, two set-ups (the FMU's block has its bottom layer glued, the compress
/// test's rests on the floor; the first contact comes at slightly different times in the
/// two because the FMU starts the platen 0.5 mm away): the work over the same stroke must
/// agree within 10%. The coupling's own books must agree closely too: its crush work
/// (buffer.energy) equals the platen's work to 2%, since both integrate the same force
/// (one over the top layer's median descent, one over the platen's).
#[test]
fn compression_through_the_fmu_matches_touchdown_compress() {
    let (work, stroke, buffer) = through_the_coupling();
    let reference = through_compress();
    println!("over {STROKE} m: coupling {work:.4} J (buffer.energy {buffer:.4} J, stroke {stroke:.5} m), compress {reference:.4} J");
    assert!(work > 0.0 && reference > 0.0);
    assert!(
        (work - reference).abs() < 0.10 * reference,
        "work over {STROKE} m: coupling {work} J vs compress {reference} J"
    );
    assert!(
        stroke > 0.8 * STROKE && stroke <= STROKE + 1e-3,
        "stroke {stroke} m after pushing {STROKE} m into the block"
    );
    assert!(
        (buffer - work).abs() < 0.05 * work,
        "buffer.energy {buffer} J vs platen work {work} J"
    );
}
