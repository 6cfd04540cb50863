//! The drive-aware synthesis (docs/synthesis.md#drive-aware) on metro-b6's design model
//! (scenarios/metro-b6.json: three 64.765 t units, drive lag 0.3 s, dead time 0.1 s, 20 ms
//! controller with one sample of delay), built as the simulator builds it: the train-model
//! error model at the profile's cruise speed, ρ̂ = 1, L = 3·10⁴·[0, I].

use faer::Mat;
use lmi_synth::drive::{augment, drive_vertices, synthesize_drive, tau_box};
use lmi_synth::predictor::{DrivePredictor, SampledDrive, delay_free_radius, sampled_loop};
use lmi_synth::*;
use train_model::{JerkLimited, TrackParams, TrainModel, TrainParams};

const PERIOD: f64 = 0.02;
const DEAD_TIME: f64 = 0.1;
const DELAY_SAMPLES: usize = 1;

/// (B, LB, the design vertex (A(v*), Bρ̂)) of metro-b6.
fn metro_b6() -> (Mat<f64>, Mat<f64>, PlantVertex) {
    let train: TrainParams = serde_json::from_value(serde_json::json!({
        "masses_kg": [64765, 64765, 64765], "davis_a": 0.0199038, "davis_b": 0.002194416,
        "davis_c": 0.000229503456, "coupler_stiffness": 80000, "spacing_m": 39.0, "g": 9.8
    }))
    .unwrap();
    let track: TrackParams = serde_json::from_value(serde_json::json!({
        "curve_length_m": 1000, "curve_angle_rad": 2.0943951, "slope_rad": 0.0087266,
        "tunnel_length_m": 5000
    }))
    .unwrap();
    let rho = [1.0; 3];
    let model = TrainModel::new(&train, &track, &rho).unwrap();
    let v_star = JerkLimited::new(1480.0, 120.0, 0.7, 0.5)
        .unwrap()
        .cruise_speed();
    let em = model.error_model(v_star);
    let LB = Mat::from_fn(3, 3, |i, j| if i == j { 3e4 / 64765.0 } else { 0.0 });
    let v = PlantVertex {
        A: em.A.clone(),
        B_rho: em.B_rho(&rho),
    };
    (em.B.clone(), LB, v)
}

fn nominal_gain() -> (Mat<f64>, Synthesis) {
    let (B, LB, v) = metro_b6();
    let vertices = drive_vertices(&[v], &[vec![0.3; 3]], 16).unwrap();
    let s = synthesize_drive(
        B.as_ref(),
        LB.as_ref(),
        &vertices,
        &SynthesisOptions::default(),
    )
    .unwrap();
    (s.K.to_faer(), s)
}

#[test]
fn nominal_design_is_feasible_verified_and_the_sampled_loop_is_stable() {
    let (B, LB, v) = metro_b6();
    let (K, s) = nominal_gain();
    assert_eq!((K.nrows(), K.ncols()), (3, 9));
    assert!(s.verification.passed);
    // The default objective's decay rate α = 1/s holds for the lagged loop.
    assert!(
        s.closed_loop_max_real_eig < -1.0,
        "{}",
        s.closed_loop_max_real_eig
    );
    // The certificate re-checks on the augmented data, independently of the solve.
    let a = augment(&v, &[0.3; 3]).unwrap();
    let data =
        drive::drive_theorem2_data(B.as_ref(), LB.as_ref(), std::slice::from_ref(&a), s.lambda);
    let H = |m: &Option<Matrix>| m.as_ref().unwrap().to_faer();
    let f = drive::force_scale(B.as_ref());
    assert_eq!(f, vec![65536.0; 3]); // 2^16 ≈ 64 765 kg
    let Kbar = Mat::from_fn(3, 9, |i, j| K[(i, j)] * if j < 6 { 1.0 } else { f[j - 6] });
    let ver = verify_certificate(&data, &H(&s.H1), &H(&s.H2), &H(&s.H3), &Kbar).unwrap();
    assert!(ver.passed && ver.omega_max_eig < 0.0, "{ver:?}");

    // Sampled at 20 ms with Δ = 0.1 s + 1 sample: the predictor makes the loop the
    // delay-free sampled one, and the full loop (plant, model, history) is stable.
    let pred = DrivePredictor::new(&a, PERIOD, DEAD_TIME, DELAY_SAMPLES).unwrap();
    assert_eq!(pred.delay_samples(), 6);
    let r0 = delay_free_radius(&pred.model, K.as_ref()).unwrap();
    let law = pred.law(K.as_ref());
    let full = sampled_loop(&pred.model, &pred.model, &law).unwrap();
    assert!(r0 < 1.0, "delay-free radius {r0}");
    // Exact model: the full loop's spectrum is Φ + ΓK's, the lag's own modes e^{−T/τ} (the
    // plant and the model drive start from the same commands) and zeros.
    assert!(
        (full.spectral_radius - r0.max((-PERIOD / 0.3f64).exp())).abs() < 1e-6,
        "{} vs {r0}",
        full.spectral_radius
    );
    // Without the predictor (K on the state now, the commands in transit ignored) the
    // same gain meets a state 0.12 s old: compare the stability margins.
    let naive = predictor::PredictiveLaw {
        K_z: K.clone(),
        K_past: vec![Mat::zeros(3, 3); 7],
    };
    let no_pred = sampled_loop(&pred.model, &pred.model, &naive).unwrap();
    eprintln!(
        "metro-b6 nominal: max Re eig (continuous) {:.4}, ρ(Φ+ΓK) = {r0:.6}, \
         full loop {:.6}, without predictor {:.6}; K = {:?}",
        s.closed_loop_max_real_eig, full.spectral_radius, no_pred.spectral_radius, K
    );
}

