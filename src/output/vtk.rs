//! VTK XML PolyData (.vtp) of particles and bonds, and the .pvd series that lists them.
//!
//! Particles are vertices with point data `radius` (m), `velocity` (m/s), `material` (id),
//! `kind` (0 a regolith grain, 1 the buffer's: [`ParticleKind`]), `broken_bonds` (how many
//! of the particle's bonds have broken) and `id` (stable). Bonds are lines between their
//! particles' centres with cell data `intact` (1 or 0). Files are ASCII, which ParaView and
//! meshio read.

use std::fmt::Write as _;
use std::io::Write;
use std::path::Path;

use serde::Serialize;

use crate::world::World;

/// What a particle is, for colouring a frame or a section.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ParticleKind {
    /// A regolith grain (material `regolith`).
    Grain,
    /// Any other particle: the buffer's foil (the bed's grains are the only regolith).
    Buffer,
}

impl ParticleKind {
    /// The value the `kind` point array holds.
    pub fn code(self) -> i32 {
        match self {
            ParticleKind::Grain => 0,
            ParticleKind::Buffer => 1,
        }
    }
}

/// The kind of particle `k` (current index) of `world`.
pub fn particle_kind(world: &World, k: usize) -> ParticleKind {
    let m = world.particles().material[k];
    if world.materials().get(m).name == "regolith" {
        ParticleKind::Grain
    } else {
        ParticleKind::Buffer
    }
}

fn header(out: &mut String) {
    out.push_str("<?xml version=\"1.0\"?>\n");
    out.push_str(
        "<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n<PolyData>\n",
    );
}

fn points(out: &mut String, pos: &[[f64; 3]]) {
    out.push_str(
        "<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n",
    );
    for p in pos {
        let _ = writeln!(out, "{} {} {}", p[0], p[1], p[2]);
    }
    out.push_str("</DataArray>\n</Points>\n");
}

fn cells(out: &mut String, tag: &str, conn: &[usize], per: usize) {
    let _ = writeln!(out, "<{tag}>");
    out.push_str("<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
    for c in conn.chunks(16) {
        let s: Vec<String> = c.iter().map(|v| v.to_string()).collect();
        let _ = writeln!(out, "{}", s.join(" "));
    }
    out.push_str("</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    let n = conn.len() / per;
    for k in 0..n {
        let _ = write!(out, "{} ", (k + 1) * per);
        if k % 16 == 15 {
            out.push('\n');
        }
    }
    let _ = writeln!(out, "\n</DataArray>\n</{tag}>");
}

fn write(path: &Path, text: &str) -> std::io::Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    f.write_all(text.as_bytes())?;
    f.flush()
}

/// Per-particle count of broken bonds, by current index.
pub fn broken_counts(world: &World) -> Vec<u32> {
    let mut n = vec![0u32; world.particles().len()];
    for b in world.bonds().bonds.iter().filter(|b| !b.intact) {
        n[b.i as usize] += 1;
        n[b.j as usize] += 1;
    }
    n
}

/// Writes the particles of `world` as a .vtp file.
pub fn write_particles(path: &Path, world: &World) -> std::io::Result<()> {
    let ps = world.particles();
    let n = ps.len();
    let broken = broken_counts(world);
    let mut out = String::with_capacity(n * 120 + 1024);
    header(&mut out);
    let _ = writeln!(out, "<Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">");
    out.push_str("<PointData Scalars=\"radius\" Vectors=\"velocity\">\n");
    out.push_str("<DataArray type=\"Float64\" Name=\"radius\" format=\"ascii\">\n");
    for r in &ps.radius {
        let _ = writeln!(out, "{r}");
    }
    out.push_str("</DataArray>\n<DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"ascii\">\n");
    for v in &ps.vel {
        let _ = writeln!(out, "{} {} {}", v[0], v[1], v[2]);
    }
    out.push_str("</DataArray>\n<DataArray type=\"Int32\" Name=\"material\" format=\"ascii\">\n");
    for m in &ps.material {
        let _ = writeln!(out, "{m}");
    }
    out.push_str("</DataArray>\n<DataArray type=\"Int32\" Name=\"kind\" format=\"ascii\">\n");
    for k in 0..n {
        let _ = writeln!(out, "{}", particle_kind(world, k).code());
    }
    out.push_str(
        "</DataArray>\n<DataArray type=\"Int32\" Name=\"broken_bonds\" format=\"ascii\">\n",
    );
    for b in &broken {
        let _ = writeln!(out, "{b}");
    }
    out.push_str("</DataArray>\n<DataArray type=\"Int64\" Name=\"id\" format=\"ascii\">\n");
    for i in &ps.id {
        let _ = writeln!(out, "{i}");
    }
    out.push_str("</DataArray>\n</PointData>\n");
    points(&mut out, &ps.pos);
    let conn: Vec<usize> = (0..n).collect();
    cells(&mut out, "Verts", &conn, 1);
    out.push_str("</Piece>\n</PolyData>\n</VTKFile>\n");
    write(path, &out)
}

/// Writes the bonds of `world` (intact and broken) as lines in a .vtp file.
pub fn write_bonds(path: &Path, world: &World) -> std::io::Result<()> {
    let ps = world.particles();
    let bonds = &world.bonds().bonds;
    let n = ps.len();
    let nb = bonds.len();
    let mut out = String::with_capacity(n * 60 + nb * 20 + 1024);
    header(&mut out);
    let _ = writeln!(out, "<Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"0\" NumberOfLines=\"{nb}\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">");
    points(&mut out, &ps.pos);
    let mut conn = Vec::with_capacity(2 * nb);
    for b in bonds {
        conn.push(b.i as usize);
        conn.push(b.j as usize);
    }
    cells(&mut out, "Lines", &conn, 2);
    out.push_str("<CellData Scalars=\"intact\">\n<DataArray type=\"UInt8\" Name=\"intact\" format=\"ascii\">\n");
    for (k, b) in bonds.iter().enumerate() {
        let _ = write!(out, "{} ", b.intact as u8);
        if k % 32 == 31 {
            out.push('\n');
        }
    }
    out.push_str(
        "\n</DataArray>\n<DataArray type=\"Float64\" Name=\"load_ratio\" format=\"ascii\">\n",
    );
    for (k, b) in bonds.iter().enumerate() {
        let _ = write!(out, "{:.4} ", b.load_ratio());
        if k % 16 == 15 {
            out.push('\n');
        }
    }
    out.push_str("\n</DataArray>\n</CellData>\n</Piece>\n</PolyData>\n</VTKFile>\n");
    write(path, &out)
}

/// Writes a ParaView collection: `(time, file name relative to the .pvd)` entries.
pub fn write_pvd(path: &Path, entries: &[(f64, String)]) -> std::io::Result<()> {
    let mut out = String::new();
    out.push_str(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n",
    );
    for (t, f) in entries {
        let _ = writeln!(
            out,
            "<DataSet timestep=\"{t}\" group=\"\" part=\"0\" file=\"{f}\"/>"
        );
    }
    out.push_str("</Collection>\n</VTKFile>\n");
    write(path, &out)
}
