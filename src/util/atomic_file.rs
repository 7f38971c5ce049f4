//! Files written whole or not at all. Every file omis writes goes to a
//! temporary file beside its final name (created new, never over anything),
//! is flushed and synced, and only then renamed over the final name; a write
//! that fails or is dropped unfinished removes the temporary file and leaves
//! whatever was under the final name byte for byte. A final name that is a
//! symlink is resolved (the file it points to is replaced, the link kept);
//! one that is a directory, device or FIFO is refused, never unlinked.

use anyhow::{anyhow, bail, Result};
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// A file being written under a temporary name (`create`), given its final
/// name by `commit`; dropped uncommitted, the temporary file is removed.
pub struct AtomicFile {
    file: Option<File>,
    tmp: PathBuf,
    path: PathBuf,
    shown: PathBuf,
}

/// The path a write to `path` replaces: `path`, or where its symlink
/// points; an error when that exists and is not a regular file.
pub fn write_target(path: &Path) -> Result<PathBuf> {
    let target = match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => std::fs::canonicalize(path).map_err(|e| anyhow!("cannot write {}: {e}", path.display()))?,
        _ => path.to_path_buf(),
    };
    match std::fs::metadata(&target) {
        Ok(m) if m.is_dir() => bail!("cannot write {}: it is a directory", path.display()),
        Ok(m) if !m.is_file() => bail!("cannot write {}: not a regular file (a device, FIFO or socket is never written over)", path.display()),
        _ => Ok(target),
    }
}

impl AtomicFile {
    /// Start writing `path` (see the module's documentation).
    pub fn create(path: &Path) -> Result<AtomicFile> {
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let target = write_target(path)?;
        let name = target.file_name().ok_or_else(|| anyhow!("cannot write {}: not a file name", path.display()))?;
        let dir = target.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        let err = |e: std::io::Error| anyhow!("cannot write {}: {e}", path.display());
        loop {
            let mut tmp_name = std::ffi::OsString::from(".");
            tmp_name.push(name);
            tmp_name.push(format!(".{}-{}.omis-tmp", std::process::id(), COUNTER.fetch_add(1, Ordering::Relaxed)));
            let tmp = dir.join(tmp_name);
            match OpenOptions::new().write(true).read(true).create_new(true).open(&tmp) {
                Ok(file) => {
                    // Keep an existing file's permissions.
                    if let Ok(m) = std::fs::metadata(&target) {
                        let _ = file.set_permissions(m.permissions());
                    }
                    return Ok(AtomicFile { file: Some(file), tmp, path: target, shown: path.to_path_buf() });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(err(e)),
            }
        }
    }

    /// The temporary file, to write (and seek, and read back) into.
    pub fn file(&mut self) -> &mut File {
        self.file.as_mut().expect("an AtomicFile's file lives until commit")
    }

    /// Flush and sync the data, then rename it over the final name (and
    /// sync the directory, so the rename survives a crash).
    pub fn commit(mut self) -> Result<()> {
        let err = |e: std::io::Error| anyhow!("cannot write {}: {e}", self.shown.display());
        let file = self.file.take().expect("committed once");
        file.sync_all().map_err(err)?;
        drop(file);
        // Refuse late if the final name became something else meanwhile.
        write_target(&self.path)?;
        std::fs::rename(&self.tmp, &self.path).map_err(err)?;
        if let Some(dir) = self.path.parent().filter(|d| !d.as_os_str().is_empty()) {
            if let Ok(d) = File::open(dir) {
                let _ = d.sync_all();
            }
        }
        Ok(())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Write `bytes` to `path` atomically.
pub fn write(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut f = AtomicFile::create(path)?;
    f.file().write_all(bytes).map_err(|e| anyhow!("cannot write {}: {e}", path.display()))?;
    f.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("omis-atomic-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn listing(d: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    }

    /// A committed write replaces the file; an uncommitted one leaves the
    /// old bytes and no temporary file.
    #[test]
    fn replaces_only_on_commit() {
        let d = dir("commit");
        let p = d.join("x.exr");
        std::fs::write(&p, b"old").unwrap();
        let mut f = AtomicFile::create(&p).unwrap();
        f.file().write_all(b"half").unwrap();
        drop(f);
        assert_eq!(std::fs::read(&p).unwrap(), b"old");
        assert_eq!(listing(&d), ["x.exr"]);
        write(&p, b"new").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"new");
        assert_eq!(listing(&d), ["x.exr"]);
        std::fs::remove_dir_all(&d).ok();
    }

    /// Through a symlink the target is replaced and the link kept; a
    /// directory or a device is refused and left.
    #[test]
    fn follows_links_and_refuses_non_files() {
        let d = dir("links");
        let real = d.join("real.exr");
        std::fs::write(&real, b"old").unwrap();
        #[cfg(unix)]
        {
            let link = d.join("link.exr");
            std::os::unix::fs::symlink(&real, &link).unwrap();
            write(&link, b"new").unwrap();
            assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
            assert_eq!(std::fs::read(&real).unwrap(), b"new");
            let e = write(Path::new("/dev/null"), b"x").unwrap_err().to_string();
            assert!(e.contains("not a regular file"), "{e}");
            assert!(Path::new("/dev/null").exists());
        }
        let e = write(&d, b"x").unwrap_err().to_string();
        assert!(e.contains("is a directory"), "{e}");
        std::fs::remove_dir_all(&d).ok();
    }
}
