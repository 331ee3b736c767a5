//! Reading and writing fcm's files. [`crate::read_source`] reads a model or scenario file
//! with a size limit.
//!
//! Every file fcm writes replaces its previous version atomically: the new contents go to a
//! temporary file in the same directory, which is then renamed over the old one. A run that
//! is interrupted (Ctrl-C, a kill, a full disk) leaves each output either as it was or
//! complete, never cut short.
//!
//! The temporary file is hidden and named after the target and the process
//! (`.summary.md.1234.tmp.md`, keeping the extension, which some encoders read). An
//! interrupted run can leave one behind, never in place of a real output; the next run into
//! that folder removes it ([`remove_stale_temps`]).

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

/// A file written over time (e.g. a long simulation's CSV, row by row) that replaces `path`
/// only when [`Staged::commit`] is called: until then its contents are in [`temp_path`]'s
/// file, which is removed if the `Staged` is dropped uncommitted (an error, a failed run);
/// after an interrupted process, the next run removes it ([`remove_stale_temps`]).
#[derive(Debug)]
pub struct Staged {
    path: PathBuf,
    tmp: PathBuf,
    file: Option<io::BufWriter<std::fs::File>>,
}

impl Staged {
    /// Creates the temporary file of `path`; an error if it exists (another `Staged` of
    /// this process for the same `path`).
    pub fn create(path: &Path) -> io::Result<Staged> {
        let tmp = temp_path(path);
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        Ok(Staged {
            path: path.to_path_buf(),
            tmp,
            file: Some(io::BufWriter::with_capacity(1 << 16, file)),
        })
    }

    /// The file that it will replace.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Where the contents go until then, buffered.
    pub fn writer(&mut self) -> &mut impl io::Write {
        self.file
            .as_mut()
            .expect("a Staged file is open until committed")
    }

    /// Flushes the contents to the disk and renames them into place.
    pub fn commit(mut self) -> io::Result<()> {
        let file = self
            .file
            .take()
            .expect("a Staged file is open until committed");
        let result = file
            .into_inner()
            .map_err(io::IntoInnerError::into_error)
            .and_then(|f| f.sync_all())
            .and_then(|()| std::fs::rename(&self.tmp, &self.path));
        if result.is_err() {
            let _ = std::fs::remove_file(&self.tmp);
        }
        result
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if let Some(file) = self.file.take() {
            drop(file.into_parts()); // closed without writing out the buffer
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Writes `contents` to `path` atomically.
pub fn write(path: &Path, contents: impl AsRef<[u8]>) -> io::Result<()> {
    replace_with(path, |tmp| std::fs::write(tmp, contents.as_ref()))
}

/// Writes `contents` to `path` atomically unless it already holds exactly that (so that a
/// build script does not make cargo rebuild needlessly), creating the folder if needed.
/// Returns whether the file changed.
pub fn write_if_changed(path: &Path, contents: impl AsRef<[u8]>) -> io::Result<bool> {
    let contents = contents.as_ref();
    if std::fs::read(path).is_ok_and(|old| old == contents) {
        return Ok(false);
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    write(path, contents)?;
    Ok(true)
}

/// Removes the temporary files that interrupted runs left in `dir`: those named like
/// [`temp_path`]'s whose process no longer runs (checked in `/proc`; where there is no
/// `/proc`, nothing is removed). Returns how many were removed.
pub fn remove_stale_temps(dir: &Path) -> usize {
    if !Path::new("/proc/self").exists() {
        return 0;
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(pid) = temp_owner(&name) else {
            continue;
        };
        let alive = pid == std::process::id() || Path::new(&format!("/proc/{pid}")).exists();
        if !alive && std::fs::remove_file(e.path()).is_ok() {
            removed += 1;
        }
    }
    removed
}

/// The process id in a name made by [`temp_path`] (`.{name}.{pid}.tmp{.ext}`).
fn temp_owner(file_name: &str) -> Option<u32> {
    let rest = file_name.strip_prefix('.')?;
    let at = rest.rfind(".tmp")?;
    let (head, tail) = rest.split_at(at);
    if !(tail == ".tmp" || tail.starts_with(".tmp.")) {
        return None;
    }
    let dot = head.rfind('.')?;
    head[dot + 1..].parse().ok()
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
        // a leftover of a process that is gone is removed; ours and real outputs are not
        let name = temp_path(&path)
            .file_name()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        assert_eq!(temp_owner(&name), Some(std::process::id()));
        let gone = dir.join(".a.csv.4000000000.tmp.csv");
        std::fs::write(&gone, "half").unwrap();
        std::fs::write(temp_path(&path), "ours").unwrap();
        assert_eq!(remove_stale_temps(&dir), 1);
        assert!(!gone.exists() && temp_path(&path).exists() && path.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_staged_file_replaces_only_when_committed() {
        use std::io::Write as _;
        let dir = std::env::temp_dir().join(format!("fcm-staged-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("run.csv");
        write(&path, "old").unwrap();
        let mut dropped = Staged::create(&path).unwrap();
        dropped.writer().write_all(b"half a run").unwrap();
        assert!(temp_path(&path).exists());
        drop(dropped);
        assert!(!temp_path(&path).exists());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
        let mut staged = Staged::create(&path).unwrap();
        let twice = Staged::create(&path).unwrap_err();
        assert_eq!(twice.kind(), io::ErrorKind::AlreadyExists);
        for k in 0..100_000 {
            writeln!(staged.writer(), "{k}").unwrap();
        }
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
        assert_eq!(staged.path(), path);
        staged.commit().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().count(), 100_000);
        assert!(text.ends_with("99999\n") && !temp_path(&path).exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
