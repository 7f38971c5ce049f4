//! The WGSL constants that mirror Rust ones, generated from the Rust side so
//! the two cannot drift: every composed shader starts with one of these
//! preludes, and no file in shaders/ declares these names itself (tested).

use super::compact_bvh::WIDTH;
use super::scene_arrays::NONE;
use crate::bvh::MAX_DEPTH;
use crate::mis::bsdf::ALPHA_MIN;
use crate::mis::light::{MAX_SPHERICAL, MIN_SPHERICAL};
use crate::mis::optimal::{EIGEN_REL_TOL, JACOBI_SWEEPS, MIN_SAMPLES_PER_TECHNIQUE};
use crate::mis::{Selection, Technique, Weighting, LIGHT_TAGS, MAX_TECHNIQUES, SELECTIONS, SOLID_ANGLE_TAGS};
use crate::settings::Estimator;
use std::fmt::Write;

/// A kernel's override constant left at this value reads its choice from the
/// parameters (WGSL `ANY`: estimator, weighting, technique tags).
pub const ANY: u32 = 99;

/// The traversal stack of shaders/bvh.wgsl: up to `WIDTH − 1` entries per
/// level of the compact tree, which is no deeper than the binary one
/// (`gpu::compact_bvh::depth`).
pub const STACK_SIZE: usize = (WIDTH - 1) * MAX_DEPTH + 2;

/// A float as a WGSL abstract-float literal that rounds like the Rust value
/// (the f64 value's shortest round-trip decimal; `as f32` and WGSL's
/// conversion of the literal to f32 round the same way).
fn float(x: f64) -> String {
    let s = format!("{x:?}");
    if s.contains(['.', 'e']) {
        s
    } else {
        format!("{s}.0")
    }
}

/// The name/value pairs of `sample_prelude`, for tests.
pub fn sample_constants() -> Vec<(&'static str, String, &'static str)> {
    let u = |v: u32| format!("{v}u");
    vec![
        ("MAX_TECHNIQUES", u(MAX_TECHNIQUES as u32), "u32"),
        ("NONE", format!("{NONE:#x}u"), "u32"),
        ("ANY", u(ANY), "u32"),
        ("TECH_BSDF", u(Technique::Bsdf.tag()), "u32"),
        ("TECH_ENV", u(Technique::Env.tag()), "u32"),
        ("LIGHT_TAGS", u(LIGHT_TAGS), "u32"),
        ("SELECTIONS", u(SELECTIONS), "u32"),
        ("SOLID_ANGLE_TAGS", u(SOLID_ANGLE_TAGS), "u32"),
        ("SEL_POWER", u(Selection::Power as u32), "u32"),
        ("SEL_UNIFORM", u(Selection::Uniform as u32), "u32"),
        ("SEL_TRAINED", u(Selection::Trained as u32), "u32"),
        ("SEL_NOMAX", u(Selection::NoMax as u32), "u32"),
        ("WEIGHT_BALANCE", u(Weighting::Balance as u32), "u32"),
        ("WEIGHT_POWER", u(Weighting::Power as u32), "u32"),
        ("EST_HEURISTIC", u(Estimator::Heuristic as u32), "u32"),
        ("EST_OPTIMAL", u(Estimator::Optimal as u32), "u32"),
        ("EST_PROGRESSIVE", u(Estimator::Progressive as u32), "u32"),
        ("MIN_SPHERICAL", float(MIN_SPHERICAL), "f32"),
        ("MAX_SPHERICAL", float(MAX_SPHERICAL), "f32"),
        ("STACK_SIZE", u(STACK_SIZE as u32), "u32"),
        ("ALPHA_MIN", float(ALPHA_MIN), "f32"),
    ]
}

/// The sums layout's fixed offsets (`gpu::layout`), shared by both passes.
fn layout_constants() -> Vec<(&'static str, String, &'static str)> {
    use super::layout::{SOLVED_COND, SUM_A, SUM_COUNT};
    [("SUM_COUNT", SUM_COUNT), ("SUM_A", SUM_A), ("SOLVED_COND", SOLVED_COND)].into_iter().map(|(n, v)| (n, format!("{v}u"), "u32")).collect()
}

/// The solve's constants in its float type `real` (f32, or f64 with SHADER_F64).
pub fn solve_constants(f64: bool) -> Vec<(&'static str, String, &'static str)> {
    // A Jacobi rotation is skipped below the unit roundoff of the float type.
    let jacobi_tol = if f64 { f64::EPSILON } else { f32::EPSILON as f64 };
    vec![
        ("EIGEN_REL_TOL", float(EIGEN_REL_TOL), "real"),
        ("MIN_SAMPLES_PER_TECHNIQUE", float(MIN_SAMPLES_PER_TECHNIQUE), "real"),
        ("JACOBI_SWEEPS", format!("{JACOBI_SWEEPS}u"), "u32"),
        ("JACOBI_TOL", float(jacobi_tol), "real"),
    ]
}

fn declare(out: &mut String, consts: &[(&'static str, String, &'static str)]) {
    for (name, value, ty) in consts {
        let _ = writeln!(out, "const {name}: {ty} = {value};");
    }
}

/// The prelude of the sample pass.
pub fn sample_prelude() -> String {
    let mut s = String::from("// Generated from the Rust constants (src/gpu/wgsl_prelude.rs).\n");
    declare(&mut s, &sample_constants());
    declare(&mut s, &layout_constants());
    s
}

/// The prelude of the solve pass: its float type and constants.
pub fn solve_prelude(f64: bool) -> String {
    let mut s = String::from("// Generated from the Rust constants (src/gpu/wgsl_prelude.rs).\n");
    let _ = writeln!(s, "alias real = {};", if f64 { "f64" } else { "f32" });
    declare(&mut s, &layout_constants());
    declare(&mut s, &solve_constants(f64));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// No shader file declares a constant the prelude generates (a copy
    /// there could drift from the Rust value).
    #[test]
    fn shader_files_do_not_redeclare_the_generated_constants() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
        let mut names: Vec<&str> = sample_constants().iter().chain(&layout_constants()).chain(&solve_constants(false)).map(|c| c.0).collect();
        names.push("real");
        let mut seen = 0;
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            let src = std::fs::read_to_string(&p).unwrap();
            seen += 1;
            for line in src.lines().map(str::trim_start) {
                for n in &names {
                    for decl in ["const ", "alias ", "override "] {
                        let d = format!("{decl}{n}");
                        assert!(!(line.starts_with(&d) && line[d.len()..].starts_with([':', ' ', '='])), "{} declares {n}: {line}", p.display());
                    }
                }
            }
        }
        assert!(seen > 10);
    }

    #[test]
    fn literals_round_like_the_rust_values() {
        for x in [3e-4, 6.22, 1e-4, 1e-5, 4.0, f32::EPSILON as f64, f64::EPSILON] {
            let l = float(x);
            assert_eq!(l.parse::<f64>().unwrap(), x, "{l}");
            assert!(l.contains(['.', 'e']), "{l} is not a float literal");
        }
        assert!(sample_prelude().contains("const STACK_SIZE: u32 = 146u;"));
        assert!(solve_prelude(true).contains("alias real = f64;") && solve_prelude(true).contains("const JACOBI_TOL: real = 2.220446049250313e-16;"));
        // f32::EPSILON exactly (2^-23).
        assert!(solve_prelude(false).contains("const JACOBI_TOL: real = 1.1920928955078125e-7;"), "{}", solve_prelude(false));
    }
}
