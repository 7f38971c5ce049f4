//! A kernel specialised before the driver sees it: its override constants
//! applied (naga's `process_overrides`), then every branch whose condition
//! became a constant cut to the side taken, and what no longer has a caller
//! dropped (`naga::compact`).
//!
//! Drivers compile SPIR-V by inlining every call first and folding
//! constants after: a branch that a pipeline constant switches off still
//! costs its whole inlined body at pipeline creation (lavapipe spent 1.1 s
//! more per pipeline on the Cornell box once the path loop sat dead behind
//! HAS_PATHS, issue 43). Cut here, it is never compiled. The WGSL keeps its
//! overrides: other compilers (Tint in the portability test) see the same
//! source.

use anyhow::{anyhow, bail, Result};
use naga::{Block, Expression, Literal, Statement};

/// `wgsl` with every `override NAME: T = default;` declaration made a
/// `const` of its value in `constants` (else its default), so that naga's
/// constant evaluation folds every expression of them into a literal.
pub fn with_constants(wgsl: &str, constants: &[(String, f64)]) -> Result<String> {
    let mut out = String::with_capacity(wgsl.len());
    let mut used = 0;
    for line in wgsl.split_inclusive('\n') {
        let Some(decl) = line.trim_start().strip_prefix("override ") else {
            out.push_str(line);
            continue;
        };
        let (name, rest) = decl.split_once(':').ok_or_else(|| anyhow!("override without a type: {line}"))?;
        let name = name.trim();
        let ty = rest.split(['=', ';']).next().unwrap_or("").trim();
        let value = match constants.iter().find(|(k, _)| k == name) {
            None => {
                out.push_str(&line.replacen("override ", "const ", 1));
                continue;
            }
            Some((_, v)) => *v,
        };
        used += 1;
        let literal = match ty {
            "bool" => (value != 0.0).to_string(),
            "u32" if value >= 0.0 && value.fract() == 0.0 && value <= u32::MAX as f64 => format!("{}u", value as u32),
            "i32" if value.fract() == 0.0 && value.abs() <= i32::MAX as f64 => format!("{}i", value as i32),
            "f32" => format!("{:?}f", value as f32),
            _ => bail!("override {name}: {ty} cannot hold {value}"),
        };
        out.push_str(&format!("const {name}: {ty} = {literal};\n"));
    }
    if used != constants.len() {
        bail!("{} of the pipeline constants name no override", constants.len() - used);
    }
    Ok(out)
}

/// The module of `wgsl` with `constants` applied and its constant branches
/// cut, validated: what the driver is given (no overrides left).
pub fn specialize(wgsl: &str, constants: &[(String, f64)]) -> Result<naga::Module> {
    let src = with_constants(wgsl, constants)?;
    let mut module = naga::front::wgsl::parse_str(&src).map_err(|e| anyhow!("{}", e.emit_to_string(&src)))?;
    let globals = module.global_expressions.clone();
    let constants_of = module.constants.clone();
    let lit = |exprs: &naga::Arena<Expression>, h| literal_bool(exprs, &globals, &constants_of, h);
    // Names of `let`s are debug names only; a cut branch's would keep its
    // expressions (and the functions they call) alive.
    let specialise = |f: &mut naga::Function| {
        let naga::Function { expressions, body, named_expressions, .. } = f;
        cut(body, &|h| lit(expressions, h));
        named_expressions.clear();
    };
    module.functions.iter_mut().for_each(|(_, f)| specialise(f));
    module.entry_points.iter_mut().for_each(|ep| specialise(&mut ep.function));
    naga::compact::compact(&mut module, naga::compact::KeepUnused::No);
    let caps = naga::valid::Capabilities::all();
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), caps).validate(&module).map_err(|e| anyhow!("specialised kernel: {e:?}"))?;
    Ok(module)
}

