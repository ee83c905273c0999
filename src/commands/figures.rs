//! `ddarm figures`: draws every figure ([`ddarm::figures`]) and prints how each compares with
//! its theory.

use ddarm::figures::write_all;
use std::path::Path;

/// `ddarm figures`: writes every figure into `dir` and prints how each compares with theory.
pub fn run(dir: &Path) -> anyhow::Result<()> {
    let t0 = std::time::Instant::now();
    for f in write_all(dir)? {
        println!("{:<28} {}", f.title, f.file.display());
        for n in &f.notes {
            println!("    {n}");
        }
        for c in &f.checks {
            println!(
                "    check {}: {:.4} against theory {:.4} ± {:.4} ({}): {}",
                c.what,
                c.simulated,
                c.theory,
                c.tolerance,
                c.why,
                if c.holds() { "holds" } else { "OUTSIDE" }
            );
        }
    }
    println!("figures written in {:.1} s", t0.elapsed().as_secs_f64());
    Ok(())
}
