//! Exploration of the synthesis (figures in docs/synthesis.md):
//! `cargo run --release -p lmi-synth --example explore -- n lambda decay h1_min [feas,two,full,noscale,qdldl,nochordal,ipm,clarabel,verbose]`,
//! margin from the environment variable `LMI_MARGIN`; `ipm` forces the normal-equations method,
//! `clarabel` forces Clarabel (default: `SdpMethod::Auto`).
mod plant;
use lmi_synth::*;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).map_or(3, |s| s.parse().unwrap());
    let lambda: f64 = args.get(2).map_or(1e-5, |s| s.parse().unwrap());
    let decay: f64 = args.get(3).map_or(0.1, |s| s.parse().unwrap());
    let h1: f64 = args.get(4).map_or(1.0, |s| s.parse().unwrap());
    let mode = args.get(5).cloned().unwrap_or_default();
    let base = [9.58e4, 9.56e4, 9.58e4];
    let rb = [1.0, 0.8, 0.6];
    let m: Vec<f64> = (0..n).map(|i| base[i % 3]).collect();
    let rho: Vec<f64> = (0..n).map(|i| rb[i % 3]).collect();
    let (B, LB, v) = plant::plant(&m, &rho, 17.72);
    let mut o = SynthesisOptions {
        lambda: Some(lambda),
        ..Default::default()
    };
    o.objective = if mode.contains("feas") {
        Objective::Feasibility { lambda }
    } else if mode.contains("two") {
        Objective::TwoStage {
            decay_rate: decay,
            h1_min: h1,
        }
    } else {
        Objective::MinGain {
            decay_rate: decay,
            h1_min: h1,
        }
    };
    if mode.contains("full") {
        o.form = FormChoice::Full;
    }
    if mode.contains("noscale") {
        o.scaling = false;
    }
    if mode.contains("qdldl") {
        o.solver.linear_solver = lmi::LinearSolver::Qdldl;
    }
    if mode.contains("nochordal") {
        o.solver.chordal_decomposition = false;
    }
    if mode.contains("ipm") {
        o.solver.method = lmi::SdpMethod::NormalEquations;
    }
    if mode.contains("clarabel") {
        o.solver.method = lmi::SdpMethod::Clarabel;
    }
    if mode.contains("verbose") {
        o.solver.verbose = true;
    }
    if let Ok(m) = std::env::var("LMI_MARGIN") {
        o.margin = m.parse().unwrap();
    }
    let t = std::time::Instant::now();
    match synthesize(B.as_ref(), LB.as_ref(), &[v], &o) {
        Ok(s) => {
            println!(
                "status {} iters {} solve {:.3}s wall {:.3}s obj {:.6e} bound {:?}",
                s.status,
                s.iterations,
                s.solve_time_s,
                t.elapsed().as_secs_f64(),
                s.objective,
                s.gain_bound
            );
            println!(
                "omega max eig {:.3e} tol {:.1e} H1min {:.3e} H2min {:.3e} maxre {:.4}",
                s.verification.omega_max_eig,
                s.verification.omega_tolerance,
                s.verification.H1_min_eig,
                s.verification.H2_min_eig,
                s.closed_loop_max_real_eig
            );
            println!(
                "norm2(K) {:.4e}",
                s.K.to_faer().singular_values().unwrap()[0]
            );
            println!(
                "max|K| {:.10e} scaling s {:?} e {} t {:?} form {:?}",
                s.K.max_abs(),
                &s.scaling.s[..n.min(3)],
                s.scaling.e,
                &s.scaling.t,
                s.form
            );
            if n <= 3 {
                for r in s.K.rows() {
                    println!(
                        "  {:?}",
                        r.iter().map(|x| format!("{x:.4e}")).collect::<Vec<_>>()
                    );
                }
            }
            if n <= 3 {
                println!("eigs {:?}", s.closed_loop_eigs);
            }
        }
        Err(e) => println!("error: {e}  ({:.3}s)", t.elapsed().as_secs_f64()),
    }
}
