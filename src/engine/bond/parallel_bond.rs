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
    /// Elastic energy held after the step, J.
    pub energy: f64,
    /// Elastic energy released by breaking this step, J.
    pub released: f64,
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

/// Advances bond `b` by `dt` with the particles' current state and returns its forces.
/// Formulas as the study gives them: dF_n = -v_n S_n A dt, dF_t = -v_t S_t A dt,
/// dM_n = -w_n S_t J dt, dM_t = -w_t S_n (J/2) dt; breaks when
/// sigma = -F_n/A + 2|M_t| R_B/J >= sigma_c or tau = |F_t|/A + |M_n| R_B/J >= tau_c.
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
    b.f_t = rotate_about(project_keep_length(b.f_t, n), n, spin);
    b.m_t = rotate_about(project_keep_length(b.m_t, n), n, spin);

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

    let sigma = -b.f_n / a + 2.0 * norm(b.m_t) * b.radius / jp;
    let tau = norm(b.f_t) / a + b.m_n.abs() * b.radius / jp;
    if sigma >= b.sigma_c || tau >= b.tau_c {
        let released = bond_energy(b);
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
    let f_j = add(scale(n, b.f_n), b.f_t);
    let m_j = add(scale(n, b.m_n), b.m_t);
    let t_i = sub(cross(scale(n, li), scale(f_j, -1.0)), m_j);
    let t_j = add(cross(scale(n, -lj), f_j), m_j);
    BondOutput {
        f_j,
        t_i,
        t_j,
        energy: bond_energy(b),
        released: 0.0,
        broke: false,
    }
}
