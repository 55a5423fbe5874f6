//! Restitution: a free impact on a flat rebounds at e times its approach speed. The
//! Hertzian dashpot 2 sqrt(5/6) beta sqrt(S_n m*) with beta from e reproduces e exactly
//! for this law (checked by integrating the same ODE independently), so the 2% bound
//! only has to absorb time-step error; a dashpot on the wrong stiffness (secant instead of
//! tangent) gives 0.748 at e = 0.7 and 0.383 at e = 0.3 (same ODE, integrated apart).

mod common;

use common::*;
use touchdown::engine::material::RollingModel;

#[test]
fn rebound_ratio_matches_e() {
    for e in [0.3, 0.7, 0.9] {
        for v in [0.5, 2.0] {
            let r = 0.005;
            let m = steel(e, 0.0, 0.0, RollingModel::None);
            let mut w = world(
                m,
                &[([0.0, 0.0, r + 1e-7], [0.0, 0.0, -v], r)],
                true,
                [0.0; 3],
                Some(2e-8),
            );
            let mut touched = false;
            for _ in 0..100_000 {
                w.step();
                let z = w.particles().pos[0][2];
                if z < r {
                    touched = true;
                }
                if touched && z > r {
                    break;
                }
            }
            let got = w.particles().vel[0][2] / v;
            let err = (got - e).abs() / e;
            assert!(err < 0.02, "e = {e} at {v} m/s: rebound ratio {got:.4}");
        }
    }
}