#[test]
fn robust_over_tau_from_0_1_to_0_6_s() {
    let (B, LB, v) = metro_b6();
    // One time constant shared by the three units (two vertices) and each unit on its own
    // (2³ = 8 vertices).
    for taus in [
        vec![vec![0.1; 3], vec![0.6; 3]],
        tau_box(&[0.1; 3], &[0.6; 3]).unwrap(),
    ] {
        let vertices = drive_vertices(std::slice::from_ref(&v), &taus, 64).unwrap();
        // The default decay rate of 1/s over the whole interval stalls (Clarabel: AlmostSolved,
        // measured); half of it solves.
        let opts = SynthesisOptions {
            objective: Objective::MinGain {
                decay_rate: 0.5,
                h1_min: 1e-3,
            },
            ..SynthesisOptions::default()
        };
        let s = synthesize_drive(B.as_ref(), LB.as_ref(), &vertices, &opts).unwrap();
        assert!(s.verification.passed);
        assert_eq!(s.n_vertices, taus.len());
        let K = s.K.to_faer();
        // Inside the box too (τ = 0.3 s and a mixed corner), by convexity in 1/τ.
        for t in [[0.3; 3], [0.1, 0.6, 0.2]] {
            let g = verify(&[augment(&v, &t).unwrap()], K.as_ref()).unwrap();
            assert!(g.closed_loop_max_real_eig < -0.5, "τ = {t:?}: {g:?}");
        }
        // Sampled, with the predictor at the design's τ̂ = 0.3 s and the plant's drive
        // at either end of the interval and at each dead time of the mis-modelled cases.
        let design = augment(&v, &[0.3; 3]).unwrap();
        let pred = DrivePredictor::new(&design, PERIOD, DEAD_TIME, DELAY_SAMPLES).unwrap();
        let law = pred.law(K.as_ref());
        let mut radii = Vec::new();
        for tau_p in [0.1, 0.3, 0.6] {
            for l_p in [0.05, 0.1, 0.2] {
                let plant = SampledDrive::new(
                    &augment(&v, &[tau_p; 3]).unwrap(),
                    PERIOD,
                    l_p,
                    DELAY_SAMPLES,
                )
                .unwrap();
                let r = sampled_loop(&plant, &pred.model, &law)
                    .unwrap()
                    .spectral_radius;
                radii.push((tau_p, l_p, r));
            }
        }
        eprintln!("{} τ vertices: sampled-loop radii {radii:?}", taus.len());
        for &(tau_p, l_p, r) in &radii {
            assert!(r < 1.0, "plant τ = {tau_p}, L = {l_p}: spectral radius {r}");
        }
    }
}

#[test]
fn a_sign_that_no_common_gain_can_serve_is_infeasible() {
    // One unit, ẍ = ±F/m, τ̂·Ḟ = u − F. The closed loop's characteristic polynomial is
    // τ̂s³ + (1 − k_F)s² ∓ (k_v/m)s ∓ k_x/m: Hurwitz needs −k_v > 0 for one sign and k_v > 0
    // for the other, so no K stabilises both vertices and Theorem 2 (which certifies
    // Re eig(A_a + B_a K) < 0 at every vertex) must be infeasible.
    let m = 1000.0;
    let A = Mat::from_fn(2, 2, |i, j| if (i, j) == (0, 1) { 1.0 } else { 0.0 });
    let B = Mat::from_fn(2, 1, |i, _| if i == 1 { 1.0 / m } else { 0.0 });
    let plus = PlantVertex {
        A: A.clone(),
        B_rho: B.clone(),
    };
    let minus = PlantVertex {
        A: A.clone(),
        B_rho: -&B,
    };
    let vertices = drive_vertices(&[plus, minus], &[vec![0.3]], 16).unwrap();
    let LB = Mat::from_fn(1, 1, |_, _| 3e4 / m);
    let e = synthesize_drive(
        B.as_ref(),
        LB.as_ref(),
        &vertices,
        &SynthesisOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(e, SynthError::Infeasible { .. }), "{e}");
}

