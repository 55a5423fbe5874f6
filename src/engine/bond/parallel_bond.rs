//! The Potyondy-Cundall parallel bond: incremental normal and shear forces, twisting and
//! bending moments, and breakage on tensile or shear strength.

use super::Bond;
use crate::engine::vec3::*;

/// What a bond puts on its two particles in one step.
#[derive(Clone, Copy, Debug, Default)]
pub struct BondOutput {
    /// Force on j, N (i receives the opposite).
    pub f_j: V3,
    /// Torque on i, N m.
    pub t_i: V3,
    /// Torque on j, N m.
    pub t_j: V3,
    /// Elastic energy held after the step, J: made by the bond pass on the steps whose
    /// energies are read ([`bond_energy`]), else 0.
    pub energy: f64,
    /// Energy dissipated this step, J: the elastic energy released by breaking, or the
    /// plastic work of a ductile bond's hinge.
    pub released: f64,
    /// The dashpots' force on j, N, and moment on j, N m (a damped bond's; in `f_j` and the
    /// torques too): the ledger books their work with the end-of-step velocities, as it
    /// books the contacts' dashpots.
    pub damp_f: V3,
    /// See `damp_f`.
    pub damp_m: V3,
    /// True when the bond broke this step.
    pub broke: bool,
}

/// Elastic energy of a bond's current forces and moments, J.
pub fn bond_energy(b: &Bond) -> f64 {
    let a = b.area();
    let j = b.polar_moment();
    b.f_n * b.f_n / (2.0 * b.s_n * a)
        + norm2(b.f_t) / (2.0 * b.s_t * a)
        + b.m_n * b.m_n / (2.0 * b.s_t * j)
        + norm2(b.m_t) / (b.s_n * j)
}

/// Plastic stretch and slip at which a ductile bond tears, as a fraction of its length
/// (the sum of the two radii): foil torn at a quarter of the strip stretched past yield.
pub const TEAR: f64 = 0.25;

