//! `cargo xtask synth SCENARIO [--json]`: the controller gain K of Theorem 2 (or `synthesis.K`
//! as given), its status and its f64 verification.

use crate::error::CliError;
use crate::print;
use lmi_synth::PlantVertex;
use sim_runner::runner::certificate_data;
use std::path::PathBuf;
use train_model::TrainModel;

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
        2 * n,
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
    let model = TrainModel::new(&s.train, &s.track, &s.rho())
        .map_err(|e| CliError::Input(e.to_string()))?;
    let em = model.error_model(syn.v_star_mps);
    let vertex = PlantVertex {
        A: em.A.clone(),
        B_rho: em.B_rho(&syn.rho_hat),
    };
    let K = syn.K.to_faer();
    let gain = lmi_synth::verify(std::slice::from_ref(&vertex), K.as_ref())
        .map_err(|e| CliError::Failure(format!("verification: {e}")))?;
    let eigs: Vec<String> = gain.eigs[0]
        .iter()
        .map(|[re, im]| format!("{re:.4e}{im:+.4e}i"))
        .collect();
    outln!("eig(A + B_rho K): {}", eigs.join(", "));
    outln!(
        "max Re eig(A + B_rho K) = {:.6e} ({})",
        gain.closed_loop_max_real_eig,
        if gain.stable {
            "Hurwitz"
        } else {
            "NOT Hurwitz"
        }
    );
    let mut passed = gain.stable;
    if let (Some(H1), Some(H2), Some(H3), Some(lambda)) = (&syn.H1, &syn.H2, &syn.H3, syn.lambda) {
        let data = certificate_data(&s, &em, vertex, lambda);
        let v =
            lmi_synth::verify_certificate(&data, &H1.to_faer(), &H2.to_faer(), &H3.to_faer(), &K)
                .map_err(|e| CliError::Failure(format!("verification: {e}")))?;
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