#[test]
fn bad_input_names_the_field() {
    let (B, LB, v) = metro_b6();
    let field = |e: SynthError| match e {
        SynthError::InvalidInput { field, .. } => field,
        other => panic!("{other}"),
    };
    assert_eq!(field(augment(&v, &[0.3, 0.0, 0.3]).unwrap_err()), "tau[1]");
    assert_eq!(field(augment(&v, &[0.3]).unwrap_err()), "tau");
    assert_eq!(
        field(tau_box(&[0.6; 3], &[0.1; 3]).unwrap_err()),
        "tau_lo[0]"
    );
    assert!(matches!(
        drive_vertices(
            std::slice::from_ref(&v),
            &tau_box(&[0.1; 3], &[0.6; 3]).unwrap(),
            4
        ),
        Err(SynthError::TooManyVertices { count: 8, limit: 4 })
    ));
    // Unaugmented vertices are not the augmented model.
    let e = synthesize_drive(B.as_ref(), LB.as_ref(), &[v], &SynthesisOptions::default());
    assert_eq!(field(e.unwrap_err()), "vertices[0].A");
    assert_eq!(
        field(predictor::split_dead_time(0.02, -0.1, 1).unwrap_err()),
        "dead_time_s"
    );
    assert_eq!(predictor::split_dead_time(0.02, 0.1, 1).unwrap(), (6, 0.0));
}

#[test]
fn predictor_is_the_model_propagated_over_the_dead_time() {
    // Propagate the sampled model step by step with known past commands and compare with the
    // predictor's closed form, on and off the sample grid (Δ = 0.1 s + 1 sample, and
    // 0.013 s without controller delay).
    let (_, _, v) = metro_b6();
    let a = augment(&v, &[0.3, 0.25, 0.4]).unwrap();
    for (l, d) in [(DEAD_TIME, DELAY_SAMPLES), (0.013, 0)] {
        let p = DrivePredictor::new(&a, PERIOD, l, d).unwrap();
        let q = p.delay_samples();
        let r = p.model.fraction_s;
        // ũ[k−j] for j = 1..=q+1.
        let past: Vec<Vec<f64>> = (1..=q + 1)
            .map(|j| (0..3).map(|i| 1e4 * ((j * 3 + i) as f64).sin()).collect())
            .collect();
        let z0: Vec<f64> = (0..9)
            .map(|i| [0.1, -0.2, 0.05, 0.3, -0.1, 0.2, 1e4, -2e4, 5e3][i])
            .collect();
        let mut zp = vec![0.0; 9];
        p.predict(&z0, |j| &past[j - 1][..], &mut zp);
        // Reference: first r with ũ[k−q−1], then whole periods with ũ[k−q], …, ũ[k−1].
        let mul = |M: &Mat<f64>, x: &[f64]| -> Vec<f64> {
            (0..M.nrows())
                .map(|i| (0..M.ncols()).map(|c| M[(i, c)] * x[c]).sum())
                .collect()
        };
        let add = |x: Vec<f64>, y: Vec<f64>| -> Vec<f64> {
            x.iter().zip(&y).map(|(a, b)| a + b).collect()
        };
        let mut z = z0.clone();
        if r > 0.0 {
            let e = expm(&(&a.A * faer::Scale(r)));
            let s = SampledDrive::new(&a, r, 0.0, 0).unwrap();
            z = add(mul(&e, &z), mul(&s.Gamma, &past[q]));
        }
        for j in (1..=q).rev() {
            z = add(mul(&p.model.Phi, &z), mul(&p.model.Gamma, &past[j - 1]));
        }
        for i in 0..9 {
            let scale = if i < 6 { 1.0 } else { 1e4 };
            assert!(
                (z[i] - zp[i]).abs() < 1e-10 * scale,
                "L̂ = {l}: state {i}: {} vs {}",
                zp[i],
                z[i]
            );
        }
    }
}
