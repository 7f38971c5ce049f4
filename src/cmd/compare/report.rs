//! The outputs of `omis compare`: summary (medians over repeats), CSV files,
//! plots and index.html.

use super::engine::{Comparison, Row};
use super::plot;
use super::plot::{loglog_png, Curve, ERROR_LOG10_RANGE};
use super::spec::MethodSpec;
use crate::metrics::{self, median};
use crate::output::{write_exr, write_png};
use crate::settings::Method;
use anyhow::Result;
use std::fmt::Write as _;
use std::path::Path;

/// A run's row at the time budget: the last with seconds ≤ 1.03·T (runs land
/// within a few percent of T), else its first row.
pub const TIME_TOLERANCE: f64 = 1.03;

/// One line of summary.csv: medians over the repeats of a method.
#[derive(Clone, Debug)]
pub struct SummaryRow {
    pub label: String,
    pub techniques: String,
    pub repeats: u32,
    /// At the time budget.
    pub iterations: f64,
    pub spp: f64,
    pub seconds: f64,
    pub mse: f64,
    pub mse_clamped: f64,
    pub relmse: f64,
    /// At `Comparison::equal_spp`.
    pub mse_equal_spp: f64,
    pub relmse_equal_spp: f64,
    pub seconds_equal_spp: f64,
    /// MSE·seconds of power over this method's, at the time budget (the
    /// product corrects for the few percent the runs' times differ).
    pub speedup_equal_time: Option<f64>,
    /// MSE of power over this method's at equal spp.
    pub speedup_equal_spp: Option<f64>,
    pub note: String,
}

fn runs_of(c: &Comparison, method: usize) -> Vec<Vec<&Row>> {
    (0..c.options.repeats).map(|rp| c.rows.iter().filter(|r| r.method == method && r.repeat == rp).collect()).collect()
}

pub fn summary(c: &Comparison) -> Vec<SummaryRow> {
    let t = c.options.time;
    let mut out: Vec<SummaryRow> = Vec::new();
    // (median MSE·s at T, median MSE at equal spp) per method.
    let mut keys = Vec::new();
    for (mi, m) in c.options.methods.iter().enumerate() {
        let runs = runs_of(c, mi);
        let mut note = String::new();
        let at_time: Vec<&Row> = runs
            .iter()
            .map(|rows| {
                rows.iter().rev().find(|r| r.seconds <= TIME_TOLERANCE * t).copied().unwrap_or_else(|| {
                    note = "first iteration took longer than --time".into();
                    rows[0]
                })
            })
            .collect();
        let at_spp: Vec<&Row> = runs.iter().filter_map(|rows| rows.iter().find(|r| r.spp == c.equal_spp).copied()).collect();
        let med = |f: &dyn Fn(&Row) -> f64, rows: &[&Row]| median(&rows.iter().map(|r| f(r)).collect::<Vec<_>>());
        keys.push((med(&|r| r.errors.mse * r.seconds, &at_time), med(&|r| r.errors.mse, &at_spp)));
        out.push(SummaryRow {
            label: m.label.clone(),
            techniques: m.techniques_label(),
            repeats: c.options.repeats,
            iterations: med(&|r| r.iteration as f64, &at_time),
            spp: med(&|r| r.spp as f64, &at_time),
            seconds: med(&|r| r.seconds, &at_time),
            mse: med(&|r| r.errors.mse, &at_time),
            mse_clamped: med(&|r| r.errors.mse_clamped, &at_time),
            relmse: med(&|r| r.errors.relmse, &at_time),
            mse_equal_spp: med(&|r| r.errors.mse, &at_spp),
            relmse_equal_spp: med(&|r| r.errors.relmse, &at_spp),
            seconds_equal_spp: med(&|r| r.seconds, &at_spp),
            speedup_equal_time: None,
            speedup_equal_spp: None,
            note,
        });
    }
    if let Some(p) = c.options.methods.iter().position(|m| m.method == Method::Power) {
        let (pt, ps) = keys[p];
        for (row, (kt, ks)) in out.iter_mut().zip(&keys) {
            row.speedup_equal_time = Some(pt / kt).filter(|v| v.is_finite());
            row.speedup_equal_spp = Some(ps / ks).filter(|v| v.is_finite());
        }
    }
    out
}

fn opt(v: Option<f64>) -> String {
    v.map(|v| format!("{v:.4}")).unwrap_or_default()
}

