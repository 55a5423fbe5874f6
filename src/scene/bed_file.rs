//! The settled-bed file: a settled footpad scene as bytes (magic, version, CRC-32, then the
//! parameters it was built from, its lander spec and its world), for the bed cache and the
//! FMU's resources.

use serde::{Deserialize, Serialize};

use super::bed::FootpadParams;
use super::lander::LanderSpec;
use crate::engine::EngineError;
use crate::world::World;

/// Version of the settled-bed file layout and of the recipe: bump it when either changes,
/// so a stale cached bed is rebuilt rather than used.
/// 4: the lander's surface plane passes under the up-slope rim ([`super::lander::surface_point`]). 5: the
/// world inside is a version 4 snapshot (bonds carry a damping time). 6: the file carries
/// its recipe ([`super::footpad::recipe`]) and the pour's warning. 7: the world inside is a
/// version 5 snapshot (it keeps its two-rate state). 8: the pour settles up to 10 s and
/// its undamped end keeps the contacts' histories.
pub const BED_VERSION: u32 = 8;
const BED_MAGIC: &[u8; 8] = b"TDBED\0\0\0";

impl FootpadParams {
    /// A file name that identifies these parameters, for a cache of settled beds: the bed's
    /// name (a scene file's laid-out bed: a checksum of its geometry, grains and settling),
    /// seed, slope, gravity, the file version and a checksum of the recipe (materials,
    /// grain radius, settling, snapshot layout: [`super::footpad::recipe`]). The file's
    /// header holds the parameters and the recipe whole, which [`load_bed`] compares.
    pub fn file_name(&self) -> String {
        let size = self.size.name();
        format!(
            "footpad-{size}-seed{}-slope{:016x}-g{:016x}-v{BED_VERSION}-r{:08x}.bed",
            self.seed,
            self.slope_deg.to_bits(),
            self.gravity.to_bits(),
            crc32fast::hash(&super::footpad::recipe(self.size)),
        )
    }
}

#[derive(Serialize, Deserialize)]
struct BedFile {
    params: FootpadParams,
    recipe: Vec<u8>,
    /// What the pour said when it ran out of settling time, noted again on every read.
    warning: Option<String>,
    spec: LanderSpec,
    world: Vec<u8>,
}

/// A bed read from its file.
pub struct Bed {
    /// The settled scene.
    pub world: World,
    /// Its lander.
    pub spec: LanderSpec,
    /// The pour's warning, if it ran out of settling time.
    pub warning: Option<String>,
}

/// A settled scene as bytes (magic, version, CRC-32, payload), for a cache or the FMU's
/// resources.
pub fn save_bed(params: &FootpadParams, world: &World, spec: &LanderSpec) -> Vec<u8> {
    save_bed_noting(params, world, spec, None)
}

/// [`save_bed`] with the pour's warning ([`super::footpad::build_noting`]).
pub fn save_bed_noting(
    params: &FootpadParams,
    world: &World,
    spec: &LanderSpec,
    warning: Option<&str>,
) -> Vec<u8> {
    let payload = postcard::to_allocvec(&BedFile {
        params: *params,
        recipe: super::footpad::recipe(params.size),
        warning: warning.map(str::to_string),
        spec: spec.clone(),
        world: world.save(),
    })
    .expect("bed serializes");
    let mut out = Vec::with_capacity(payload.len() + 16);
    out.extend_from_slice(BED_MAGIC);
    out.extend_from_slice(&BED_VERSION.to_le_bytes());
    out.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
    out.extend_from_slice(&payload);
    out
}

/// Reads a bed saved by [`save_bed`]; refuses a damaged one or one built from other
/// parameters.
pub fn load_bed(bytes: &[u8], want: &FootpadParams) -> Result<(World, LanderSpec), EngineError> {
    read_bed(bytes, want).map(|b| (b.world, b.spec))
}

/// [`load_bed`], with the pour's warning. Refuses a file that is not a settled bed, one of
/// another version, one whose checksum fails (cut short, damaged), one built from other
/// parameters or by another recipe.
pub fn read_bed(bytes: &[u8], want: &FootpadParams) -> Result<Bed, EngineError> {
    if bytes.len() < 16 || &bytes[..8] != BED_MAGIC {
        return Err(EngineError::Corrupt(
            "not a Touchdown settled-bed file".into(),
        ));
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().unwrap());
    if version != BED_VERSION {
        return Err(EngineError::Corrupt(format!(
            "settled bed version {version}, this build reads {BED_VERSION}"
        )));
    }
    let crc = u32::from_le_bytes(bytes[12..16].try_into().unwrap());
    if crc32fast::hash(&bytes[16..]) != crc {
        return Err(EngineError::Corrupt(
            "settled bed checksum mismatch (the file is cut short or damaged)".into(),
        ));
    }
    let f: BedFile = postcard::from_bytes(&bytes[16..]).map_err(|e| {
        EngineError::Corrupt(format!(
            "settled bed payload: {e} (its checksum holds, so another build wrote it)"
        ))
    })?;
    if f.params != *want {
        return Err(EngineError::Corrupt(format!(
            "settled bed was built for {:?}, not {:?}",
            f.params, want
        )));
    }
    if f.recipe != super::footpad::recipe(want.size) {
        return Err(EngineError::Corrupt(
            "settled bed was built by another recipe (materials, grain radius or settling \
             differ: another build of Touchdown wrote it)"
                .into(),
        ));
    }
    Ok(Bed {
        world: World::restore(&f.world)?,
        spec: f.spec,
        warning: f.warning,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A file of the same parameters settled by another recipe (a build whose materials or
    /// settling differ), its checksum intact, is refused as such.
    #[test]
    fn a_bed_of_another_recipe_is_refused() {
        let p = FootpadParams::tiny(21);
        let (w, spec) = super::super::footpad::build(&p).unwrap();
        let bytes = save_bed(&p, &w, &spec);
        assert!(read_bed(&bytes, &p).is_ok());
        let mut f: BedFile = postcard::from_bytes(&bytes[16..]).unwrap();
        f.recipe[0] ^= 1;
        let payload = postcard::to_allocvec(&f).unwrap();
        let mut other = bytes[..12].to_vec();
        other.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
        other.extend_from_slice(&payload);
        let e = read_bed(&other, &p).err().unwrap().to_string();
        assert!(e.contains("another recipe"), "{e}");
        // The pour's warning travels with the bed.
        let noted = save_bed_noting(&p, &w, &spec, Some("the pour had not settled"));
        let b = read_bed(&noted, &p).unwrap();
        assert_eq!(b.warning.as_deref(), Some("the pour had not settled"));
        assert_eq!(read_bed(&bytes, &p).unwrap().warning, None);
    }
}
