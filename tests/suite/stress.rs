//! The stress suite (issue 6): every stress scene × method renders without a
//! NaN/Inf in the raw GPU buffers and matches the CPU reference's mean.

use crate::common;

use common::gpu;

#[test]
fn stress_scenes_have_no_nan_and_match_the_reference() {
    let rows = omis::stress::rows(&gpu().ctx, 24, 16, 256).unwrap();
    omis::cmd::stress::print(&rows).unwrap();
    assert_eq!(rows.len(), 7 * 6);
    for r in &rows {
        assert_eq!(r.nan, 0, "{} {}: NaN/Inf in the raw buffers", r.scene, r.method);
        // 1 spp is heavy-tailed (fireflies: relMSE ≈ 3 with balance); an α fitted
        // to one camera sample's records reached 20–74 before the M ≥ 4N rule.
        let bound = if r.spp == 1 { 10.0 } else { 1.0 };
        assert!(r.rel_mse.is_finite() && r.rel_mse < bound, "{} {}: relMSE {}", r.scene, r.method, r.rel_mse);
        if r.spp > 1 {
            // The background scene's mean is dominated by a few partly covered light pixels.
            let tol = if r.scene == "background" { 0.3 } else { 0.15 };
            assert!((r.mean_ratio - 1.0).abs() < tol, "{} {}: mean/reference {}", r.scene, r.method, r.mean_ratio);
        }
    }
    // Duplicated techniques make A singular: the solve notices (pseudo-inverse).
    let dup = rows.iter().find(|r| r.scene == "tiny-light" && r.method.contains("twice")).unwrap();
    assert!(dup.fallback > 0.3, "singular A detected in {:.0}% of pixels", dup.fallback * 100.0);
    let opt = rows.iter().find(|r| r.scene == "tiny-light" && r.method == "optimal").unwrap();
    assert!(opt.fallback < 0.05);
}

#[test]
fn shipped_stress_scenes_equal_their_generator() {
    for (name, text) in omis::generate::stress::stress_scenes() {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("assets/stress/{name}.gltf"));
        assert_eq!(std::fs::read_to_string(&p).unwrap(), text, "run `omis gen-assets assets` ({name})");
    }
}