/// CSV field: quoted when it holds a comma or quote.
fn field(s: &str) -> String {
    if s.contains([',', '"']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

pub const ERRORS_HEADER: &str = "method,techniques,repeat,seed,iteration,spp,seconds,mse,mse_clamped,relmse";
pub const SUMMARY_HEADER: &str = "method,techniques,repeats,iterations,spp,seconds,mse,mse_clamped,relmse,speedup_vs_power_equal_time,equal_spp,mse_equal_spp,relmse_equal_spp,speedup_vs_power_equal_spp,note";

pub fn errors_csv(c: &Comparison) -> String {
    let mut s = format!("{ERRORS_HEADER}\n");
    for r in &c.rows {
        let m = &c.options.methods[r.method];
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{:.6},{:.6e},{:.6e},{:.6e}",
            field(&m.label),
            field(&m.techniques_label()),
            r.repeat,
            r.seed,
            r.iteration,
            r.spp,
            r.seconds,
            r.errors.mse,
            r.errors.mse_clamped,
            r.errors.relmse
        );
    }
    s
}

pub fn summary_csv(c: &Comparison, rows: &[SummaryRow]) -> String {
    let mut s = format!("{SUMMARY_HEADER}\n");
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{:.6},{:.6e},{:.6e},{:.6e},{},{},{:.6e},{:.6e},{},{}",
            field(&r.label),
            field(&r.techniques),
            r.repeats,
            r.iterations,
            r.spp,
            r.seconds,
            r.mse,
            r.mse_clamped,
            r.relmse,
            opt(r.speedup_equal_time),
            c.equal_spp,
            r.mse_equal_spp,
            r.relmse_equal_spp,
            opt(r.speedup_equal_spp),
            field(&r.note)
        );
    }
    s
}

/// The summary as a fixed-width text table (printed by the CLI).
pub fn summary_table(c: &Comparison, rows: &[SummaryRow]) -> String {
    let mut s = format!(
        "{} {}x{}, budget {:.2} s per run, equal spp {}, {} repeat(s), time: {}, adapter {}\n",
        c.scene, c.options.width, c.options.height, c.options.time, c.equal_spp, c.options.repeats, c.time_source, c.adapter
    );
    let _ = writeln!(s, "{:<34} {:>6} {:>8} {:>12} {:>12} {:>9} {:>12} {:>9}", "method", "spp", "seconds", "MSE", "relMSE", "x time", "MSE@spp", "x spp");
    for r in rows {
        let _ = writeln!(
            s,
            "{:<34} {:>6} {:>8.3} {:>12.4e} {:>12.4e} {:>9} {:>12.4e} {:>9}",
            r.label,
            r.spp,
            r.seconds,
            r.mse,
            r.relmse,
            opt(r.speedup_equal_time),
            r.mse_equal_spp,
            opt(r.speedup_equal_spp)
        );
    }
    s
}

