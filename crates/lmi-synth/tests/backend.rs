//! Cross-check of the BLAS/LAPACK backend: the same LMI through faer-lapack and through a
//! system OpenBLAS gives the same objective to 1e-6 relative.
//!
//! Needs two builds (the symbols are chosen at link time), so it is `#[ignore]`d; run
//! `cargo test -p lmi-synth --release --test integration backend:: -- --ignored` then the same with
//! `--features system-openblas`. Each run writes its objective under CARGO_TARGET_TMPDIR;
//! the run that finds the other backend's file compares.

use crate::common;
use lmi_synth::*;

#[test]
#[ignore = "needs a second run with --features system-openblas (see module doc)"]
fn faer_lapack_and_openblas_agree() {
    let (B, LB, v) = common::paper_like(3, common::v_cruise());
    let s = synthesize(B.as_ref(), LB.as_ref(), &[v], &SynthesisOptions::default()).unwrap();
    assert!(s.verification.passed);
    let (me, other) = if cfg!(feature = "system-openblas") {
        ("openblas", "faer")
    } else {
        ("faer", "openblas")
    };
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
    std::fs::write(
        dir.join(format!("backend-objective-{me}.txt")),
        format!("{:e}", s.objective),
    )
    .unwrap();
    let theirs = dir.join(format!("backend-objective-{other}.txt"));
    match std::fs::read_to_string(&theirs) {
        Ok(t) => {
            let o: f64 = t.trim().parse().unwrap();
            let rel = (o - s.objective).abs() / o.abs();
            println!(
                "objective {me} = {:e}, {other} = {o:e}, relative difference {rel:e}",
                s.objective
            );
            assert!(rel < 1e-6, "relative difference {rel:e}");
        }
        Err(_) => println!(
            "objective {me} = {:e}; run the other backend to compare",
            s.objective
        ),
    }
}
