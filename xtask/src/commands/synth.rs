//! `cargo xtask synth SCENARIO [--json]`: the controller gain K of Theorem 2 (or `synthesis.K`
//! as given), its status and its f64 verification.

use crate::error::CliError;
use crate::print;
use std::path::PathBuf;

/// Arguments of `synth`.
#[derive(clap::Args, Debug)]
pub struct SynthArgs {
    /// The scenario file (JSON).
    pub scenario: PathBuf,
    /// Print report.json's "synthesis" object (docs/report.md#report-json) instead of text.
    #[arg(long)]
    pub json: bool,
}

/// `cargo xtask synth`.
pub fn main(args: SynthArgs) -> Result<(), CliError> {
    let s = super::load_scenario(&args.scenario)?;
    let t0 = std::time::Instant::now();
    let prepared = sim_runner::prepare(&s)?;
    let elapsed = t0.elapsed().as_secs_f64();
    let syn = prepared.synthesis();
    if args.json {
        outln!(
            "{}",
            serde_json::to_string_pretty(syn).map_err(|e| CliError::Failure(e.to_string()))?
        );
        return Ok(());
    }
    let n = s.n();
    outln!(
        "scenario {:?}: K ({n}x{}) from {}",
        s.name,
        s.gain_columns(),
        if syn.status == "given" {
            "synthesis.K (as given)"
        } else {
            "Theorem 2 (LMI, Clarabel)"
        }
    );
    outln!("{}", print::rows(&syn.K.rows(), "  "));
    outln!("status: {}", syn.status);
    if let Some(l) = syn.lambda {
        outln!("lambda: {l:.6e}");
    }
    outln!(
        "v* = {:.6} m/s, rho_hat = {}",
        syn.v_star_mps,
        print::vector(&syn.rho_hat)
    );

    // Verification in f64, recomputed here from the model (independent of the solver's own check).
    let check = sim_runner::runner::recheck(&s, syn).map_err(CliError::Failure)?;
    let gain = check.gain;
    let closed = if let Some(d) = &syn.drive {
        outln!(
            "drive-aware gain on [X; F]: tau_hat vertices {:?} s, predictor horizon {:.6} s, sampled loop spectral radius {:.6}",
            d.tau_vertices_s,
            d.horizon_s,
            d.sampled_loop_spectral_radius
        );
        "A_a + B_a K"
    } else {
        "A + B_rho K"
    };
    for (v, e) in gain.eigs.iter().enumerate() {
        let eigs: Vec<String> = e
            .iter()
            .map(|[re, im]| format!("{re:.4e}{im:+.4e}i"))
            .collect();
        let at = if gain.eigs.len() > 1 {
            format!(" at vertex {v}")
        } else {
            String::new()
        };
        outln!("eig({closed}){at}: {}", eigs.join(", "));
    }
    outln!(
        "max Re eig({closed}) = {:.6e} ({})",
        gain.closed_loop_max_real_eig,
        if gain.stable {
            "Hurwitz"
        } else {
            "NOT Hurwitz"
        }
    );
    let mut passed = gain.stable;
    if let Some(v) = check.certificate {
        outln!(
            "certificate: max eig(Omega) = {:.6e} (must be < -{:.1e}), min eig(H1) = {:.6e}, min eig(H2) = {:.6e}",
            v.omega_max_eig,
            v.omega_tolerance,
            v.H1_min_eig,
            v.H2_min_eig
        );
        passed &= v.passed;
    }
    outln!(
        "verification: {} ({elapsed:.2} s)",
        if passed { "passed" } else { "FAILED" }
    );
    if passed {
        Ok(())
    } else {
        Err(CliError::Failure(
            "verification failed: the gain does not satisfy Theorem 2".into(),
        ))
    }
}
