//! Every file fcm writes replaces its previous version atomically: the new contents go to a
//! temporary file in the same directory, which is then renamed over the old one. A run that
//! is interrupted (Ctrl-C, a kill, a full disk) leaves each output either as it was or
//! complete, never cut short.
//!
//! The temporary file is hidden and named after the target and the process
//! (`.summary.md.1234.tmp.md`, keeping the extension, which some encoders read); an
//! interrupted run can leave one behind, never in place of a real output.

use std::io;
use std::path::{Path, PathBuf};

/// The temporary path next to `path` that [`replace_with`] writes first.
pub fn temp_path(path: &Path) -> PathBuf {
    let dir = path.parent().unwrap_or(Path::new(""));
    let name = path
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    let ext = path
        .extension()
        .map_or_else(String::new, |e| format!(".{}", e.to_string_lossy()));
    dir.join(format!(".{name}.{}.tmp{ext}", std::process::id()))
}

/// Lets `write` create the temporary file of `path`, then renames it into place. On any
/// error the temporary file is removed and `path` is left as it was.
pub fn replace_with(path: &Path, write: impl FnOnce(&Path) -> io::Result<()>) -> io::Result<()> {
    let tmp = temp_path(path);
    // flushed to the disk before the rename, so that a crash cannot leave the new name
    // on an empty file
    let result = write(&tmp)
        .and_then(|()| std::fs::File::open(&tmp)?.sync_all())
        .and_then(|()| std::fs::rename(&tmp, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Writes `contents` to `path` atomically.
pub fn write(path: &Path, contents: impl AsRef<[u8]>) -> io::Result<()> {
    replace_with(path, |tmp| std::fs::write(tmp, contents.as_ref()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_or_keeps() {
        let dir = std::env::temp_dir().join(format!("fcm-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.csv");
        write(&path, "old").unwrap();
        let failed = replace_with(&path, |tmp| {
            std::fs::write(tmp, "half")?;
            Err(io::Error::other("interrupted"))
        });
        assert!(failed.is_err());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
        assert!(!temp_path(&path).exists());
        write(&path, "new").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new");
        assert_eq!(temp_path(&path).extension().unwrap(), "csv");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
