//! A lab manifest's paths, resolved against the manifest's directory (a Windows-written
//! `logs\tumble.csv` read with slashes elsewhere). At the bottom of `lab/manifest/`, beside
//! `input.rs`; `mod.rs` calls it.

use std::path::{Path, PathBuf};

/// `file` from a manifest in `dir`, resolved against `dir`. Off Windows, a relative path
/// written with backslashes that does not exist as written is read with slashes.
pub(super) fn resolve(dir: &Path, file: &Path) -> PathBuf {
    if file.is_absolute() {
        return file.to_path_buf();
    }
    let joined = dir.join(file);
    match file.to_str() {
        Some(s) if !cfg!(windows) && s.contains('\\') && !joined.exists() => {
            dir.join(s.replace('\\', "/"))
        }
        _ => joined,
    }
}

#[cfg(test)]
mod tests {
    #[cfg(unix)]
    use crate::lab::manifest::Manifest;
    #[cfg(unix)]
    use std::path::Path;

    /// Off Windows, `logs\gyro.csv` from a Windows-written manifest finds `logs/gyro.csv`;
    /// a file really named with a backslash is still found as written.
    #[cfg(unix)]
    #[test]
    fn backslash_paths_resolve_off_windows() {
        let dir = std::env::temp_dir().join(format!("imucal-manifest-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("logs")).unwrap();
        std::fs::write(dir.join("logs/gyro.csv"), "1,2,3\n").unwrap();
        std::fs::write(dir.join("odd\\name.csv"), "1,2,3\n").unwrap();
        let m = Manifest::parse(&dir, &dir.join("lab.toml"), "").unwrap();
        let found = m.resolve(Path::new("logs\\gyro.csv"));
        let odd = m.resolve(Path::new("odd\\name.csv"));
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(found, dir.join("logs/gyro.csv"));
        assert_eq!(odd, dir.join("odd\\name.csv"));
    }
}