fn curves(c: &Comparison, x: impl Fn(&Row) -> f64) -> Vec<Curve> {
    let mut out = Vec::new();
    for (mi, m) in c.options.methods.iter().enumerate() {
        for (rp, rows) in runs_of(c, mi).into_iter().enumerate() {
            out.push(Curve { label: m.label.clone(), colour: mi, legend: rp == 0, points: rows.iter().map(|r| (x(r), r.errors.relmse)).collect() });
        }
    }
    out
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

pub fn index_html(c: &Comparison, rows: &[SummaryRow]) -> String {
    let o = &c.options;
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>omis compare: {}</title>\n<style>body{{font-family:sans-serif;margin:24px}}table{{border-collapse:collapse}}td,th{{border:1px solid #bbb;padding:3px 8px;text-align:right}}th{{background:#eee}}td:first-child{{text-align:left}}.grid{{display:flex;flex-wrap:wrap;gap:16px}}figure{{margin:0}}img.px{{image-rendering:pixelated;width:{}px}}</style></head><body>\n",
        esc(&c.scene),
        (o.width * 2).clamp(128, 384)
    );
    let _ = writeln!(h, "<h1>omis compare: {}</h1>", esc(&c.scene));
    let _ = writeln!(
        h,
        "<p>{}×{} pixels; time budget {:.3} s per run; equal-spp comparison at {} spp; {} repeat(s) per method (medians); time from {}; adapter {}.<br>Reference: {}{}.</p>",
        o.width,
        o.height,
        o.time,
        c.equal_spp,
        o.repeats,
        esc(c.time_source),
        esc(&c.adapter),
        esc(&c.reference.description),
        c.reference.noise_mse.map(|n| format!(" (its own MSE ≈ {n:.3e}, included in every MSE below)")).unwrap_or_default()
    );
    let _ = writeln!(h, "<p>relMSE = mean over pixels and channels of (I−R)²/(R²+0.01). Speed-up vs power: at equal time (MSE·seconds)<sub>power</sub> / (MSE·seconds)<sub>method</sub>, at equal spp MSE<sub>power</sub> / MSE<sub>method</sub>. Data: <a href=\"errors.csv\">errors.csv</a>, <a href=\"summary.csv\">summary.csv</a>.</p>");
    h.push_str("<table><tr><th>method</th><th>techniques</th><th>iterations</th><th>spp</th><th>seconds</th><th>MSE</th><th>MSE clamped</th><th>relMSE</th><th>× vs power (time)</th>");
    let _ = writeln!(h, "<th>MSE @ {0} spp</th><th>relMSE @ {0} spp</th><th>× vs power ({0} spp)</th><th>note</th></tr>", c.equal_spp);
    for r in rows {
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.3}</td><td>{:.4e}</td><td>{:.4e}</td><td>{:.4e}</td><td>{}</td><td>{:.4e}</td><td>{:.4e}</td><td>{}</td><td>{}</td></tr>",
            esc(&r.label),
            esc(&r.techniques),
            r.iterations,
            r.spp,
            r.seconds,
            r.mse,
            r.mse_clamped,
            r.relmse,
            opt(r.speedup_equal_time),
            r.mse_equal_spp,
            r.relmse_equal_spp,
            opt(r.speedup_equal_spp),
            esc(&r.note)
        );
    }
    h.push_str("</table>\n<h2>Error against time and samples</h2>\n<div class=\"grid\"><img src=\"error_vs_time.png\" width=\"640\"><img src=\"error_vs_spp.png\" width=\"640\"></div>\n");
    let (lo, hi) = ERROR_LOG10_RANGE;
    let _ = writeln!(h, "<h2>Images (first repeat, end of the run)</h2>\n<p>Error images: per-pixel relative squared error on a log scale from 10<sup>{lo}</sup> (dark) to 10<sup>{hi}</sup> (bright) <img src=\"error-colour-bar.png\" height=\"12\" width=\"256\">.</p>\n<div class=\"grid\">");
    let _ = writeln!(h, "<figure><img class=\"px\" src=\"reference.png\"><figcaption>reference</figcaption></figure>");
    for (mi, (m, r)) in o.methods.iter().zip(rows).enumerate() {
        let [exr, png, err] = method_files(m);
        let last = c.rows.iter().rfind(|x| x.method == mi && x.repeat == 0);
        let cap = last.map(|l| format!("{} spp, {:.3} s, relMSE {:.3e}", l.spp, l.seconds, l.errors.relmse)).unwrap_or_default();
        let _ = writeln!(
            h,
            "<figure><img class=\"px\" src=\"{png}\"><br><img class=\"px\" src=\"{err}\"><figcaption><b>{}</b><br>{cap}<br><a href=\"{exr}\">EXR</a></figcaption></figure>",
            esc(&r.label)
        );
    }
    h.push_str("</div>\n</body></html>\n");
    h
}

/// Write errors.csv, summary.csv, the plots, images and index.html.
pub fn write_all(c: &Comparison) -> Result<()> {
    let dir = &c.options.out;
    let rows = summary(c);
    let w = |name: &str, text: String| crate::util::atomic_file::write(&dir.join(name), text.as_bytes());
    w("errors.csv", errors_csv(c))?;
    w("summary.csv", summary_csv(c, &rows))?;
    let title = |what: &str| format!("{}: relMSE vs {what} ({}x{})", c.scene, c.options.width, c.options.height);
    loglog_png(&dir.join("error_vs_time.png"), &title("time"), "seconds", "relMSE", &curves(c, |r| r.seconds))?;
    loglog_png(&dir.join("error_vs_spp.png"), &title("spp"), "samples per pixel", "relMSE", &curves(c, |r| r.spp as f64))?;
    write_images(dir, c)?;
    w("index.html", index_html(c, &rows))?;
    Ok(())
}

