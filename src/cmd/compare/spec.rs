//! `--methods` entries: `METHOD[@ALLOCATION][:K][:TECHNIQUES]`, e.g. `power`,
//! `optimal-progressive:10`, `optimal:bsdf+light-trained=2+light-uniform`,
//! `optimal-progressive:10:bsdf+light`, `optimal@adaptive`. Techniques are
//! joined with `+`; `=n` sets n_i (samples per camera sample). Without
//! techniques the compare-wide default set (`--techniques` / `--preset` /
//! `--samples`, else the scene's); without `@fixed` or `@adaptive` the
//! compare-wide `--allocation`.

use crate::mis::Technique;
use crate::settings::{resolve_techniques, Method};
use anyhow::{bail, Context, Result};

#[derive(Clone, Debug, PartialEq)]
pub struct MethodSpec {
    /// As written on the command line (names the curve and the files).
    pub label: String,
    pub method: Method,
    pub update_step: u32,
    pub samples: Vec<(Technique, u32)>,
    /// `@adaptive` (true) or `@fixed` (false); None: the compare-wide `--allocation`.
    pub adaptive: Option<bool>,
}

impl MethodSpec {
    pub fn parse(entry: &str, default_samples: &[(Technique, u32)], n_emitters: usize) -> Result<MethodSpec> {
        let entry = entry.trim();
        // A single technique may itself contain ':' (`light-trained:solid-angle`).
        if let Ok(method @ Method::Single(_)) = Method::parse(entry) {
            return Ok(MethodSpec { label: entry.to_string(), method, update_step: 1, samples: default_samples.to_vec(), adaptive: None });
        }
        let (name, rest) = match entry.split_once(':') {
            Some((n, r)) => (n, Some(r)),
            None => (entry, None),
        };
        let (name, adaptive) = match name.split_once('@') {
            None => (name, None),
            Some((n, "adaptive")) => (n, Some(true)),
            Some((n, "fixed")) => (n, Some(false)),
            Some((_, a)) => bail!("--methods entry '{entry}': unknown allocation '@{a}' (known: @fixed, @adaptive)"),
        };
        let method = Method::parse(name).with_context(|| format!("--methods entry '{entry}'"))?;
        let mut update_step = 1;
        let mut techniques = rest;
        if let Some(r) = rest {
            let (head, tail) = match r.split_once(':') {
                Some((h, t)) => (h, Some(t)),
                None => (r, None),
            };
            if !head.is_empty() && head.chars().all(|c| c.is_ascii_digit()) {
                if !method.estimator().uses_update_step() {
                    bail!("--methods entry '{entry}': an update step K is only for optimal-progressive");
                }
                update_step = head.parse().with_context(|| format!("--methods entry '{entry}': bad K"))?;
                if update_step == 0 {
                    bail!("--methods entry '{entry}': K must be at least 1");
                }
                techniques = tail;
            }
        }
        let samples = match techniques.filter(|t| !t.is_empty()) {
            None => default_samples.to_vec(),
            Some(t) => {
                let items: Vec<&str> = t.split('+').map(str::trim).filter(|x| !x.is_empty()).collect();
                let names: Vec<&str> = items.iter().map(|i| i.split_once('=').map_or(*i, |(n, _)| n)).collect();
                let counts: Vec<&str> = items.iter().copied().filter(|i| i.contains('=')).collect();
                let counts = (!counts.is_empty()).then(|| counts.join(","));
                resolve_techniques(None, Some(&names.join(",")), counts.as_deref(), n_emitters, false).with_context(|| format!("--methods entry '{entry}'"))?
            }
        };
        Ok(MethodSpec { label: entry.to_string(), method, update_step, samples, adaptive })
    }

    /// A file-name-safe version of the label.
    pub fn slug(&self) -> String {
        self.label.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '_' }).collect()
    }

    /// `bsdf=1+light-power=1`.
    pub fn techniques_label(&self) -> String {
        self.samples.iter().map(|(t, n)| format!("{t}={n}")).collect::<Vec<_>>().join("+")
    }
}

/// Parse a comma-separated `--methods` list (labels must be distinct).
pub fn parse_methods(list: &str, default_samples: &[(Technique, u32)], n_emitters: usize) -> Result<Vec<MethodSpec>> {
    let mut out: Vec<MethodSpec> = Vec::new();
    for entry in list.split(',').map(str::trim).filter(|e| !e.is_empty()) {
        let m = MethodSpec::parse(entry, default_samples, n_emitters)?;
        if out.iter().any(|o| o.label == m.label || o.slug() == m.slug()) {
            bail!("--methods names '{entry}' twice");
        }
        out.push(m);
    }
    if out.is_empty() {
        bail!("--methods is empty");
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mis::Selection;

    #[test]
    fn parses_the_documented_forms() {
        let def = vec![(Technique::Bsdf, 1), (Technique::LIGHT_POWER, 1)];
        let m = parse_methods(
            "power, optimal-progressive:10,optimal:bsdf+light-trained=2+light-uniform,optimal-progressive:4:bsdf+light-trained:solid-angle",
            &def,
            3,
        )
        .unwrap();
        assert_eq!(m[0].method, Method::Power);
        assert_eq!(m[0].samples, def);
        assert_eq!((m[1].method, m[1].update_step), (Method::OptimalProgressive, 10));
        assert_eq!(m[2].samples, vec![(Technique::Bsdf, 1), (Technique::Light(Selection::Trained), 2), (Technique::Light(Selection::Uniform), 1)]);
        assert_eq!(m[3].update_step, 4);
        assert_eq!(m[3].samples[1].0, Technique::LightSolidAngle(Selection::Trained));
        assert_eq!(m[2].slug(), "optimal_bsdf_light-trained_2_light-uniform");
        assert!(parse_methods("power,power", &def, 1).is_err());
        assert!(parse_methods("optimal:7", &def, 1).is_err());
        assert!(parse_methods("optimal-progressive:0", &def, 1).is_err());
        assert!(parse_methods("magic", &def, 1).is_err());
        let single = parse_methods("light-trained:solid-angle", &def, 3).unwrap();
        assert_eq!(single[0].method, Method::Single(Technique::LightSolidAngle(Selection::Trained)));
        assert!(parse_methods("", &def, 1).is_err());
        let a = parse_methods("optimal@adaptive,balance@fixed:bsdf+light,optimal", &def, 1).unwrap();
        assert_eq!((a[0].method, a[0].adaptive, a[1].adaptive, a[2].adaptive), (Method::Optimal, Some(true), Some(false), None));
        assert_eq!((a[1].method, a[0].slug()), (Method::Balance, "optimal_adaptive".to_string()));
        assert!(parse_methods("optimal@sometimes", &def, 1).is_err());
    }
}
