//! The module layering of `src/` (docs/ARCHITECTURE.md), checked from the
//! source: every path a module names (`crate::…`, `super::…`, `self::…`, a
//! child module's name, `use` trees with braces) is an edge to the module it
//! resolves into. The graph has no cycle; `cmd` is used by `main.rs` alone;
//! `util` uses nothing above it; only `cmd` prints.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

type Module = Vec<String>;

fn name(m: &Module) -> String {
    if m.is_empty() {
        "crate".into()
    } else {
        m.join("::")
    }
}

/// Every module of the crate (lib.rs is the root `[]`, main.rs `["main"]`) with its source.
fn modules(dir: &Path, prefix: &Module, out: &mut BTreeMap<Module, String>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
    entries.sort();
    for p in entries {
        let stem = p.file_stem().unwrap().to_string_lossy().to_string();
        if p.is_dir() {
            let mut m = prefix.clone();
            m.push(stem);
            modules(&p, &m, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            let mut m = prefix.clone();
            match (prefix.is_empty(), stem.as_str()) {
                (true, "lib") => {}
                (true, "main") => m.push("main".into()),
                (_, "mod") => {}
                _ => m.push(stem),
            }
            out.insert(m, std::fs::read_to_string(&p).unwrap());
        }
    }
}

/// Source without its `#[cfg(test)] mod … { … }` blocks (tests sit outside the layers).
fn without_test_modules(s: &str) -> String {
    let mut out = s.to_string();
    while let Some(at) = out.find("#[cfg(test)]") {
        let rest = &out[at..];
        let Some(open) = rest.find('{') else { break };
        let is_mod = rest[..open].contains("mod ");
        let mut depth = 0;
        let mut end = rest.len();
        for (k, c) in rest[open..].char_indices() {
            match c {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = open + k + 1;
                        break;
                    }
                }
                _ => {}
            }
        }
        let cut = if is_mod { end } else { "#[cfg(test)]".len() };
        out.replace_range(at..at + cut, "");
    }
    out
}

/// Source without comments, string literals and test modules.
fn strip(src: &str) -> String {
    without_test_modules(&strip_text(src))
}

