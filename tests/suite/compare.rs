//! `omis compare` on tiny images, through the binary: CSV columns and
//! monotone time, MSE ∝ 1/spp, every file index.html references exists,
//! reference caching and size checks.
use crate::common;
use common::{omis, tmp};
use std::collections::HashMap;
use std::path::Path;

fn csv(path: &Path) -> (Vec<String>, Vec<HashMap<String, String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().expect("header").split(',').map(String::from).collect();
    let rows = lines
        .map(|l| {
            // No quoted fields in these tests (labels without commas).
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), header.len(), "row '{l}' of {}", path.display());
            header.iter().cloned().zip(f.iter().map(|s| s.to_string())).collect()
        })
        .collect();
    (header, rows)
}

fn num(r: &HashMap<String, String>, k: &str) -> f64 {
    r[k].parse().unwrap_or_else(|_| panic!("{k} = '{}' is not a number", r[k]))
}

/// Every src="…" and href="…" in the page.
fn referenced_files(html: &str) -> Vec<String> {
    let mut out = Vec::new();
    for key in ["src=\"", "href=\""] {
        let mut rest = html;
        while let Some(i) = rest.find(key) {
            rest = &rest[i + key.len()..];
            let end = rest.find('"').expect("closing quote");
            out.push(rest[..end].to_string());
            rest = &rest[end..];
        }
    }
    out
}

#[test]
fn compare_writes_consistent_tables_plots_and_page() {
    let dir = tmp("cmp");
    let d = dir.to_str().unwrap();
    let args = [
        "compare",
        "--width",
        "32",
        "--height",
        "32",
        "--methods",
        "optimal,optimal-progressive:4,bsdf",
        "--time",
        "0.25",
        "--spp",
        "64",
        "--reference-spp",
        "2048",
        "--repeats",
        "2",
        "--out",
        d,
    ];
    let (code, out, err) = omis(&args);
    assert_eq!(code, 0, "stdout: {out}\nstderr: {err}");
    assert!(err.contains("adding method 'power'"), "{err}");

    let (header, rows) = csv(&dir.join("errors.csv"));
    for col in ["method", "iteration", "spp", "seconds", "mse", "mse_clamped", "relmse", "repeat", "seed"] {
        assert!(header.iter().any(|h| h == col), "errors.csv lacks {col}: {header:?}");
    }
    let methods = ["power", "optimal", "optimal-progressive:4", "bsdf"];
    for m in methods {
        for rep in ["0", "1"] {
            let run: Vec<_> = rows.iter().filter(|r| r["method"] == m && r["repeat"] == rep).collect();
            assert!(run.len() >= 5, "{m} repeat {rep}: {} rows", run.len());
            for w in run.windows(2) {
                assert!(num(w[1], "seconds") > num(w[0], "seconds"), "{m}: time not increasing: {:?} -> {:?}", w[0], w[1]);
                assert!(num(w[1], "spp") > num(w[0], "spp"));
                assert_eq!(num(w[1], "iteration"), num(w[0], "iteration") + 1.0);
            }
            let last = run.last().unwrap();
            assert!(num(last, "seconds") >= 0.25 && num(last, "spp") >= 64.0, "{m} stopped early: {last:?}");
            for r in &run {
                for k in ["mse", "mse_clamped", "relmse"] {
                    let v = num(r, k);
                    assert!(v.is_finite() && v >= 0.0, "{m} {k} = {v}");
                }
            }
        }
        // MSE at 4× spp falls about 4× (mean over the two seeds; the
        // reference's own noise is 1/32 of the 64-spp error).
        let mse_at = |spp: &str| rows.iter().filter(|r| r["method"] == m && r["spp"] == spp).map(|r| num(r, "mse")).sum::<f64>();
        let ratio = mse_at("16") / mse_at("64");
        assert!(ratio > 2.0 && ratio < 8.0, "{m}: MSE(16 spp) / MSE(64 spp) = {ratio}");
    }

    let (sh, summary) = csv(&dir.join("summary.csv"));
    for col in ["method", "iterations", "spp", "seconds", "mse", "relmse", "speedup_vs_power_equal_time", "speedup_vs_power_equal_spp", "equal_spp"] {
        assert!(sh.iter().any(|h| h == col), "summary.csv lacks {col}");
    }
    assert_eq!(summary.len(), methods.len());
    for s in &summary {
        assert_eq!(s["repeats"], "2");
        assert_eq!(s["equal_spp"], "64");
        assert!(num(s, "seconds") <= 0.25 * 1.03 + 1e-9, "{s:?}");
        assert!(num(s, "speedup_vs_power_equal_time") > 0.0);
    }
    let power = summary.iter().find(|s| s["method"] == "power").unwrap();
    assert_eq!(num(power, "speedup_vs_power_equal_time"), 1.0);
    assert_eq!(num(power, "speedup_vs_power_equal_spp"), 1.0);
    // BSDF sampling alone is far noisier than power on the Cornell box.
    let bsdf = summary.iter().find(|s| s["method"] == "bsdf").unwrap();
    assert!(num(bsdf, "relmse_equal_spp") > 2.0 * num(power, "relmse_equal_spp"), "{bsdf:?} vs {power:?}");

    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    let files = referenced_files(&html);
    for f in
        ["error_vs_time.png", "error_vs_spp.png", "errors.csv", "summary.csv", "reference.png", "optimal.png", "optimal-error.png", "optimal.exr", "bsdf.png"]
    {
        assert!(files.iter().any(|x| x == f), "index.html does not reference {f}");
    }
    for f in &files {
        let p = dir.join(f);
        assert!(p.is_file() && std::fs::metadata(&p).unwrap().len() > 0, "index.html references missing {f}");
    }
    // The plots are real images of the stated size, not blank.
    let plot = image::open(dir.join("error_vs_time.png")).unwrap().to_rgb8();
    assert_eq!(plot.dimensions(), (960, 600));
    let coloured = plot.pixels().filter(|p| p.0.iter().max().unwrap() - p.0.iter().min().unwrap() > 60).count();
    assert!(coloured > 500, "error_vs_time.png has {coloured} coloured pixels");
    let ref_name = "reference-";
    let cached: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.starts_with(ref_name) && n.ends_with("-32x32-2048spp.exr"))
        .collect();
    assert_eq!(cached.len(), 1, "cached reference with its spp in the name");

    // A second run reuses the cached reference.
    let (code, out, err) = omis(&["compare", "--width", "32", "--height", "32", "--methods", "power", "--time", "0.05", "--reference-spp", "2048", "--out", d]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(std::fs::read_to_string(dir.join("index.html")).unwrap().contains("(cached;"));

    // A reference of another size is refused with one clear line.
    let (code, _, err) = omis(&[
        "compare",
        "--width",
        "16",
        "--height",
        "16",
        "--methods",
        "power",
        "--time",
        "0.05",
        "--reference",
        dir.join(&cached[0]).to_str().unwrap(),
        "--out",
        d,
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("is 32x32 but the comparison renders 16x16"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

#[test]
fn compare_rejects_bad_method_lists() {
    let d = tmp("bad");
    for (methods, needle) in [("power,power", "twice"), ("optimal:3", "only for optimal-progressive"), ("nonsense", "unknown method")] {
        let (code, _, err) = omis(&["compare", "--methods", methods, "--time", "0.1", "--out", d.to_str().unwrap()]);
        assert_ne!(code, 0, "{methods}");
        assert!(err.contains(needle), "{methods}: {err}");
    }
    let (code, _, err) = omis(&["compare", "--methods", "power", "--time=0", "--width", "8", "--height", "8", "--out", d.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("--time"), "{err}");
}