/// Output file names of method `m` (relative to the output directory).
pub fn method_files(m: &MethodSpec) -> [String; 3] {
    let s = m.slug();
    [format!("{s}.exr"), format!("{s}.png"), format!("{s}-error.png")]
}

/// The files `write_all` writes whatever the methods.
pub fn fixed_files() -> Vec<String> {
    ["errors.csv", "summary.csv", "error_vs_time.png", "error_vs_spp.png", "reference.png", "error-colour-bar.png", "index.html"].map(String::from).to_vec()
}

fn write_images(dir: &Path, c: &Comparison) -> Result<()> {
    write_png(&c.reference.image, &dir.join("reference.png"))?;
    plot::colour_bar_png(&dir.join("error-colour-bar.png"))?;
    for (m, img) in c.options.methods.iter().zip(&c.finals) {
        let [exr, png, err] = method_files(m);
        write_exr(img, &dir.join(exr))?;
        write_png(img, &dir.join(png))?;
        plot::error_png(&dir.join(err), img.width, img.height, &metrics::relative_error_map(img, &c.reference.image))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cmd::compare::engine::{CompareOptions, Reference};
    use crate::cmd::compare::spec::parse_methods;
    use crate::metrics::Errors;
    use crate::util::image::Image;

    fn comparison(rows: Vec<Row>) -> Comparison {
        let def = crate::settings::default_samples(1);
        let img = Image { width: 1, height: 1, pixels: vec![[0.0; 3]] };
        Comparison {
            scene: "test".into(),
            adapter: "none".into(),
            time_source: "wall",
            options: CompareOptions {
                methods: parse_methods("power,optimal", &def, 1).unwrap(),
                width: 1,
                height: 1,
                time: 1.0,
                spp: None,
                reference: None,
                reference_spp: 1,
                repeats: 1,
                seed: 0,
                out: "/nonexistent".into(),
                reference_samples: def,
                path: Default::default(),
                allocation: Default::default(),
                adaptive: Default::default(),
            },
            reference: Reference { image: img.clone(), description: String::new(), noise_mse: None, path: None },
            rows,
            finals: vec![img.clone(), img],
            equal_spp: 4,
        }
    }

    fn row(method: usize, iteration: u32, spp: u32, seconds: f64, mse: f64) -> Row {
        Row { method, repeat: 0, seed: 0, iteration, spp, seconds, errors: Errors { mse, mse_clamped: mse, relmse: mse } }
    }

    #[test]
    fn summary_picks_the_budget_row_and_computes_speedups() {
        // power: 1/spp error, 100 spp/s; optimal: half the error per spp at 80 spp/s.
        let mut rows = Vec::new();
        for (i, spp) in [1u32, 2, 4, 8, 50, 100, 102].iter().enumerate() {
            rows.push(row(0, i as u32 + 1, *spp, *spp as f64 / 100.0, 1.0 / *spp as f64));
        }
        for (i, spp) in [1u32, 2, 4, 8, 40, 80].iter().enumerate() {
            rows.push(row(1, i as u32 + 1, *spp, *spp as f64 / 80.0, 0.5 / *spp as f64));
        }
        let c = comparison(rows);
        let s = summary(&c);
        // power's 102-spp row is at 1.02 s ≤ 1.03 T; optimal's last row at 1.0 s.
        assert_eq!((s[0].spp, s[0].iterations), (102.0, 7.0));
        assert_eq!(s[1].spp, 80.0);
        assert_eq!(s[0].speedup_equal_time, Some(1.0));
        // Equal time: (1/102 · 1.02) / (0.5/80 · 1.0) = 1.6; equal spp (4): 2.
        assert!((s[1].speedup_equal_time.unwrap() - 1.6).abs() < 1e-9, "{:?}", s[1]);
        assert!((s[1].speedup_equal_spp.unwrap() - 2.0).abs() < 1e-9);
        let csv = summary_csv(&c, &s);
        assert_eq!(csv.lines().next().unwrap(), SUMMARY_HEADER);
        assert_eq!(csv.lines().count(), 3);
        assert!(errors_csv(&c).lines().nth(1).unwrap().starts_with("power,bsdf=1+light-power=1,0,0,1,1,"));
    }

    #[test]
    fn csv_fields_with_commas_are_quoted() {
        assert_eq!(field("a,b"), "\"a,b\"");
        assert_eq!(field("say \"x\""), "\"say \"\"x\"\"\"");
        assert_eq!(field("plain"), "plain");
    }
}
