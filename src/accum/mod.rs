//! Accumulator files: the raw per-pixel sums of a render and the settings
//! that produced them, so renders with different seeds can be merged exactly
//! (`omis render --accumulators`, `omis merge`).
//!
//! Format (little-endian), version 2:
//!   8 bytes  magic `OMISACC1`
//!   u64      header length H, then H bytes of JSON (`AccumHeader`)
//!   u64      value count V = width · height · stride, then V × f64
//!   u64      FNV-1a 64 of the header and value bytes
//! Values are the sums of `pixel_layout` (per pixel `stride` values), stored as
//! f64 so that merged files add without further rounding (the GPU sums are
//! f32; an f64 file costs 2× the size of an f32 one and keeps merges exact).
//! Version 1 also stored Σ f S (3) and Σ W (N) after M, which A and b
//! determine; such files are read and their pixels converted.

mod convert;
mod file;
mod header;
mod merge;
mod solve;

pub use file::{AccumReader, AccumWriter};
pub use header::{AccumHeader, Accumulators};
pub use merge::{merge_files, merge_files_in_bands, Merged};
pub use solve::{aov_layers, aov_layers_of, solve_pixels, SolvedPixels};

#[cfg(test)]
mod tests {
    use super::header::MAGIC;
    use super::*;
    use crate::pixel_layout::{PixelLayout, SUM_COUNT};
    use crate::settings::Estimator;
    use crate::util::hash::Fnv1a;

    fn header(stride: usize) -> AccumHeader {
        AccumHeader {
            scene_hash: "0123456789abcdef".into(),
            scene_name: "test".into(),
            width: 3,
            height: 2,
            method: "optimal".into(),
            techniques: "bsdf=1,light-power=2".into(),
            aov: false,
            stride,
            spp: 4,
            seeds: vec![7],
            path: Default::default(),
            allocated: false,
            allocations: vec!["fixed".into()],
        }
    }