fn strip_text(src: &str) -> String {
    let b: Vec<char> = src.chars().collect();
    let mut out = String::with_capacity(src.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == '/' && b.get(i + 1) == Some(&'/') {
            while i < b.len() && b[i] != '\n' {
                i += 1;
            }
        } else if b[i] == '/' && b.get(i + 1) == Some(&'*') {
            i += 2;
            while i + 1 < b.len() && !(b[i] == '*' && b[i + 1] == '/') {
                i += 1;
            }
            i += 2;
        } else if b[i] == 'r' && b.get(i + 1) == Some(&'#') && b.get(i + 2) == Some(&'"') {
            i += 3;
            while i + 1 < b.len() && !(b[i] == '"' && b[i + 1] == '#') {
                i += 1;
            }
            i += 2;
            out.push_str("\"\"");
        } else if b[i] == '"' {
            i += 1;
            while i < b.len() && b[i] != '"' {
                i += if b[i] == '\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else if b[i] == '\'' && i + 2 < b.len() && (b[i + 2] == '\'' || (b[i + 1] == '\\' && b.get(i + 3) == Some(&'\''))) {
            // A char literal ('"', '\n'); lifetimes pass through.
            i += if b[i + 1] == '\\' { 4 } else { 3 };
            out.push_str("' '");
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    out
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The paths of a use tree starting at `s[i..]` (`a::b::{c, d::e}`).
fn use_tree(s: &[char], mut i: usize) -> (Vec<Vec<String>>, usize) {
    let skip_ws = |i: &mut usize| {
        while *i < s.len() && s[*i].is_whitespace() {
            *i += 1;
        }
    };
    let mut segs = Vec::new();
    loop {
        skip_ws(&mut i);
        if i < s.len() && s[i] == '{' {
            i += 1;
            let mut all = Vec::new();
            loop {
                skip_ws(&mut i);
                if i < s.len() && s[i] == '}' {
                    i += 1;
                    break;
                }
                let (sub, j) = use_tree(s, i);
                i = j;
                all.extend(sub.into_iter().map(|p| [segs.clone(), p].concat()));
                skip_ws(&mut i);
                if s[i..].starts_with(&['a', 's', ' ']) {
                    i += 3;
                    skip_ws(&mut i);
                    while i < s.len() && is_ident(s[i]) {
                        i += 1;
                    }
                    skip_ws(&mut i);
                }
                if i < s.len() && s[i] == ',' {
                    i += 1;
                }
                if i >= s.len() {
                    break;
                }
            }
            return (all, i);
        }
        let start = i;
        while i < s.len() && (is_ident(s[i]) || s[i] == '*') {
            i += 1;
        }
        if i == start {
            return (vec![segs], i);
        }
        segs.push(s[start..i].iter().collect());
        skip_ws(&mut i);
        if s[i..].starts_with(&[':', ':']) {
            i += 2;
        } else {
            return (vec![segs], i);
        }
    }
}

fn graph() -> (BTreeMap<Module, BTreeSet<Module>>, BTreeMap<Module, String>) {
    graph_at("src")
}

/// The module graph of the crate whose sources are `dir` (relative to the repository).
fn graph_at(dir: &str) -> (BTreeMap<Module, BTreeSet<Module>>, BTreeMap<Module, String>) {
    let mut mods = BTreeMap::new();
    modules(&Path::new(env!("CARGO_MANIFEST_DIR")).join(dir), &Vec::new(), &mut mods);
    let keys: BTreeSet<Module> = mods.keys().cloned().collect();
    let mut edges = BTreeMap::new();
    for (m, src) in &mods {
        let here: Module = if m == &vec!["main".to_string()] { Vec::new() } else { m.clone() };
        let s: Vec<char> = strip(src).chars().collect();
        let mut deps = BTreeSet::new();
        // Longest module prefix of `base` + `segs`.
        let resolve = |base: Module, segs: &[String]| {
            let mut best = base.clone();
            let mut t = base;
            for seg in segs {
                t.push(seg.clone());
                if keys.contains(&t) {
                    best = t.clone()
                } else {
                    break;
                }
            }
            best
        };
        for i in 0..s.len() {
            if !(i == 0 || !is_ident(s[i - 1]) && s[i - 1] != ':') || !is_ident(s[i]) {
                continue;
            }
            let (paths, _) = use_tree(&s, i);
            for p in paths {
                if p.len() < 2 {
                    continue;
                }
                let target = match p[0].as_str() {
                    "crate" => resolve(Vec::new(), &p[1..]),
                    "omis" if m == &vec!["main".to_string()] => resolve(Vec::new(), &p[1..]),
                    "self" => resolve(here.clone(), &p[1..]),
                    "super" => {
                        let mut base = here.clone();
                        let mut k = 0;
                        while p.get(k).is_some_and(|x| x == "super") {
                            base.pop();
                            k += 1;
                        }
                        resolve(base, &p[k..])
                    }
                    first => {
                        let mut child = here.clone();
                        child.push(first.to_string());
                        if !keys.contains(&child) {
                            continue;
                        }
                        resolve(here.clone(), &p)
                    }
                };
                if &target != m && !(m.is_empty()) {
                    deps.insert(target);
                }
            }
        }
        edges.insert(m.clone(), deps);
    }
    (edges, mods)
}

fn sccs(edges: &BTreeMap<Module, BTreeSet<Module>>) -> Vec<Vec<Module>> {
    // Tarjan's algorithm.
    struct T<'a> {
        e: &'a BTreeMap<Module, BTreeSet<Module>>,
        idx: BTreeMap<Module, usize>,
        low: BTreeMap<Module, usize>,
        stack: Vec<Module>,
        on: BTreeSet<Module>,
        out: Vec<Vec<Module>>,
    }
    fn visit(t: &mut T, v: &Module) {
        let n = t.idx.len();
        t.idx.insert(v.clone(), n);
        t.low.insert(v.clone(), n);
        t.stack.push(v.clone());
        t.on.insert(v.clone());
        for w in t.e[v].iter().filter(|w| t.e.contains_key(*w)) {
            if !t.idx.contains_key(w) {
                visit(t, w);
                let l = t.low[v].min(t.low[w]);
                t.low.insert(v.clone(), l);
            } else if t.on.contains(w) {
                let l = t.low[v].min(t.idx[w]);
                t.low.insert(v.clone(), l);
            }
        }
        if t.low[v] == t.idx[v] {
            let mut comp = Vec::new();
            loop {
                let w = t.stack.pop().unwrap();
                t.on.remove(&w);
                let done = &w == v;
                comp.push(w);
                if done {
                    break;
                }
            }
            if comp.len() > 1 {
                t.out.push(comp);
            }
        }
    }
    let mut t = T { e: edges, idx: BTreeMap::new(), low: BTreeMap::new(), stack: Vec::new(), on: BTreeSet::new(), out: Vec::new() };
    for v in edges.keys() {
        if !t.idx.contains_key(v) {
            visit(&mut t, v);
        }
    }
    t.out
}

fn under(m: &Module, top: &str) -> bool {
    m.first().is_some_and(|f| f == top)
}

#[test]
fn no_module_imports_one_that_imports_it() {
    let (edges, _) = graph();
    assert!(edges.len() > 30, "the scan found {} modules", edges.len());
    let cycles: Vec<String> = sccs(&edges).iter().map(|c| c.iter().map(name).collect::<Vec<_>>().join(" ")).collect();
    assert!(cycles.is_empty(), "modules that import each other (directly or through others):\n{}", cycles.join("\n"));
}

/// The Python crate too: its modules form no circle (issue 46: device ↔ render was one).
#[test]
fn the_python_crate_has_no_circle() {
    let (edges, _) = graph_at("python/src");
    assert!(edges.len() >= 5, "the scan found {} modules", edges.len());
    let m = |s: &str| s.split("::").map(String::from).collect::<Module>();
    assert!(edges[&m("device")].contains(&m("render")), "device -> render: {:?}", edges[&m("device")]);
    let cycles: Vec<String> = sccs(&edges).iter().map(|c| c.iter().map(name).collect::<Vec<_>>().join(" ")).collect();
    assert!(cycles.is_empty(), "Python modules that import each other:\n{}", cycles.join("\n"));
}

#[test]
fn the_scan_sees_edges() {
    // The checker itself: known edges are found.
    let (edges, _) = graph();
    let m = |s: &str| s.split("::").map(String::from).collect::<Module>();
    assert!(edges[&m("main")].iter().any(|d| under(d, "cmd")), "main -> cmd: {:?}", edges[&m("main")]);
    assert!(edges[&m("bvh")].iter().any(|d| under(d, "util")), "bvh -> util: {:?}", edges[&m("bvh")]);
    assert!(edges[&m("render::renderer")].iter().any(|d| under(d, "gpu")));
}

#[test]
fn only_main_uses_the_commands_and_util_uses_nothing_above_it() {
    let (edges, _) = graph();
    for (m, deps) in &edges {
        for d in deps {
            if under(d, "cmd") {
                assert!(under(m, "cmd") || m == &vec!["main".to_string()], "{} uses {}", name(m), name(d));
            }
            if under(m, "util") {
                assert!(under(d, "util"), "util module {} uses {}", name(m), name(d));
            }
        }
    }
}

#[test]
fn the_library_never_prints() {
    let (_, mods) = graph();
    for (m, src) in &mods {
        if under(m, "cmd") || m == &vec!["main".to_string()] {
            continue;
        }
        let s = strip(src);
        for mac in ["println!", "eprintln!", "print!", "eprint!", "dbg!"] {
            let found = s.match_indices(mac).any(|(i, _)| i == 0 || !is_ident(s.as_bytes()[i - 1] as char));
            assert!(!found, "{} calls {mac}: output belongs to the commands (cmd/)", name(m));
        }
    }
}

/// Commands are independent: `cmd::X` (and its submodules) uses no other
/// command `cmd::Y`; what several commands share lives in `cmd::common` or
/// in the library. Only the dispatcher (`cmd::cli`, and `cmd` itself) names
/// every command.
#[test]
fn no_command_uses_another() {
    let (edges, _) = graph();
    let command = |m: &Module| (m.len() >= 2 && m[0] == "cmd").then(|| m[1].clone());
    let mut checked = 0;
    for (m, deps) in &edges {
        let Some(mine) = command(m) else { continue };
        if mine == "cli" || mine == "common" {
            continue;
        }
        checked += 1;
        for d in deps {
            if let Some(other) = command(d) {
                assert!(other == mine || other == "common", "command {} uses command {}: move what they share to cmd::common or the library", name(m), name(d));
            }
        }
    }
    assert!(checked >= 10, "the scan found {checked} command modules");
}

/// The scene generators sit above the loader: `scene` never uses
/// `generate` (the bundled scenes are the generated files, compiled in).
#[test]
fn the_loader_does_not_use_the_generators() {
    let (edges, _) = graph();
    for (m, deps) in &edges {
        if under(m, "scene") {
            assert!(!deps.iter().any(|d| under(d, "generate")), "{} uses the generators", name(m));
        }
    }
}
