//! `cargo xtask model SCENARIO [--json]`: the linear design model of docs/model.md#error-model (n, masses, v*, A, B,
//! Bρ̂, L·B).

use crate::error::CliError;
use crate::print;
use faer::Mat;
use serde_json::json;
use std::path::PathBuf;
use train_model::{Profile, TrainModel};

/// Arguments of `model`.
#[derive(clap::Args, Debug)]
pub struct ModelArgs {
    /// The scenario file (JSON).
    pub scenario: PathBuf,
    /// Print JSON (matrices as arrays of rows) instead of text.
    #[arg(long)]
    pub json: bool,
}

/// `cargo xtask model`.
pub fn main(args: ModelArgs) -> Result<(), CliError> {
    let s = super::load_scenario(&args.scenario)?;
    let n = s.n();
    let rho = s.rho();
    let model =
        TrainModel::new(&s.train, &s.track, &rho).map_err(|e| CliError::Input(e.to_string()))?;
    let profile = Profile::from_params(&s.profile).map_err(|e| CliError::Input(e.to_string()))?;
    let v_star = s.synthesis.v_star_mps.unwrap_or(profile.cruise_speed());
    let em = model.error_model(v_star);
    let rho_hat: Vec<f64> = if s.faults.controller_knows {
        rho.clone()
    } else {
        vec![1.0; n]
    };
    let B_rho = em.B_rho(&rho_hat);
    // L = l_b·[0_n, I_n] (docs/reproduction.md#paper-case), so L·B = l_b·M⁻¹.
    let L = Mat::from_fn(
        n,
        2 * n,
        |i, j| if j == n + i { s.observer.l_b } else { 0.0 },
    );
    let LB = &L * &em.B;
    if args.json {
        let v = json!({
            "scenario": s.name, "n": n, "masses_kg": model.masses(), "total_mass_kg": model.total_mass(),
            "v_star_mps": v_star, "rho": rho, "rho_hat": rho_hat,
            "A": print::json_rows(em.A.as_ref()), "B": print::json_rows(em.B.as_ref()),
            "B_rho": print::json_rows(B_rho.as_ref()), "L": print::json_rows(L.as_ref()), "LB": print::json_rows(LB.as_ref()),
        });
        outln!(
            "{}",
            serde_json::to_string_pretty(&v).expect("JSON of numbers")
        );
        return Ok(());
    }
    outln!(
        "design model of scenario {:?} (docs/model.md#error-model): dX/dt = A X + B w + B d",
        s.name
    );
    outln!(
        "n = {n} units, masses [kg] = {}, M = {:.6e} kg",
        print::vector(model.masses()),
        model.total_mass()
    );
    outln!(
        "v* = {v_star:.6} m/s ({}), rho = {}, rho_hat = {}",
        if s.synthesis.v_star_mps.is_some() {
            "synthesis.v_star_mps"
        } else {
            "the profile's cruise speed"
        },
        print::vector(&rho),
        print::vector(&rho_hat)
    );
    outln!(
        "A ({0}x{0}):\n{1}",
        2 * n,
        print::matrix(em.A.as_ref(), "  ")
    );
    outln!("B ({}x{n}):\n{}", 2 * n, print::matrix(em.B.as_ref(), "  "));
    outln!(
        "B_rho = B diag(rho_hat) ({}x{n}):\n{}",
        2 * n,
        print::matrix(B_rho.as_ref(), "  ")
    );
    outln!(
        "L = l_b [0, I], l_b = {} ; L B ({n}x{n}):\n{}",
        s.observer.l_b,
        print::matrix(LB.as_ref(), "  ")
    );
    Ok(())
}
