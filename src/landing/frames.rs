//! VTK frames of a landing for ParaView: every particle (position, velocity, radius, kind)
//! every so many milliseconds of simulated time, listed in a `.pvd` collection.

use std::path::{Path, PathBuf};

use super::Sample;
use crate::fidelity::Model;
use crate::output::vtk;

/// Largest gap between frames, ms: a landing lasts some 300 ms.
pub const MAX_EVERY_MS: f64 = 1000.0;

/// Writes frames of a landing into a folder.
#[derive(Debug)]
pub struct Frames {
    dir: PathBuf,
    every_s: f64,
    next_s: f64,
    entries: Vec<(f64, String)>,
}

impl Frames {
    /// Frames every `every_ms` ms into `dir` (made if missing). Refused: a gap that is not
    /// positive or longer than [`MAX_EVERY_MS`], a level without particles.
    pub fn new(dir: &Path, every_ms: f64, model: &Model) -> Result<Self, String> {
        if !(every_ms.is_finite() && every_ms > 0.0 && every_ms <= MAX_EVERY_MS) {
            return Err(format!(
                "--vtk-every must lie in (0, {MAX_EVERY_MS}] ms, got {every_ms}"
            ));
        }
        if !matches!(model, Model::Dem(..)) {
            return Err(
                "--vtk-every: the analytic level has no particles to write; land at \
                 fidelity coarse or fine"
                    .into(),
            );
        }
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            every_s: 1e-3 * every_ms,
            next_s: 0.0,
            entries: Vec::new(),
        })
    }

    /// Writes a frame when `s` reaches the next frame time (the first at the first step).
    pub fn see(&mut self, s: &Sample, model: &Model) -> Result<(), String> {
        let Model::Dem(c, _) = model else {
            return Ok(());
        };
        // Half a step's slack, so that frames land on the steps nearest their times.
        if s.t + 1e-9 < self.next_s {
            return Ok(());
        }
        let name = format!("particles_{:05}.vtp", self.entries.len());
        let path = self.dir.join(&name);
        vtk::write_particles(&path, c.world()).map_err(|e| format!("{}: {e}", path.display()))?;
        self.entries.push((s.t, name));
        while self.next_s <= s.t + 1e-9 {
            self.next_s += self.every_s;
        }
        Ok(())
    }

    /// Writes the `.pvd` collection of the frames written, `landing.pvd`; its path.
    pub fn finish(&self) -> Result<PathBuf, String> {
        let p = self.dir.join("landing.pvd");
        vtk::write_pvd(&p, &self.entries).map_err(|e| format!("{}: {e}", p.display()))?;
        Ok(p)
    }

    /// Frames written so far.
    pub fn count(&self) -> usize {
        self.entries.len()
    }
}
