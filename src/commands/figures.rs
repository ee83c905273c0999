//! `ddarm figures`: draws every figure ([`ddarm::figures`]) and prints how each compares with
//! its theory.

use ddarm::figures::write;
use std::path::Path;

/// `ddarm figures`: writes the figures (`only`; all when empty) into `dir`, from the cases
/// `cases` of their worlds (all when empty), and prints how each compares with theory.
pub fn run(dir: &Path, only: &[String], cases: &[String]) -> anyhow::Result<()> {
    let t0 = std::time::Instant::now();
    for f in write(dir, only, cases)? {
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
