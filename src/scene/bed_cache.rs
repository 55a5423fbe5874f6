//! The settled-bed cache: a footpad scene's bed read from the beds a package ships, else
//! from the bed cache's folder, else settled and kept there, written whole or not at all.
//!
//! No bed is kept in memory between calls: an FMU's library may stay loaded for the
//! importer's whole session, and a bed's bytes (megabytes, tens for the fine bed) would
//! outlive every instance that used them. The files are the cache: a bed read from one
//! costs a restore (milliseconds to a second), a settle seconds to tens of minutes.
//!
//! Two settles of one bed are one: threads of a process wait on one lock per bed, and
//! processes on a lock file beside the bed (`<bed file>.lock`, taken with the operating
//! system's advisory file lock and removed after), then read what the first one wrote.
//! Where the lock cannot be taken (a folder that is read only, a file system without locks)
//! both settle, and each writes a whole file: the second rename replaces the first's
//! equal file.

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

use super::bed::FootpadParams;
use super::bed_file::{read_bed, save_bed_noting, Bed};
pub use super::bed_folder::BedFolders;
use super::footpad::build_noting;
use super::lander::LanderSpec;
use crate::engine::EngineError;
use crate::world::World;

/// Where a bed came from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Found {
    /// Read from the shipped beds' file.
    Shipped(PathBuf),
    /// Read from the bed cache's file.
    Cache(PathBuf),
    /// Settled now; kept in this file, if it could be written.
    Settled(Option<PathBuf>),
}

/// One lock per bed: two threads asking for the same unsettled bed (two FMU instances, two
/// tests) wait for one settling instead of both settling it. It holds no bed.
fn build_lock(key: &str) -> Arc<Mutex<()>> {
    static LOCKS: OnceLock<Mutex<HashMap<String, Arc<Mutex<()>>>>> = OnceLock::new();
    LOCKS
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .entry(key.to_string())
        .or_default()
        .clone()
}

/// The scene for `params`, its bed read from `dir` (the bed cache) or settled and kept
/// there; `None`: settled, kept nowhere.
pub fn cached(
    params: &FootpadParams,
    dir: Option<&Path>,
) -> Result<(World, LanderSpec), EngineError> {
    cached_in(params, BedFolders::cache(dir))
}

/// The scene for `params` from `folders` ([`lookup`]).
pub fn cached_in(
    params: &FootpadParams,
    folders: BedFolders,
) -> Result<(World, LanderSpec), EngineError> {
    lookup(params, folders).map(|(w, s, _)| (w, s))
}

/// What reading a bed's file gave.
enum Read {
    Missing,
    Bad(String),
    Good(Box<Bed>),
}

fn read_file(path: &Path, params: &FootpadParams) -> Read {
    match std::fs::read(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Read::Missing,
        Err(e) => Read::Bad(format!("unreadable: {e}")),
        Ok(bytes) => match read_bed(&bytes, params) {
            Ok(b) => Read::Good(Box::new(b)),
            Err(e) => Read::Bad(e.to_string()),
        },
    }
}

fn take(b: Box<Bed>, path: &Path) -> (World, LanderSpec) {
    log::info!("settled bed read from {}", path.display());
    // Said as a note, not a warning: the settle warned once, and the named beds, which use
    // their whole settling time by design (docs/src/guide/beds.md), would make every read
    // a warning.
    if let Some(w) = b.warning {
        log::info!("when this bed was settled: {w}");
    }
    (b.world, b.spec)
}

