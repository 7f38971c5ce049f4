//! Prints the exact variances of the paper's canonical 1D setting:
//! `cargo run --release --example canonical_1d`.
use omis::mis::canonical::{exact, one_perfect_technique, two_bumps};

fn main() {
    println!("{:<24} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12}  alpha", "problem", "Var[bal]", "Var[opt]", "Var[G]", "Var[p1]", "Var[p2]", "Var[p3]");
    for pr in [two_bumps(), one_perfect_technique()] {
        let e = exact(&pr);
        println!(
            "{:<24} {:>12.4e} {:>12.4e} {:>12.4e} {:>12.4e} {:>12.4e} {:>12.4e}  {:.4?}",
            pr.name, e.var_balance, e.var_optimal, e.var_g, e.var_single[0], e.var_single[1], e.var_single[2], e.alpha
        );
    }
}