    /// An accumulator file's bytes: header `json`, `values`, checksum.
    fn file_bytes(json: &str, values: &[f64]) -> Vec<u8> {
        let mut bytes = MAGIC.to_vec();
        bytes.extend_from_slice(&(json.len() as u64).to_le_bytes());
        bytes.extend_from_slice(json.as_bytes());
        bytes.extend_from_slice(&(values.len() as u64).to_le_bytes());
        for v in values {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        let mut h = Fnv1a::new();
        h.eat(&bytes[8..]);
        bytes.extend_from_slice(&h.finish().to_le_bytes());
        bytes
    }

    /// Version-5 and version-6 adaptive files (no pilot camera and cross
    /// moments, the layout's last two blocks; no cross moments, the last)
    /// read as version 7 with those blocks zero, direct light and paths;
    /// written again they are version 7.
    #[test]
    fn version_5_and_6_files_read_with_zero_moments() {
        for path in [crate::settings::PathDepth::default(), crate::settings::PathDepth { max_depth: 5, ..Default::default() }] {
            let layout = PixelLayout::new(Estimator::Optimal, 2, false, path, true);
            let stride = layout.sums_stride();
            assert_eq!(layout.cross_moments(), Some(stride - layout.cross_block_floats()), "the cross moments are last");
            assert_eq!(layout.camera_moments(), Some(stride - layout.cross_block_floats() - layout.camera_floats()), "the camera moments before");
            assert!(layout.cross_block_floats() > 0);
            for (version, extra) in [(5, layout.camera_floats() + layout.cross_block_floats()), (6, layout.cross_block_floats())] {
                let v7: Vec<f64> = (0..6 * stride).map(|i| if i % stride >= stride - extra { 0.0 } else { 0.5 + i as f64 }).collect();
                let old: Vec<f64> = v7.chunks_exact(stride).flat_map(|p| p[..stride - extra].to_vec()).collect();
                let h = AccumHeader { allocated: true, path, ..header(stride - extra) };
                let json = h.to_json().replace("\"version\":7", &format!("\"version\":{version}"));
                assert!(json.contains(&format!("\"version\":{version}")), "{json}");
                let dir = std::env::temp_dir().join(format!("omis-accum{version}-{}-{}", std::process::id(), path.max_depth));
                std::fs::create_dir_all(&dir).unwrap();
                let (p_old, p7) = (dir.join("old.omisacc"), dir.join("v7.omisacc"));
                std::fs::write(&p_old, file_bytes(&json, &old)).unwrap();
                let a = Accumulators::read(&p_old).unwrap();
                assert_eq!((a.header.stride, &a.data), (stride, &v7), "version {version}");
                a.write(&p7).unwrap();
                assert!(String::from_utf8_lossy(&std::fs::read(&p7).unwrap()).contains("\"version\":7"));
                assert_eq!(Accumulators::read(&p7).unwrap().data, v7);
                std::fs::remove_dir_all(&dir).unwrap();
            }
        }
    }

    /// An adaptive file's header records each render's allocation in seed
    /// order (merged: both lists in turn); a file without the list (before
    /// the tenth session) reads as `adaptive (unrecorded)` per seed; a list
    /// of another length than the seeds is an error.
    #[test]
    fn headers_record_how_each_render_allocated() {
        let a = AccumHeader { allocated: true, allocations: vec!["adaptive tile=8 pilot_spp=8 costs=rays".into()], ..header(10) };
        let (back, _) = AccumHeader::from_json(&a.to_json()).unwrap();
        assert_eq!(back.allocations, a.allocations);
        let mut m = back.clone();
        m.merged_with(&AccumHeader { seeds: vec![8], ..header(10) });
        assert_eq!(m.allocations, ["adaptive tile=8 pilot_spp=8 costs=rays", "fixed"]);
        assert_eq!(AccumHeader::from_json(&m.to_json()).unwrap().0.allocations, m.allocations);
        let json = a.to_json();
        let old = json.replace(",\"allocations\":[\"adaptive tile=8 pilot_spp=8 costs=rays\"]", "");
        assert!(!old.contains("allocations"), "{old}");
        assert_eq!(AccumHeader::from_json(&old).unwrap().0.allocations, ["adaptive (unrecorded)"]);
        assert_eq!(AccumHeader::from_json(&header(10).to_json()).unwrap().0.allocations, ["fixed"]);
        let two = json.replace("[\"adaptive tile=8 pilot_spp=8 costs=rays\"]", "[\"fixed\",\"fixed\"]");
        assert!(AccumHeader::from_json(&two).unwrap_err().to_string().contains("one allocation per seed"));
    }

    /// A version-1 file (Σ f S and Σ W stored after M) reads as the version-2
    /// sums of the same pixels; written again it is version 2.
    #[test]
    fn version_1_files_read_as_version_2() {
        let n = 2;
        let stride = PixelLayout::direct(Estimator::Optimal, n).sums_stride();
        let v2: Vec<f64> = (0..6 * stride).map(|i| 0.5 + i as f64).collect();
        let mut v1 = Vec::new();
        for px in v2.chunks_exact(stride) {
            v1.extend_from_slice(&px[..SUM_COUNT + 1]);
            v1.extend((0..3 + n).map(|k| -1.0 - k as f64));
            v1.extend_from_slice(&px[SUM_COUNT + 1..]);
        }
        let json = header(stride + 3 + n).to_json().replace("\"version\":2", "\"version\":1");
        assert!(json.contains("\"version\":1"), "{json}");
        let bytes = file_bytes(&json, &v1);
        let dir = std::env::temp_dir().join(format!("omis-accum-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (p1, p2) = (dir.join("v1.omisacc"), dir.join("v2.omisacc"));
        std::fs::write(&p1, &bytes).unwrap();
        let a = Accumulators::read(&p1).unwrap();
        assert_eq!(a.header.stride, stride);
        assert_eq!(a.data, v2);
        a.write(&p2).unwrap();
        let b = Accumulators::read(&p2).unwrap();
        assert_eq!((b.header, b.data), (a.header, a.data));
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 2, "no temporary file left");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Rectangles written out of file order give the file one whole write
    /// gives (the checksum then comes from reading the file back).
    #[test]
    fn rectangles_in_any_order_write_the_same_file() {
        let stride = PixelLayout::direct(Estimator::Optimal, 2).sums_stride();
        let h = header(stride);
        let data: Vec<f64> = (0..6 * stride).map(|i| i as f64 * 0.25).collect();
        let dir = std::env::temp_dir().join(format!("omis-rect-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (whole, parts) = (dir.join("whole.omisacc"), dir.join("parts.omisacc"));
        Accumulators { header: h.clone(), data: data.clone() }.write(&whole).unwrap();
        let mut w = AccumWriter::create(&parts, &h).unwrap();
        let px = |x: usize, y: usize| &data[(y * 3 + x) * stride..(y * 3 + x + 1) * stride];
        // The right column (2 rows), then the left 2x2 block.
        w.write_rect(2, 0, 1, &[px(2, 0), px(2, 1)].concat()).unwrap();
        w.write_rect(0, 0, 2, &[px(0, 0), px(1, 0), px(0, 1), px(1, 1)].concat()).unwrap();
        assert!(!parts.exists(), "named only when finished");
        assert!(w.write_rect(2, 0, 2, px(0, 0)).is_err(), "outside the image");
        w.finish().unwrap();
        assert_eq!(std::fs::read(&whole).unwrap(), std::fs::read(&parts).unwrap());
        // Dropped unfinished: no file, no temporary one, an older one kept.
        let gone = dir.join("gone.omisacc");
        drop(AccumWriter::create(&gone, &h).unwrap());
        assert!(!gone.exists());
        std::fs::write(&gone, b"older").unwrap();
        drop(AccumWriter::create(&gone, &h).unwrap());
        assert_eq!(std::fs::read(&gone).unwrap(), b"older");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 3, "no temporary file left");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