/// The scene for `params`: its bed from `folders.shipped`, else from `folders.cache`, else
/// settled and written to `folders.cache` (atomically: [`write_atomic`]). A file there that
/// does not load as this bed (cut short, damaged, another build's, other parameters') is
/// passed over with a warning and, in the cache, replaced; a cache that cannot be written
/// is a warning too, and the bed is settled again next time.
pub fn lookup(
    params: &FootpadParams,
    folders: BedFolders,
) -> Result<(World, LanderSpec, Found), EngineError> {
    params.validate()?;
    let name = params.file_name();
    if let Some(d) = folders.shipped {
        let path = d.join(&name);
        match read_file(&path, params) {
            Read::Good(b) => {
                let (w, s) = take(b, &path);
                return Ok((w, s, Found::Shipped(path)));
            }
            Read::Bad(e) => log::warn!("ignoring the shipped bed {}: {e}", path.display()),
            Read::Missing => {}
        }
    }
    let Some(dir) = folders.cache else {
        let (w, s) = settle(params)?;
        return Ok((w, s, Found::Settled(None)));
    };
    let path = dir.join(&name);
    match read_file(&path, params) {
        Read::Good(b) => {
            let (w, s) = take(b, &path);
            return Ok((w, s, Found::Cache(path)));
        }
        Read::Bad(e) => log::warn!(
            "ignoring the cached bed {} and settling it again: {e}",
            path.display()
        ),
        Read::Missing => {}
    }
    let lock = build_lock(&path.to_string_lossy());
    let _settling = lock.lock().unwrap_or_else(|e| e.into_inner());
    let file_lock = FileLock::take(dir, &name);
    // Another thread or process may have settled it while this one waited.
    if let Read::Good(b) = read_file(&path, params) {
        let (w, s) = take(b, &path);
        return Ok((w, s, Found::Cache(path)));
    }
    log::info!(
        "settling bed {name} (not in {}), to keep in {}",
        folders
            .shipped
            .map(|d| format!("{} nor the cache", d.display()))
            .unwrap_or_else(|| "the cache".into()),
        dir.display()
    );
    let (w, spec, warning) = build_noting(params)?;
    if let Some(m) = &warning {
        log::warn!("{m}");
    }
    let bytes = save_bed_noting(params, &w, &spec, warning.as_deref());
    let kept = match write_atomic(dir, &name, &bytes) {
        Ok(p) => {
            log::info!("settled bed kept in {}", p.display());
            Some(p)
        }
        Err(e) => {
            log::warn!(
                "the settled bed could not be kept in {} ({e}): it will be settled again \
                 next time; name a writable folder (the FMU's `beds` parameter, `--beds`, or \
                 the environment variable {})",
                dir.display(),
                super::bed_folder::ENV_VAR
            );
            None
        }
    };
    drop(file_lock);
    Ok((w, spec, Found::Settled(kept)))
}

fn settle(params: &FootpadParams) -> Result<(World, LanderSpec), EngineError> {
    let (w, spec, warning) = build_noting(params)?;
    if let Some(m) = warning {
        log::warn!("{m}");
    }
    Ok((w, spec))
}

/// The bytes of `params`'s bed file in `dir`, settling it and writing the file first where it
/// is missing or does not load (the packager's shipped beds).
pub fn kept_bytes(params: &FootpadParams, dir: &Path) -> Result<Vec<u8>, EngineError> {
    let (_, _, found) = lookup(params, BedFolders::cache(Some(dir)))?;
    let path = match found {
        Found::Cache(p) | Found::Settled(Some(p)) => p,
        _ => {
            return Err(EngineError::Io(format!(
                "the settled bed could not be written to {}",
                dir.display()
            )))
        }
    };
    std::fs::read(&path).map_err(|e| EngineError::Io(format!("{}: {e}", path.display())))
}

/// Writes `bytes` to `dir/name` whole or not at all: into a temporary file in `dir`
/// (`.<name>.<random>.tmp`, which no lookup reads), flushed to disk, then renamed over
/// `name`, so a reader sees the old file or the new one, never part of one. Creates `dir`.
pub fn write_atomic(dir: &Path, name: &str, bytes: &[u8]) -> std::io::Result<PathBuf> {
    std::fs::create_dir_all(dir)?;
    let prefix = format!(".{name}.");
    let mut b = tempfile::Builder::new();
    b.prefix(&prefix).suffix(".tmp");
    // Readable by all, as a plain file would be (a temporary file is the owner's alone): a
    // cache folder may be shared, and the packager zips these files.
    #[cfg(unix)]
    b.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o644));
    let mut tmp = b.tempfile_in(dir)?;
    tmp.write_all(bytes)?;
    tmp.as_file().sync_all()?;
    let path = dir.join(name);
    tmp.persist(&path).map_err(|e| e.error)?;
    Ok(path)
}

/// The lock file of one bed across processes; released (and the file removed) on drop.
struct FileLock(Option<(std::fs::File, PathBuf)>);

