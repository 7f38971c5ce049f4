//! The manual works as written (issue 45): every fenced `sh` and `python`
//! block of README.md and docs/*.md runs, in order, from a fresh directory
//! that holds the repository's `assets/` and `docs/slurm/` (scripts) and
//! nothing else of it, with this build's `omis` first on PATH and the Python
//! of `OMIS_PYTHON` as `python`. CI shrinks only values: `--width`,
//! `--height` and `--size` by 8 (at least 8), `--spp`/`spp=` to at most 4,
//! `--reference-spp` to 16, `--time` to 0.2 s, `--repeats` to 1; `omis view`
//! gets `--frames 2 --screenshot` and runs under Xvfb. A block right after
//! `<!-- manual test: not run (why) -->` is left out (what CI itself runs,
//! what needs a Slurm cluster). A broken example fails the build.

use crate::common::{tmp, xdg_runtime_dir};
use std::path::{Path, PathBuf};
use std::process::Command;

struct Block {
    file: String,
    line: usize,
    lang: String,
    text: String,
}

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The fenced blocks of a Markdown file worth running.
fn blocks(file: &Path) -> Vec<Block> {
    let text = std::fs::read_to_string(file).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        if let Some(lang) = lines[i].strip_prefix("```").filter(|l| !l.is_empty()) {
            let start = i;
            let mut body = Vec::new();
            i += 1;
            while i < lines.len() && !lines[i].starts_with("```") {
                body.push(lines[i]);
                i += 1;
            }
            let skipped = start > 0 && lines[start - 1].starts_with("<!-- manual test: not run");
            if matches!(lang, "sh" | "python") && !skipped {
                out.push(Block { file: file.file_name().unwrap().to_string_lossy().into(), line: start + 1, lang: lang.into(), text: body.join("\n") });
            }
        }
        i += 1;
    }
    out
}

/// `text` with every `FLAG N` (or `FLAG=N`) value replaced by `f(N)`.
fn shrink(text: &str, flag: &str, f: impl Fn(f64) -> f64) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(k) = rest.find(flag) {
        let after = &rest[k + flag.len()..];
        let sep = after.chars().next();
        let ok = matches!(sep, Some(' ') | Some('=')) && !rest[..k].ends_with(|c: char| c.is_alphanumeric() || c == '-' || c == '_');
        out.push_str(&rest[..k + flag.len()]);
        rest = after;
        if !ok {
            continue;
        }
        let num_start = 1;
        let num_len = after[num_start..].find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap_or(after.len() - num_start);
        if num_len == 0 {
            continue;
        }
        let v: f64 = after[num_start..num_start + num_len].parse().unwrap();
        let w = f(v);
        out.push_str(&after[..num_start]);
        out.push_str(&if w.fract() == 0.0 { format!("{}", w as i64) } else { format!("{w}") });
        rest = &after[num_start + num_len..];
    }
    out.push_str(rest);
    out
}

/// The block as CI runs it (see the module's documentation).
fn for_ci(b: &Block) -> String {
    let side = |v: f64| (v / 8.0).floor().max(8.0);
    let mut t = b.text.clone();
    for flag in ["--width", "--height", "--size"] {
        t = shrink(&t, flag, side);
    }
    t = shrink(&t, "--spp", |v| v.min(4.0));
    t = shrink(&t, "spp", |v| v.min(4.0));
    t = shrink(&t, "--reference-spp", |v| v.min(16.0));
    t = shrink(&t, "--time", |v| v.min(0.2));
    t = shrink(&t, "--repeats", |v| v.min(1.0));
    if b.lang == "sh" {
        t = t
            .lines()
            .map(|l| match l.trim_start().strip_prefix("omis view ") {
                Some(rest) => format!("xvfb-run -a -s '-screen 0 1280x800x24' omis view --frames 2 --screenshot view-shot.png {rest}"),
                None => l.to_string(),
            })
            .collect::<Vec<_>>()
            .join("\n");
    }
    t
}

#[test]
fn every_example_in_the_manual_runs_as_written() {
    let ci = std::env::var("CI").is_ok_and(|v| v == "true");
    let python = std::env::var_os("OMIS_PYTHON");
    assert!(!ci || python.is_some(), "the manual's Python examples need OMIS_PYTHON (.ci/run makes one)");
    let mut files = vec![repo().join("README.md")];
    let mut docs: Vec<PathBuf> =
        std::fs::read_dir(repo().join("docs")).unwrap().map(|e| e.unwrap().path()).filter(|p| p.extension().is_some_and(|e| e == "md")).collect();
    docs.sort();
    files.extend(docs);
    let bin_dir = Path::new(env!("CARGO_BIN_EXE_omis")).parent().unwrap().to_path_buf();
    // `omis` is this build's; `python` the one with the package installed.
    let py_dir = python.as_ref().and_then(|p| Path::new(p).parent().map(|d| format!("{}:", d.display()))).unwrap_or_default();
    let path = format!("{}:{py_dir}{}", bin_dir.display(), std::env::var("PATH").unwrap_or_default());
    let (mut ran, mut failures) = (0, Vec::new());
    for file in &files {
        let dir = tmp(&format!("manual-{}", file.file_stem().unwrap().to_string_lossy()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        #[cfg(unix)]
        for d in ["assets", "docs/slurm"] {
            std::fs::create_dir_all(dir.join(d).parent().unwrap()).unwrap();
            std::os::unix::fs::symlink(repo().join(d), dir.join(d)).unwrap();
        }
        for b in blocks(file) {
            let script = for_ci(&b);
            let mut cmd = match b.lang.as_str() {
                "sh" => {
                    let mut c = Command::new("bash");
                    c.args(["-e", "-o", "pipefail", "-c", &script]);
                    c
                }
                _ => match &python {
                    Some(py) => {
                        let mut c = Command::new(py);
                        c.args(["-c", &script]);
                        c
                    }
                    None => {
                        eprintln!("OMIS_PYTHON unset: {}:{} (python) not run", b.file, b.line);
                        continue;
                    }
                },
            };
            let t0 = std::time::Instant::now();
            let out = cmd.current_dir(&dir).env("PATH", &path).env("XDG_RUNTIME_DIR", xdg_runtime_dir()).output().unwrap();
            ran += 1;
            eprintln!("{}:{} ({}) {:.1} s", b.file, b.line, b.lang, t0.elapsed().as_secs_f64());
            if !out.status.success() {
                failures.push(format!(
                    "{}:{} ({}) exited {}:\n{script}\n--- stdout\n{}\n--- stderr\n{}",
                    b.file,
                    b.line,
                    b.lang,
                    out.status,
                    String::from_utf8_lossy(&out.stdout),
                    String::from_utf8_lossy(&out.stderr)
                ));
            }
        }
        std::fs::remove_dir_all(&dir).ok();
    }
    assert!(ran >= 10, "only {ran} examples found");
    assert!(failures.is_empty(), "{} of {ran} examples failed:\n{}", failures.len(), failures.join("\n\n"));
}

#[test]
fn shrinking_changes_values_only() {
    assert_eq!(shrink("omis x --width 384 --height 256 --spp 64", "--width", |v| v / 8.0), "omis x --width 48 --height 256 --spp 64");
    assert_eq!(shrink("r(spp=4096, x) --spp 2 --reference-spp 9", "spp", |v| v.min(4.0)), "r(spp=4, x) --spp 2 --reference-spp 9");
    assert_eq!(shrink("--time 10 --timeout 3", "--time", |v| v.min(0.2)), "--time 0.2 --timeout 3");
}