/// Advances bond `b` by `dt` with the particles' current state and returns its forces.
/// Formulas as the study gives them: dF_n = -v_n S_n A dt, dF_t = -v_t S_t A dt,
/// dM_n = -w_n S_t J dt, dM_t = -w_t S_n (J/2) dt; breaks when
/// sigma = -F_n/A + 2|M_t| R_B/J >= sigma_c or tau = |F_t|/A + |M_n| R_B/J >= tau_c.
/// A ductile bond (finite M_p) instead caps each part at its yield: |M_t| <= M_p (a plastic
/// hinge), tension and compression at sigma_c A, shear at tau_c A, twist at tau_c J / R_B;
/// the elastic energy of each excess, x^2 - y^2 over twice the stiffness, is dissipated, and the bond
/// tears once its plastic stretch and slip (not its squash) reach [`TEAR`] of its length.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn bond_forces(
    b: &mut Bond,
    xi: V3,
    xj: V3,
    vi: V3,
    vj: V3,
    wi: V3,
    wj: V3,
    ri: f64,
    rj: f64,
    dt: f64,
) -> BondOutput {
    let d = sub(xj, xi);
    let dist = norm(d);
    if dist == 0.0 {
        return BondOutput::default();
    }
    let n = scale(d, 1.0 / dist);
    // The bond sits where the centre line crosses the contact plane; lever arms in
    // proportion to the radii, so the law holds for pairs made with a gap too.
    let li = dist * ri / (ri + rj);
    let lj = dist - li;
    let spin = 0.5 * dot(add(wi, wj), n) * dt;
    // Both turn by the same angle: one sine and cosine (rotate_about's, bit for bit).
    let sc = sin_cos(spin);
    let turn = |v: V3| {
        let v = project_keep_length(v, n);
        if spin == 0.0 {
            v
        } else {
            rotate_about_sin_cos(v, n, sc)
        }
    };
    b.f_t = turn(b.f_t);
    b.m_t = turn(b.m_t);

    let vci = add(vi, cross(wi, scale(n, li)));
    let vcj = add(vj, cross(wj, scale(n, -lj)));
    let v = sub(vcj, vci);
    let vn = dot(v, n);
    let vt = sub(v, scale(n, vn));
    let w = sub(wj, wi);
    let wn = dot(w, n);
    let wt = sub(w, scale(n, wn));

    let a = b.area();
    let jp = b.polar_moment();
    b.f_n -= vn * b.s_n * a * dt;
    b.f_t = sub(b.f_t, scale(vt, b.s_t * a * dt));
    b.m_n -= wn * b.s_t * jp * dt;
    b.m_t = sub(b.m_t, scale(wt, b.s_n * 0.5 * jp * dt));

    let mut plastic = 0.0;
    let bend = norm(b.m_t);
    let broken = if b.m_p.is_finite() {
        // Ductile: every component is capped at its yield (tension sigma_c A, shear
        // tau_c A, twist tau_c J / R_B, bending M_p) and the excess elastic energy is
        // dissipated; stretch and slip past yield accumulate until the foil tears.
        let cap = |x: f64, y: f64, k: f64, plastic: &mut f64| -> f64 {
            if x > y {
                *plastic += (x * x - y * y) / (2.0 * k);
                y
            } else {
                x
            }
        };
        let f_y = b.sigma_c * a;
        if -b.f_n > f_y {
            b.u_p += (-b.f_n - f_y) / (b.s_n * a);
            b.f_n = -cap(-b.f_n, f_y, b.s_n * a, &mut plastic);
        } else if b.f_n > f_y {
            // Squashed past yield: it flows, but a foil does not tear in compression.
            b.f_n = cap(b.f_n, f_y, b.s_n * a, &mut plastic);
        }
        let ft = norm(b.f_t);
        let f_ty = b.tau_c * a;
        if ft > f_ty {
            b.u_p += (ft - f_ty) / (b.s_t * a);
            b.f_t = scale(b.f_t, cap(ft, f_ty, b.s_t * a, &mut plastic) / ft);
        }
        let m_ny = b.tau_c * jp / b.radius;
        if b.m_n.abs() > m_ny {
            b.m_n = b.m_n.signum() * cap(b.m_n.abs(), m_ny, b.s_t * jp, &mut plastic);
        }
        if bend > b.m_p {
            b.m_t = scale(
                b.m_t,
                cap(bend, b.m_p, 0.5 * b.s_n * jp, &mut plastic) / bend,
            );
        }
        b.u_p >= TEAR * (ri + rj)
    } else {
        let sigma = -b.f_n / a + 2.0 * bend * b.radius / jp;
        let tau = norm(b.f_t) / a + b.m_n.abs() * b.radius / jp;
        sigma >= b.sigma_c || tau >= b.tau_c
    };
    if broken {
        let released = bond_energy(b) + plastic;
        b.intact = false;
        b.f_n = 0.0;
        b.f_t = [0.0; 3];
        b.m_n = 0.0;
        b.m_t = [0.0; 3];
        return BondOutput {
            released,
            broke: true,
            ..Default::default()
        };
    }
    let mut f_j = add(scale(n, b.f_n), b.f_t);
    let mut m_j = add(scale(n, b.m_n), b.m_t);
    let (mut damp_f, mut damp_m) = ([0.0; 3], [0.0; 3]);
    if b.damping > 0.0 {
        // Beside each spring a dashpot of tau times its stiffness, on the same rates; it
        // is not part of the springs' state, so it neither breaks the bond nor is stored.
        let tau = b.damping;
        let f_d = scale(add(scale(n, vn * b.s_n * a), scale(vt, b.s_t * a)), -tau);
        let m_d = scale(
            add(scale(n, wn * b.s_t * jp), scale(wt, 0.5 * b.s_n * jp)),
            -tau,
        );
        f_j = add(f_j, f_d);
        m_j = add(m_j, m_d);
        (damp_f, damp_m) = (f_d, m_d);
    }
    let t_i = sub(cross(scale(n, li), scale(f_j, -1.0)), m_j);
    let t_j = add(cross(scale(n, -lj), f_j), m_j);
    BondOutput {
        f_j,
        t_i,
        t_j,
        energy: 0.0,
        released: plastic,
        damp_f,
        damp_m,
        broke: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bond(m_p: f64) -> Bond {
        Bond {
            i: 0,
            j: 1,
            radius: 1e-4,
            s_n: 1e14,
            s_t: 4e13,
            sigma_c: 1e9,
            tau_c: 1e9,
            m_p,
            u_p: 0.0,
            damping: 0.0,
            f_n: 0.0,
            f_t: [0.0; 3],
            m_n: 0.0,
            m_t: [0.0; 3],
            intact: true,
        }
    }

    /// One step of turning particle j about y at `w` (rad/s) against a fixed i.
    fn turn(b: &mut Bond, w: f64, dt: f64) -> BondOutput {
        let r = 1e-4;
        bond_forces(
            b,
            [0.0; 3],
            [0.0, 0.0, 2.0 * r],
            [0.0; 3],
            [0.0; 3],
            [0.0; 3],
            [0.0, w, 0.0],
            r,
            r,
            dt,
        )
    }

    /// Bends a bond for `n` steps of `dt` at `w`; returns the bending moment and the energy
    /// dissipated.
    fn bend(b: &mut Bond, w: f64, n: usize, dt: f64) -> (f64, f64) {
        let mut dissipated = 0.0;
        for _ in 0..n {
            let o = turn(b, w, dt);
            assert!(!o.broke);
            dissipated += o.released;
        }
        (norm(b.m_t), dissipated)
    }

    /// A ductile bond bent past its plastic moment: elastic with stiffness S_n J / 2 up to
    /// M_p, then a hinge at M_p that dissipates M_p times the plastic turn, and elastic
    /// unloading from there. The moments agree to rounding (1e-9); the dissipation also
    /// holds each step's overshoot k dtheta^2 / 2, a share k dtheta / (2 M_p) = 1e-3 of
    /// it here, hence 1.5e-3.
    #[test]
    fn a_ductile_bond_hinges_at_its_plastic_moment() {
        let mut b = bond(0.0);
        let k = b.s_n * 0.5 * b.polar_moment();
        let m_p = 0.5 * k * 1e-3; // yields at 0.5 mrad
        b.m_p = m_p;
        let (w, dt) = (1.0, 1e-6);
        // 1 mrad of turn: 0.5 elastic, 0.5 plastic.
        let (m, d) = bend(&mut b, w, 1000, dt);
        assert!((m - m_p).abs() < 1e-9 * m_p, "{m} vs {m_p}");
        let want = m_p * 0.5e-3;
        assert!((d - want).abs() < 1.5e-3 * want, "dissipated {d} vs {want}");
        // Turning back 0.25 mrad unloads elastically.
        let (m, d) = bend(&mut b, -w, 250, dt);
        assert!((m - (m_p - k * 0.25e-3)).abs() < 1e-9 * m_p, "{m}");
        assert_eq!(d, 0.0);
        assert!(b.intact);
        // A brittle bond of the same strength snaps instead: sigma_c on the bending stress.
        let mut s = bond(f64::INFINITY);
        s.sigma_c = 2.0 * m_p * s.radius / s.polar_moment();
        let broke = (0..1000).any(|_| turn(&mut s, w, dt).broke);
        assert!(broke);
    }
}
