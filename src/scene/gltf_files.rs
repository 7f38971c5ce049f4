//! A glTF file and the files it names, read without trusting them: the
//! scene and every external buffer or image must be a regular file (a
//! FIFO, device or directory is refused, never read: `/dev/zero` as a
//! buffer would be read forever), a buffer is read to its `byteLength` and
//! no further, and one shorter than that is an error naming both sizes.
//! Returns the paths read, so that a command can refuse to write over them.

use anyhow::{anyhow, bail, Result};
use std::io::Read;
use std::path::{Path, PathBuf};

/// The document, its buffers and images, and the files they came from
/// (the scene first).
pub struct Imported {
    pub document: gltf::Document,
    pub buffers: Vec<gltf::buffer::Data>,
    pub images: Vec<gltf::image::Data>,
    pub files: Vec<PathBuf>,
}

/// `path`, checked to be a regular file: its length.
fn regular_file(path: &Path, what: &str) -> Result<u64> {
    let m = std::fs::metadata(path).map_err(|e| anyhow!("{what} {}: {e}", path.display()))?;
    if !m.is_file() {
        bail!("{what} {} is not a regular file", path.display());
    }
    Ok(m.len())
}

/// Percent-decoding of a relative URI (`%20` → space); invalid escapes stay.
fn percent_decode(uri: &str) -> String {
    let b = uri.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |c: u8| (c as char).to_digit(16);
        if b[i] == b'%' && i + 2 < b.len() {
            if let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// The file a URI names relative to `base`, or None for a data URI (an
/// unknown scheme is an error).
fn uri_file(base: &Path, uri: &str) -> Result<Option<PathBuf>> {
    if uri.starts_with("data:") {
        return Ok(None);
    }
    if let Some(rest) = uri.strip_prefix("file://").or_else(|| uri.strip_prefix("file:")) {
        return Ok(Some(PathBuf::from(percent_decode(rest))));
    }
    if uri.contains(':') {
        bail!("unsupported URI scheme in '{}'", uri.chars().take(64).collect::<String>());
    }
    Ok(Some(base.join(percent_decode(uri))))
}

/// Read `path` as glTF or GLB with its buffers and images.
pub fn import(path: &Path) -> Result<Imported> {
    let len = regular_file(path, "scene")?;
    let mut bytes = Vec::new();
    std::fs::File::open(path).and_then(|f| f.take(len).read_to_end(&mut bytes)).map_err(|e| anyhow!("cannot read {}: {e}", path.display()))?;
    let gltf::Gltf { document, mut blob } = gltf::Gltf::from_slice(&bytes).map_err(|e| anyhow!("{}", e.to_string().replace('\n', " ")))?;
    drop(bytes);
    let base = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let mut files = vec![path.to_path_buf()];
    let mut buffers = Vec::new();
    for buffer in document.buffers() {
        let (i, want) = (buffer.index(), buffer.length());
        let data = match buffer.source() {
            gltf::buffer::Source::Uri(uri) => match uri_file(base, uri).map_err(|e| anyhow!("buffer {i}: {e}"))? {
                Some(file) => {
                    let have = regular_file(&file, &format!("buffer {i}'s file"))?;
                    if have < want as u64 {
                        bail!("buffer {i}'s file {} has {have} bytes, fewer than its byteLength {want}", file.display());
                    }
                    let mut data = Vec::with_capacity(want);
                    std::fs::File::open(&file)
                        .and_then(|f| f.take(want as u64).read_to_end(&mut data))
                        .map_err(|e| anyhow!("cannot read buffer {i}'s file {}: {e}", file.display()))?;
                    files.push(file);
                    gltf::buffer::Data(data)
                }
                None => gltf::buffer::Data::from_source_and_blob(buffer.source(), Some(base), &mut blob).map_err(|e| anyhow!("buffer {i}: {e}"))?,
            },
            gltf::buffer::Source::Bin => {
                gltf::buffer::Data::from_source_and_blob(buffer.source(), Some(base), &mut blob).map_err(|e| anyhow!("buffer {i}: {e}"))?
            }
        };
        if data.len() < want {
            bail!("buffer {i} has {} bytes, fewer than its byteLength {want}", data.len());
        }
        buffers.push(data);
    }
    let mut images = Vec::new();
    for image in document.images() {
        let i = image.index();
        if let gltf::image::Source::Uri { uri, .. } = image.source() {
            if let Some(file) = uri_file(base, uri).map_err(|e| anyhow!("image {i}: {e}"))? {
                regular_file(&file, &format!("image {i}'s file"))?;
                files.push(file);
            }
        }
        images.push(gltf::image::Data::from_source(image.source(), Some(base), &buffers).map_err(|e| anyhow!("image {i}: {e}"))?);
    }
    Ok(Imported { document, buffers, images, files })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_decoding() {
        assert_eq!(percent_decode("a%20b%2Fc"), "a b/c");
        assert_eq!(percent_decode("100%"), "100%");
        assert_eq!(percent_decode("%zz%4"), "%zz%4");
    }

    /// A buffer naming a device or a FIFO is refused without reading it; a
    /// file longer than byteLength is read to byteLength.
    #[cfg(unix)]
    #[test]
    fn refuses_devices_and_reads_to_byte_length() {
        let d = std::env::temp_dir().join(format!("omis-gltf-files-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let doc = |uri: &str, len: usize| format!(r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"uri":"{uri}","byteLength":{len}}}]}}"#);
        let p = d.join("s.gltf");
        std::fs::write(&p, doc("/dev/zero", 16)).unwrap();
        let e = import(&p).err().unwrap().to_string();
        assert!(e.contains("/dev/zero is not a regular file"), "{e}");
        std::fs::write(&p, doc("file:///dev/zero", 16)).unwrap();
        let e = import(&p).err().unwrap().to_string();
        assert!(e.contains("/dev/zero is not a regular file"), "{e}");
        std::fs::write(d.join("b.bin"), [7u8; 64]).unwrap();
        std::fs::write(&p, doc("b.bin", 16)).unwrap();
        let got = import(&p).unwrap();
        assert_eq!(got.buffers[0].0.len(), 16);
        assert_eq!(got.files, [p.clone(), d.join("b.bin")]);
        std::fs::write(&p, doc("b.bin", 100)).unwrap();
        let e = import(&p).err().unwrap().to_string();
        assert!(e.contains("has 64 bytes, fewer than its byteLength 100"), "{e}");
        std::fs::remove_dir_all(&d).ok();
    }
}
