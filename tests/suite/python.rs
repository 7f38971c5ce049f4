//! The Python package (python/): its pytest suite (python/tests) run from
//! `cargo test` with the CLI this build made. `OMIS_PYTHON` names a Python
//! with the package installed (`.ci/run` makes one: a venv with maturin,
//! numpy and pytest, then `pip install ./python`); skipped without it, a
//! failure with CI=true.

use std::path::Path;
use std::process::Command;

#[test]
fn the_python_package_passes_its_tests() {
    let ci = std::env::var("CI").as_deref() == Ok("true");
    let Some(python) = std::env::var_os("OMIS_PYTHON") else {
        assert!(!ci, "the Python tests need OMIS_PYTHON: a Python with `pip install ./python` done (.ci/run makes one)");
        eprintln!("OMIS_PYTHON unset: the Python package's tests are skipped");
        return;
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // The package installed must be this checkout's: its version and its
    // technique list are the library's.
    let probe = Command::new(&python).args(["-c", "import omis; print(omis.__version__, ','.join(omis.TECHNIQUES))"]).output().expect("OMIS_PYTHON runs");
    assert!(probe.status.success(), "import omis failed: {}", String::from_utf8_lossy(&probe.stderr));
    let names: Vec<String> = omis::mis::Technique::ALL.iter().map(|t| t.to_string()).collect();
    assert_eq!(
        String::from_utf8_lossy(&probe.stdout).trim(),
        format!("{} {}", env!("CARGO_PKG_VERSION"), names.join(",")),
        "the installed omis is another build"
    );
    let out = Command::new(&python)
        .args(["-m", "pytest", "-q", "-rA", "-p", "no:cacheprovider", "python/tests"])
        .current_dir(root)
        .env("OMIS_BIN", env!("CARGO_BIN_EXE_omis"))
        .output()
        .expect("pytest runs");
    let log = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    eprintln!("{log}");
    assert!(out.status.success(), "pytest failed:\n{log}");
    assert!(!log.contains(" skipped"), "no Python test may be skipped:\n{log}");
}

/// `pip install ./python` (maturin builds omis-python) and `cargo test`
/// (omis with its dev-dependencies) must give every crate they share the
/// same features, or target/ holds two builds of wgpu, egui and every crate
/// with a derive (Cargo.toml's root dependencies pin what the Python crates
/// turn on: num-traits/i128, syn's extra-traits and visit-mut, naga's msl-out).
#[test]
fn the_test_build_and_the_python_build_share_their_crates() {
    let tree = |package: &str, edges: &str| -> std::collections::BTreeMap<String, String> {
        let out = Command::new(env!("CARGO"))
            .args(["tree", "--offline", "--locked", "-p", package, "-e", edges, "--prefix", "none", "-f", "{p}|{f}"])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .expect("cargo tree runs");
        assert!(out.status.success(), "cargo tree -p {package}: {}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter_map(|l| l.trim_end_matches(" (*)").split_once('|'))
            .filter(|(p, _)| !p.starts_with("omis"))
            .map(|(p, f)| (p.split(" (").next().unwrap_or(p).trim().to_string(), f.trim().to_string()))
            .collect()
    };
    let (tests, python) = (tree("omis", "normal,build,dev"), tree("omis-python", "normal,build"));
    assert!(tests.len() > 100 && python.len() > 100, "{} and {} crates", tests.len(), python.len());
    let differ: Vec<String> = python.iter().filter_map(|(p, f)| tests.get(p).filter(|g| *g != f).map(|g| format!("{p}: tests [{g}], python [{f}]"))).collect();
    assert!(differ.is_empty(), "crates built twice (features differ):\n{}", differ.join("\n"));
}
