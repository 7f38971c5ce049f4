//! The files a command reads and writes, checked before any work: each
//! output's extension, its directory, that it is not a directory or
//! device, that no two outputs share a file and that no output is one of
//! the inputs (compared as files: a symlink, a hard link or `./x` is the
//! same file as what it names). A run that fails here has touched nothing.

use anyhow::{bail, Result};
use std::path::{Path, PathBuf};

/// What a command reads and writes, by the flag (or role) that names each.
#[derive(Default)]
pub struct IoPlan {
    inputs: Vec<(String, PathBuf)>,
    outputs: Vec<(String, PathBuf, &'static [&'static str])>,
}

/// A file's identity: (device, inode) where it exists, else its resolved
/// directory and name.
#[derive(PartialEq, Debug)]
enum Identity {
    #[cfg(unix)]
    Inode(u64, u64),
    Path(PathBuf),
}

fn identity(p: &Path) -> Option<Identity> {
    #[cfg(unix)]
    if let Ok(m) = std::fs::metadata(p) {
        use std::os::unix::fs::MetadataExt;
        return Some(Identity::Inode(m.dev(), m.ino()));
    }
    if let Ok(c) = std::fs::canonicalize(p) {
        return Some(Identity::Path(c));
    }
    let dir = p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    Some(Identity::Path(std::fs::canonicalize(dir).ok()?.join(p.file_name()?)))
}

impl IoPlan {
    pub fn new() -> IoPlan {
        IoPlan::default()
    }

    /// A file the command reads (`what` names it in messages: "the scene").
    pub fn input(mut self, what: &str, path: &Path) -> IoPlan {
        self.inputs.push((what.to_string(), path.to_path_buf()));
        self
    }

    /// Every file in `paths` is read.
    pub fn inputs<'a>(mut self, what: &str, paths: impl IntoIterator<Item = &'a PathBuf>) -> IoPlan {
        for p in paths {
            self = self.input(what, p);
        }
        self
    }

    /// A file the command writes, named by `flag`; `extensions` (lower
    /// case, without the dot) are the ones it may have, empty for any.
    pub fn output(mut self, flag: &str, path: &Path, extensions: &'static [&'static str]) -> IoPlan {
        self.outputs.push((flag.to_string(), path.to_path_buf(), extensions));
        self
    }

    /// Refuse what would fail or destroy something (see the module's
    /// documentation), in one line naming the flag and the file.
    pub fn check(&self) -> Result<()> {
        for (what, p) in &self.inputs {
            if std::fs::metadata(p).is_ok_and(|m| !m.is_file() && !m.is_dir()) {
                bail!("{what} {} is not a regular file", p.display());
            }
        }
        for (flag, p, exts) in &self.outputs {
            super::atomic_file::write_target(p).map_err(|e| anyhow::anyhow!("{flag} {}: {}", p.display(), strip_cannot_write(&e.to_string())))?;
            let ext = p.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase());
            if !exts.is_empty() && !ext.as_deref().is_some_and(|e| exts.contains(&e)) {
                let want: Vec<String> = exts.iter().map(|e| format!(".{e}")).collect();
                bail!("{flag} {}: expected a {} file", p.display(), want.join(" or "));
            }
            if p.file_name().is_none() {
                bail!("{flag} {}: not a file name", p.display());
            }
            if let Some(dir) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
                if !dir.is_dir() {
                    bail!("{flag} {}: output directory {} does not exist", p.display(), dir.display());
                }
            }
        }
        let ids: Vec<Option<Identity>> = self.outputs.iter().map(|(_, p, _)| identity(p)).collect();
        for (i, (flag, p, _)) in self.outputs.iter().enumerate() {
            let Some(id) = &ids[i] else { continue };
            for (j, (other, _, _)) in self.outputs.iter().enumerate().take(i) {
                if ids[j].as_ref() == Some(id) {
                    bail!("{other} and {flag} are the same file ({}): one would overwrite the other", p.display());
                }
            }
            for (what, q) in &self.inputs {
                if identity(q).as_ref() == Some(id) {
                    bail!("{flag} {} is {what} ({}): refusing to overwrite an input", p.display(), q.display());
                }
            }
        }
        Ok(())
    }
}

/// An input must be a regular file: opening a FIFO blocks, reading a
/// device may never end.
pub fn readable_file(path: &Path) -> Result<()> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() => Ok(()),
        Ok(_) => bail!("cannot read {}: not a regular file", path.display()),
        Err(e) => bail!("cannot read {}: {e}", path.display()),
    }
}

fn strip_cannot_write(e: &str) -> &str {
    e.split_once(": ").map(|(_, r)| r).unwrap_or(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_clobbering_and_clashes() {
        let d = std::env::temp_dir().join(format!("omis-io-plan-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let scene = d.join("s.gltf");
        std::fs::write(&scene, b"{}").unwrap();
        let dotted = d.join(".").join("s.gltf");
        let err = |p: IoPlan| p.check().unwrap_err().to_string();
        let e = err(IoPlan::new().input("the scene", &scene).output("--accumulators", &dotted, &[]));
        assert!(e.contains("is the scene") && e.contains("refusing to overwrite"), "{e}");
        #[cfg(unix)]
        {
            let link = d.join("l.exr");
            let _ = std::fs::remove_file(&link);
            std::os::unix::fs::symlink(&scene, &link).unwrap();
            let e = err(IoPlan::new().input("the scene", &scene).output("--out", &link, &["exr"]));
            assert!(e.contains("refusing to overwrite"), "{e}");
        }
        let new = d.join("new.exr");
        let e = err(IoPlan::new().output("--out", &new, &["exr"]).output("--accumulators", &d.join("x/../new.exr"), &[]));
        assert!(e.contains("does not exist") || e.contains("same file"), "{e}");
        let e = err(IoPlan::new().output("--out", &new, &["exr"]).output("--accumulators", &d.join(".").join("new.exr"), &[]));
        assert!(e.contains("--out and --accumulators are the same file"), "{e}");
        let e = err(IoPlan::new().output("--png", &d.join("x.bmpx"), &["png"]));
        assert!(e.starts_with("--png") && e.contains("expected a .png file"), "{e}");
        let e = err(IoPlan::new().output("--out", &d.join("nowhere/x.exr"), &["exr"]));
        assert!(e.contains("output directory") && e.contains("does not exist"), "{e}");
        let e = err(IoPlan::new().output("--out", &d, &[]));
        assert!(e.contains("is a directory"), "{e}");
        IoPlan::new().input("the scene", &scene).output("--out", &new, &["exr"]).output("--png", &d.join("new.PNG"), &["png"]).check().unwrap();
        std::fs::remove_dir_all(&d).ok();
    }
}
