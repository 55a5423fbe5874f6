//! Where settled beds are looked for and kept: the beds a package ships (read only) and the
//! user's bed cache, whose folder a caller names or the environment gives.

use std::ffi::{OsStr, OsString};
use std::path::{Path, PathBuf};

/// The environment variable that names the bed cache's folder when the caller (the FMU's
/// `beds` parameter, the CLI's `--beds`) does not.
pub const ENV_VAR: &str = "TOUCHDOWN_BEDS";

/// The folders a settled bed is looked for in, in this order, before it is settled.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BedFolders<'a> {
    /// Beds a package ships (an FMU's `resources/beds`): read, never written.
    pub shipped: Option<&'a Path>,
    /// The bed cache: read, and a bed settled for want of one is kept here.
    pub cache: Option<&'a Path>,
}

impl<'a> BedFolders<'a> {
    /// The cache folder alone (or none).
    pub fn cache(cache: Option<&'a Path>) -> Self {
        Self {
            shipped: None,
            cache,
        }
    }
}

/// The bed cache's folder: `given` (a parameter's or a flag's value) unless empty, else the
/// environment variable [`ENV_VAR`] unless empty, else `touchdown/beds` under the user's
/// cache folder (`platform_cache`, see [`platform_cache_dir`]); None where there is none.
pub fn resolve(
    given: Option<&str>,
    env: Option<&OsStr>,
    platform_cache: Option<PathBuf>,
) -> Option<PathBuf> {
    if let Some(g) = given.filter(|g| !g.is_empty()) {
        return Some(PathBuf::from(g));
    }
    if let Some(e) = env.filter(|e| !e.is_empty()) {
        return Some(PathBuf::from(e));
    }
    platform_cache.map(|c| c.join("touchdown").join("beds"))
}

/// The user's cache folder by the XDG rule: `$XDG_CACHE_HOME` where it is an absolute path,
/// else `.cache` in the home folder.
pub fn xdg_cache_dir(xdg_cache_home: Option<&OsStr>, home: Option<&Path>) -> Option<PathBuf> {
    xdg_cache_home
        .map(PathBuf::from)
        .filter(|p| p.is_absolute())
        .or_else(|| home.map(|h| h.join(".cache")))
}

/// The user's cache folder on this platform: the XDG rule ([`xdg_cache_dir`]) on Linux and
/// the other Unixes, the platform's own elsewhere (Windows: the local application data
/// folder, `%LOCALAPPDATA%`; macOS: `~/Library/Caches`), read from the environment: the
/// `dirs` crate's answer for these, without its tree of platform crates in the FMU.
pub fn platform_cache_dir() -> Option<PathBuf> {
    if cfg!(windows) {
        std::env::var_os("LOCALAPPDATA")
            .map(PathBuf::from)
            .filter(|p| p.is_absolute())
    } else if cfg!(target_os = "macos") {
        std::env::home_dir().map(|h| h.join("Library").join("Caches"))
    } else {
        xdg_cache_dir(
            std::env::var_os("XDG_CACHE_HOME").as_deref(),
            std::env::home_dir().as_deref(),
        )
    }
}

/// The bed cache's folder for this process: [`resolve`] with the environment.
pub fn cache_folder(given: Option<&str>) -> Option<PathBuf> {
    let env: Option<OsString> = std::env::var_os(ENV_VAR);
    resolve(given, env.as_deref(), platform_cache_dir())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_folder_is_the_parameter_then_the_environment_then_xdg_then_home() {
        let home = Path::new("/home/u");
        let xdg = xdg_cache_dir(Some(OsStr::new("/x/cache")), Some(home));
        let plat = xdg_cache_dir(None, Some(home));
        let env = Some(OsStr::new("/e/beds"));
        // The parameter wins over everything.
        assert_eq!(
            resolve(Some("/p/beds"), env, xdg.clone()),
            Some(PathBuf::from("/p/beds"))
        );
        // An empty parameter is "the default": the environment, then the cache folder.
        assert_eq!(
            resolve(Some(""), env, xdg.clone()),
            Some(PathBuf::from("/e/beds"))
        );
        assert_eq!(
            resolve(None, Some(OsStr::new("")), xdg.clone()),
            Some(PathBuf::from("/x/cache/touchdown/beds"))
        );
        assert_eq!(
            resolve(None, None, plat),
            Some(PathBuf::from("/home/u/.cache/touchdown/beds"))
        );
        assert_eq!(resolve(None, None, None), None);
        // XDG_CACHE_HOME counts only as an absolute path, as the XDG rule says.
        assert_eq!(
            xdg_cache_dir(Some(OsStr::new("rel/cache")), Some(home)),
            Some(PathBuf::from("/home/u/.cache"))
        );
        assert_eq!(
            xdg_cache_dir(Some(OsStr::new("")), Some(home)),
            Some(PathBuf::from("/home/u/.cache"))
        );
        assert_eq!(xdg_cache_dir(None, None), None);
    }
}
