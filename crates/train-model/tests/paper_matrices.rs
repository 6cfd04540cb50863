//! A, B, Bρ of the paper case (docs/model.md#error-model, docs/reproduction.md#paper-case) against numbers worked out by hand.

use crate::common;
use common::*;
use train_model::TrainModel;

fn close(got: f64, want: f64) -> bool {
    (got - want).abs() <= 1e-12 * want.abs().max(1e-300) || got == want
}

#[test]
fn paper_error_model_entry_by_entry() {
    let model = TrainModel::new(&paper_train(), &paper_track(), &PAPER_RHO).unwrap();
    // v* = v_c of the paper trapezoid: (aT − √((aT)² − 4aD))/2 with a = 0.8, T = 150, D = 2265.3
    //    = (120 − √(14400 − 7248.96))/2 = (120 − √7151.04)/2 = (120 − 84.563822...)/2
    //    = 17.718088974125116 m/s.
    let v_star = 17.718088974125116;
    let em = model.error_model(v_star);
    assert_eq!((em.A.nrows(), em.A.ncols()), (6, 6));
    assert_eq!((em.B.nrows(), em.B.ncols()), (6, 3));
    assert_eq!(em.n(), 3);

    // M = 95800 + 95600 + 95800 = 287200 kg, κ = 80000 N/m, b = 0.0622, c = 0.00187.
    // A21 = −κ M⁻¹ T, T = [[1, −1, 0], [−1, 2, −1], [0, −1, 1]]:
    //   row 1: −κ/m1 = −80000/95800 = −0.8350730688935282, +κ/m1 = 0.8350730688935282, 0
    //   row 2: +κ/m2 = 80000/95600 = 0.8368200836820083, −2κ/m2 = −1.6736401673640167, +κ/m2
    //   row 3: 0, +κ/m3 = 0.8350730688935282, −κ/m3 = −0.8350730688935282
    // A22 = −diag(b + 2·M·c·v*/m1, b, b):
    //   2·287200·0.00187·17.718088974125116/95800 = 0.19865861663464573
    //   → A22[0][0] = −(0.0622 + 0.19865861663464573) = −0.2608586166346457; A22[1][1] = A22[2][2] = −0.0622
    let k1 = 0.8350730688935282;
    let k2 = 0.8368200836820083;
    #[rustfmt::skip]
    let want_a = [
        [0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        [-k1, k1, 0.0, -0.2608586166346457, 0.0, 0.0],
        [k2, -1.6736401673640167, k2, 0.0, -0.0622, 0.0],
        [0.0, k1, -k1, 0.0, 0.0, -0.0622],
    ];
    for i in 0..6 {
        for j in 0..6 {
            assert!(
                close(em.A[(i, j)], want_a[i][j]),
                "A[{i}][{j}] = {}, hand value {}",
                em.A[(i, j)],
                want_a[i][j]
            );
        }
    }
    // B = [[0], [diag(1/m_i)]]: 1/95800 = 1.0438413361169103e-5, 1/95600 = 1.0460251046025105e-5.
    let inv = [
        1.0438413361169103e-5,
        1.0460251046025105e-5,
        1.0438413361169103e-5,
    ];
    for i in 0..6 {
        for j in 0..3 {
            let want = if i == 3 + j { inv[j] } else { 0.0 };
            assert!(
                close(em.B[(i, j)], want),
                "B[{i}][{j}] = {}, hand value {want}",
                em.B[(i, j)]
            );
        }
    }
    // Bρ = B·diag(1, 0.8, 0.6): 0.8/95600 = 8.368200836820084e-6, 0.6/95800 = 6.263048016701462e-6.
    let b_rho = em.B_rho(&PAPER_RHO);
    let want_rho = [
        1.0438413361169103e-5,
        8.368200836820084e-6,
        6.263048016701462e-6,
    ];
    for i in 0..6 {
        for j in 0..3 {
            let want = if i == 3 + j { want_rho[j] } else { 0.0 };
            assert!(
                close(b_rho[(i, j)], want),
                "Bρ[{i}][{j}] = {}, hand value {want}",
                b_rho[(i, j)]
            );
        }
    }
}

#[test]
fn paper_feedforward_by_hand() {
    let model = TrainModel::new(&paper_train(), &paper_track(), &PAPER_RHO).unwrap();
    let mut u_e = [0.0; 3];
    // v_r = 10, a_r = 0.5:
    // u_e1 = 95800·2.031 + 95800·0.0622·10 + 287200·0.00187·100 + 95800·0.5
    //      = 194569.8 + 59587.6 + 53706.4 + 47900 = 355763.8 N
    // u_e2 = 95600·(2.031 + 0.622 + 0.5) = 95600·3.153 = 301426.8 N
    // u_e3 = 95800·3.153 = 302057.4 N
    model.feedforward(10.0, 0.5, true, &mut u_e);
    let want = [355_763.8, 301_426.8, 302_057.4];
    for i in 0..3 {
        assert!(
            (u_e[i] - want[i]).abs() < 1e-8,
            "u_e[{i}] = {}, hand {}",
            u_e[i],
            want[i]
        );
    }
    // Without the acceleration term (paper eq. 9): subtract m_i·0.5.
    model.feedforward(10.0, 0.5, false, &mut u_e);
    let want = [307_863.8, 253_626.8, 254_157.4];
    for i in 0..3 {
        assert!(
            (u_e[i] - want[i]).abs() < 1e-8,
            "u_e[{i}] = {}, hand {}",
            u_e[i],
            want[i]
        );
    }
}