impl FileLock {
    /// Takes the lock, waiting for a process that holds it; none where the file cannot be
    /// made or locked (the settle then goes ahead unlocked).
    fn take(dir: &Path, name: &str) -> Self {
        let path = dir.join(format!("{name}.lock"));
        let file = std::fs::create_dir_all(dir).and_then(|_| {
            std::fs::OpenOptions::new()
                .create(true)
                .truncate(false)
                .write(true)
                .open(&path)
        });
        let Ok(file) = file else {
            return Self(None);
        };
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                log::info!(
                    "waiting for another process settling the same bed ({})",
                    path.display()
                );
                if file.lock().is_err() {
                    return Self(None);
                }
            }
            Err(std::fs::TryLockError::Error(_)) => return Self(None),
        }
        Self(Some((file, path)))
    }
}

impl Drop for FileLock {
    fn drop(&mut self) {
        if let Some((file, path)) = self.0.take() {
            // Removed while still held: a process that opened it meanwhile waits on the old
            // file, then finds the bed written and reads it.
            let _ = std::fs::remove_file(&path);
            let _ = file.unlock();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::bed::BedSize;
    use crate::scene::bed_file::{load_bed, save_bed};

    /// The warnings logged on this thread (a logger for this test binary that keeps each
    /// thread's records apart, since tests run side by side).
    mod logged {
        use std::sync::{Mutex, Once};
        use std::thread::ThreadId;

        static RECORDS: Mutex<Vec<(ThreadId, log::Level, String)>> = Mutex::new(Vec::new());

        struct Keep;
        impl log::Log for Keep {
            fn enabled(&self, _: &log::Metadata) -> bool {
                true
            }
            fn log(&self, r: &log::Record) {
                RECORDS.lock().unwrap().push((
                    std::thread::current().id(),
                    r.level(),
                    r.args().to_string(),
                ));
            }
            fn flush(&self) {}
        }
        static KEEP: Keep = Keep;

        pub fn install() {
            static ONCE: Once = Once::new();
            ONCE.call_once(|| {
                log::set_logger(&KEEP).expect("no other logger in the lib's tests");
                log::set_max_level(log::LevelFilter::Info);
            });
        }

        /// This thread's records at `level` since the last call, removed.
        pub fn take(level: log::Level) -> Vec<String> {
            let me = std::thread::current().id();
            let mut all = RECORDS.lock().unwrap();
            let mut mine = Vec::new();
            all.retain(|(t, l, m)| {
                if *t == me && *l == level {
                    mine.push(m.clone());
                    false
                } else {
                    *t != me
                }
            });
            mine
        }
    }

    fn files(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn bed_file_round_trip_and_refusals() {
        let p = FootpadParams::tiny(4);
        let (w, spec) = cached(&p, None).unwrap();
        let bytes = save_bed(&p, &w, &spec);
        let (w2, spec2) = load_bed(&bytes, &p).unwrap();
        assert_eq!(spec, spec2);
        assert_eq!(w.save(), w2.save());
        let mut bad = bytes.clone();
        let k = bad.len() - 3;
        bad[k] ^= 1;
        assert!(load_bed(&bad, &p)
            .err()
            .unwrap()
            .to_string()
            .contains("checksum"));
        assert!(load_bed(&bytes, &FootpadParams::tiny(5)).is_err());
        // Cut short: the checksum fails too.
        let e = load_bed(&bytes[..bytes.len() / 2], &p).err().unwrap();
        assert!(e.to_string().contains("cut short"), "{e}");
    }

    /// Settled once into an empty folder, the bed is then read from it, bit for bit the
    /// world settled; the write leaves the bed file alone (no temporary file, no lock file);
    /// a leftover temporary file holding a good bed is not read (the lookup settles).
    #[test]
    fn a_bed_is_written_whole_then_read_and_a_temporary_file_is_not_read() {
        let dir = tempfile::tempdir().unwrap();
        let p = FootpadParams::tiny(11);
        let name = p.file_name();
        // A leftover temporary file of a write cut off before its rename, with a good bed.
        let (w0, s0) = crate::scene::footpad::build(&p).unwrap();
        let leftover = format!(".{name}.abc123.tmp");
        std::fs::write(dir.path().join(&leftover), save_bed(&p, &w0, &s0)).unwrap();
        let (w, spec, found) = lookup(&p, BedFolders::cache(Some(dir.path()))).unwrap();
        assert_eq!(found, Found::Settled(Some(dir.path().join(&name))));
        assert_eq!(files(dir.path()), vec![leftover.clone(), name.clone()]);
        assert_eq!(w.save(), w0.save());
        let (w2, spec2, found) = lookup(&p, BedFolders::cache(Some(dir.path()))).unwrap();
        assert_eq!(found, Found::Cache(dir.path().join(&name)));
        assert_eq!((w2.save(), spec2), (w.save(), spec));
        // And no bed is held in memory: with the file gone, the lookup settles again.
        std::fs::remove_file(dir.path().join(&name)).unwrap();
        let (_, _, found) = lookup(&p, BedFolders::cache(Some(dir.path()))).unwrap();
        assert!(matches!(found, Found::Settled(Some(_))), "{found:?}");
        let (_, _, found) = lookup(&p, BedFolders::cache(None)).unwrap();
        assert_eq!(found, Found::Settled(None));
    }

    #[test]
    fn the_atomic_write_replaces_and_leaves_no_temporary_file() {
        let dir = tempfile::tempdir().unwrap();
        let sub = dir.path().join("made/here");
        let p = write_atomic(&sub, "x.bed", b"first").unwrap();
        assert_eq!(p, sub.join("x.bed"));
        write_atomic(&sub, "x.bed", b"second, longer").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"second, longer");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(&p).unwrap().permissions().mode();
            assert_eq!(mode & 0o444, 0o444, "readable by all: {mode:o}");
        }
        assert_eq!(files(&sub), vec!["x.bed".to_string()]);
    }

    /// A damaged, cut-short or foreign file in the cache is passed over with a warning
    /// naming it and replaced by a freshly settled bed; the shipped folder is read first and
    /// never written.
    #[test]
    fn a_corrupt_or_foreign_cached_bed_is_warned_of_and_replaced() {
        logged::install();
        let dir = tempfile::tempdir().unwrap();
        let p = FootpadParams::tiny(12);
        let name = p.file_name();
        let path = dir.path().join(&name);
        let (w, s) = crate::scene::footpad::build(&p).unwrap();
        let good = save_bed(&p, &w, &s);
        let other = FootpadParams::tiny(13);
        let (wo, so) = crate::scene::footpad::build(&other).unwrap();
        let mut flipped = good.clone();
        let k = flipped.len() / 2;
        flipped[k] ^= 0x40;
        let cases: [(&str, Vec<u8>, &str); 4] = [
            ("damaged", flipped, "checksum"),
            ("cut short", good[..good.len() - 100].to_vec(), "checksum"),
            (
                "not a bed",
                b"hello".to_vec(),
                "not a Touchdown settled-bed file",
            ),
            (
                "another bed's file under this name",
                save_bed(&other, &wo, &so),
                "was built for",
            ),
        ];
        for (what, bytes, why) in cases {
            std::fs::write(&path, &bytes).unwrap();
            logged::take(log::Level::Warn);
            let (w2, _, found) = lookup(&p, BedFolders::cache(Some(dir.path()))).unwrap();
            assert_eq!(found, Found::Settled(Some(path.clone())), "{what}");
            let warned = logged::take(log::Level::Warn);
            assert!(
                warned.len() == 1 && warned[0].contains(&name) && warned[0].contains(why),
                "{what}: {warned:?}"
            );
            assert_eq!(std::fs::read(&path).unwrap(), good, "{what}: replaced");
            assert_eq!(w2.save(), w.save(), "{what}");
        }
        // A shipped folder is read before the cache, and a bad shipped file is only warned
        // of: the cache's good file serves.
        let shipped = tempfile::tempdir().unwrap();
        std::fs::write(shipped.path().join(&name), &good).unwrap();
        let both = BedFolders {
            shipped: Some(shipped.path()),
            cache: Some(dir.path()),
        };
        let (_, _, found) = lookup(&p, both).unwrap();
        assert_eq!(found, Found::Shipped(shipped.path().join(&name)));
        std::fs::write(shipped.path().join(&name), b"junk").unwrap();
        logged::take(log::Level::Warn);
        let (_, _, found) = lookup(&p, both).unwrap();
        assert_eq!(found, Found::Cache(path.clone()));
        assert_eq!(logged::take(log::Level::Warn).len(), 1);
        assert_eq!(std::fs::read(shipped.path().join(&name)).unwrap(), b"junk");
    }

    /// A cache folder that cannot be written (a file stands where it should be) is a
    /// warning: the scene is still built.
    #[test]
    fn an_unwritable_cache_is_a_warning_not_a_failure() {
        logged::install();
        let dir = tempfile::tempdir().unwrap();
        let blocked = dir.path().join("a-file");
        std::fs::write(&blocked, b"").unwrap();
        let p = FootpadParams::tiny(14);
        logged::take(log::Level::Warn);
        let (w, _, found) = lookup(&p, BedFolders::cache(Some(&blocked))).unwrap();
        assert_eq!(found, Found::Settled(None));
        assert!(w.particles().len() > 100);
        let warned = logged::take(log::Level::Warn);
        assert!(
            warned.iter().any(|m| m.contains("could not be kept")),
            "{warned:?}"
        );
    }

    /// The file name and the header's recipe change with every input of the bed, and a
    /// file of one is refused as another.
    #[test]
    fn the_key_changes_with_every_input_of_the_bed() {
        let base = FootpadParams::tiny(1);
        let custom = |f: &dyn Fn(&mut crate::scene::custom_bed::CustomBed)| {
            let mut c = crate::scene::custom_bed::CustomBed {
                pad_radius: 0.03,
                container_radius: 0.045,
                depth: 0.05,
                zones: [[0.005, 0.0, 0.0]; 4],
                zone_count: 1,
                raised: [0.0; 2],
                rolling_friction: crate::scene::custom_bed::DEFAULT_ROLLING_FRICTION,
                settle_s: crate::scene::custom_bed::DEFAULT_SETTLE_S,
            };
            f(&mut c);
            FootpadParams {
                size: BedSize::Custom(c),
                ..base
            }
        };
        let variants = [
            base,
            FootpadParams { seed: 2, ..base },
            FootpadParams {
                slope_deg: 5.0,
                ..base
            },
            FootpadParams {
                gravity: 9.81,
                ..base
            },
            FootpadParams {
                size: BedSize::Full,
                ..base
            },
            FootpadParams {
                size: BedSize::CoarseGrainedTiny,
                ..base
            },
            FootpadParams {
                size: BedSize::Stiff(1),
                ..base
            },
            custom(&|_| {}),
            custom(&|c| c.zones[0][0] = 0.004),
            custom(&|c| c.pad_radius = 0.031),
            custom(&|c| c.depth = 0.06),
            custom(&|c| c.rolling_friction = 0.3),
            custom(&|c| c.settle_s = 4.0),
            custom(&|c| c.raised = [0.02, 0.01]),
        ];
        let names: std::collections::HashSet<String> =
            variants.iter().map(|p| p.file_name()).collect();
        assert_eq!(names.len(), variants.len(), "{names:?}");
        // The recipe covers what the name's size does not: the materials (Stiff(1) is the
        // wide bed's geometry with stiffer grains), the grain radii, the settling.
        let recipes: std::collections::HashSet<Vec<u8>> = [
            BedSize::Wide,
            BedSize::Stiff(1),
            BedSize::Fine,
            BedSize::CoarseGrained,
        ]
        .into_iter()
        .map(crate::scene::footpad::recipe)
        .collect();
        assert_eq!(recipes.len(), 4);
        for p in &variants {
            let name = p.file_name();
            assert!(
                name.contains(&format!("-v{}-", crate::scene::bed_file::BED_VERSION)),
                "{name}"
            );
        }
        // The header holds the parameters and the recipe whole: a file written for one bed
        // and found under another's name is refused.
        let (w, s) = crate::scene::footpad::build(&base).unwrap();
        let bytes = save_bed(&base, &w, &s);
        for p in &variants[1..] {
            assert!(load_bed(&bytes, p).is_err(), "{p:?}");
        }
        assert!(load_bed(&bytes, &base).is_ok());
    }
}