/// The size of a module's entry point `entry` with every call inlined (its
/// expressions and statements, each callee's counted at every call site):
/// the work of a driver that inlines before it folds (lavapipe's NIR), the
/// figure tests/suite/speed_guard.rs keeps.
pub fn inlined_size(module: &naga::Module, entry: &str) -> u64 {
    fn block_size(b: &Block, calls: &mut Vec<naga::Handle<naga::Function>>) -> u64 {
        let mut n = 0;
        for s in b.iter() {
            n += 1;
            match s {
                Statement::Block(b) => n += block_size(b, calls),
                Statement::If { accept, reject, .. } => n += block_size(accept, calls) + block_size(reject, calls),
                Statement::Loop { body, continuing, .. } => n += block_size(body, calls) + block_size(continuing, calls),
                Statement::Switch { cases, .. } => n += cases.iter().map(|c| block_size(&c.body, calls)).sum::<u64>(),
                Statement::Call { function, .. } => calls.push(*function),
                _ => {}
            }
        }
        n
    }
    fn size(module: &naga::Module, f: &naga::Function, memo: &mut std::collections::HashMap<naga::Handle<naga::Function>, u64>) -> u64 {
        let mut calls = Vec::new();
        let mut n = f.expressions.len() as u64 + block_size(&f.body, &mut calls);
        for c in calls {
            let s = match memo.get(&c) {
                Some(s) => *s,
                None => {
                    let s = size(module, &module.functions[c], memo);
                    memo.insert(c, s);
                    s
                }
            };
            n += s;
        }
        n
    }
    let mut memo = Default::default();
    module.entry_points.iter().filter(|ep| ep.name == entry).map(|ep| size(module, &ep.function, &mut memo)).sum()
}

/// The value of a boolean expression that is a constant (a literal, a
/// constant, `!` of one, or `&&` / `||` decided by one side), else None.
fn literal_bool(
    exprs: &naga::Arena<Expression>,
    globals: &naga::Arena<Expression>,
    constants: &naga::Arena<naga::Constant>,
    h: naga::Handle<Expression>,
) -> Option<bool> {
    let global = |h: naga::Handle<Expression>| match globals[h] {
        Expression::Literal(Literal::Bool(b)) => Some(b),
        _ => None,
    };
    match &exprs[h] {
        Expression::Literal(Literal::Bool(b)) => Some(*b),
        Expression::Constant(c) => global(constants[*c].init),
        Expression::Unary { op: naga::UnaryOperator::LogicalNot, expr } => literal_bool(exprs, globals, constants, *expr).map(|b| !b),
        Expression::Binary { op: naga::BinaryOperator::LogicalAnd, left, right } => {
            match (literal_bool(exprs, globals, constants, *left), literal_bool(exprs, globals, constants, *right)) {
                (Some(false), _) | (_, Some(false)) => Some(false),
                (Some(true), Some(true)) => Some(true),
                _ => None,
            }
        }
        Expression::Binary { op: naga::BinaryOperator::LogicalOr, left, right } => {
            match (literal_bool(exprs, globals, constants, *left), literal_bool(exprs, globals, constants, *right)) {
                (Some(true), _) | (_, Some(true)) => Some(true),
                (Some(false), Some(false)) => Some(false),
                _ => None,
            }
        }
        _ => None,
    }
}

/// Replace every `if` whose condition is constant by the block it takes,
/// recursively.
fn cut(block: &mut Block, value: &dyn Fn(naga::Handle<Expression>) -> Option<bool>) {
    let old = std::mem::take(block);
    for (stmt, span) in old.span_into_iter() {
        match stmt {
            Statement::If { condition, mut accept, mut reject } => match value(condition) {
                Some(taken) => {
                    let mut b = if taken { accept } else { reject };
                    cut(&mut b, value);
                    // The taken side's statements in place of the `if`, in a
                    // block of their own (its declarations stay scoped).
                    block.push(Statement::Block(b), span);
                }
                None => {
                    cut(&mut accept, value);
                    cut(&mut reject, value);
                    block.push(Statement::If { condition, accept, reject }, span);
                }
            },
            Statement::Block(mut b) => {
                cut(&mut b, value);
                block.push(Statement::Block(b), span);
            }
            Statement::Loop { mut body, mut continuing, break_if } => {
                cut(&mut body, value);
                cut(&mut continuing, value);
                block.push(Statement::Loop { body, continuing, break_if }, span);
            }
            Statement::Switch { selector, mut cases } => {
                for c in cases.iter_mut() {
                    cut(&mut c.body, value);
                }
                block.push(Statement::Switch { selector, cases }, span);
            }
            other => block.push(other, span),
        }
    }
}
