//! A primal–dual interior-point method for [`LmiProblem`] that solves each Newton system
//! through its normal equations (docs/synthesis.md#normal-equations).
//!
//! Same problem as Clarabel's, `min qᵀx s.t. s = b − A·x ∈ K`, K a product of PSD cones in
//! svec form; dual `max −bᵀz s.t. Aᵀz + q = 0, z ∈ K`. Clarabel factors the augmented KKT
//! system, in which every PSD cone of order d brings a dense (d(d+1)/2)² block, so one
//! iteration costs O(d⁶) for the largest cone. Here the cone blocks are eliminated
//! analytically (Nesterov–Todd scaling W, W·Z·W = S): what is factored is the Schur
//! complement M = Aᵀ·𝒲⁻¹·A, of the order of the number of unknowns, with
//! M_ij = Σ_cones trace(A_i W⁻¹ A_j W⁻¹). A_j is sparse (the LMIs of Theorem 2 are built
//! from sparse A, Bρ and identities), so M is formed in O(nnz·d²) and factored by one dense
//! Cholesky. The iteration is Mehrotra's predictor–corrector on the infeasible central path
//! (as in SDPT3 and CVXOPT), with separate primal and dual step lengths, and it stops on
//! Clarabel's own criteria (relative residuals and gap below `SolverOptions::tol`) or on a
//! gap relative to the objective ([`OBJECTIVE_GAP_REL`]).
//!
//! Everything here is sequential and in a fixed order, so the answer does not depend on the
//! thread count.

use super::problem::LmiProblem;
use super::solve::{LmiSolution, SolverOptions};
use super::svec::svec_index;
use clarabel::solver::SolverStatus;
use faer::linalg::solvers::Solve;
use faer::{Mat, Side};
use std::f64::consts::SQRT_2;

/// Besides Clarabel's test, the method also stops, `Solved`, when the residuals pass Clarabel's
/// test (below `tol`) and the duality gap is below this fraction of the objective:
/// |qᵀx + bᵀz| ≤ 2e-6·max(|qᵀx|, |bᵀz|).
///
/// Why: Clarabel's gap test (absolute or relative gap below `tol` = 1e-8, relative to
/// max(1, |objective|)) is an absolute test for objectives below 1, such as the scaled γ of
/// the min-gain LMI (≈ 0.018, so 1e-8 is 5.7e-7 of γ). The normal equations lose digits
/// near the optimum (they square the condition number of the scaling), and at n = 24 the
/// gap stalls at about 1e-6 of γ while the dual residual creeps up. 2e-6 of γ is 1e-6 of
/// the gain bound √γ; the measured effect on max|K| is in docs/synthesis.md#normal-equations.
pub const OBJECTIVE_GAP_REL: f64 = 2e-6;

/// Iterations without a 10 % reduction of the gap after which the method gives up
/// (`InsufficientProgress`; `synthesize` then asks Clarabel).
const STALL_ITERATIONS: u32 = 8;

/// The nonzero entries (p, q, v), p ≤ q, of one coefficient matrix A_j within a cone: v is the
/// matrix entry at (p, q) and at (q, p).
type Entries = Vec<(usize, usize, f64)>;

/// One PSD cone of the problem: its place in the stacked svec vector and its columns.
struct Cone {
    d: usize,
    off: usize,
    /// For every unknown with a coefficient in this cone: (unknown, entries (p, q, v)) with
    /// p ≤ q and v the matrix entry at (p, q) (and at (q, p)).
    cols: Vec<(usize, Entries)>,
}

/// The NT scaling of one cone: W = R·Rᵀ with Rᵀ·Z·R = R⁻¹·S·R⁻ᵀ = Λ (diagonal).
struct Scaling {
    r: Mat<f64>,
    /// R⁻ᵀ.
    rti: Mat<f64>,
    /// W⁻¹ = R⁻ᵀ·R⁻¹.
    winv: Mat<f64>,
    lambda: Vec<f64>,
}

/// Position (p, q), p ≤ q, of svec entry `r`.
fn svec_pos(r: usize) -> (usize, usize) {
    let mut c = 0;
    while (c + 1) * (c + 2) / 2 <= r {
        c += 1;
    }
    (r - c * (c + 1) / 2, c)
}

fn smat(x: &[f64], d: usize) -> Mat<f64> {
    Mat::from_fn(d, d, |i, j| {
        let (p, q) = if i <= j { (i, j) } else { (j, i) };
        let v = x[svec_index(p, q)];
        if p == q { v } else { v / SQRT_2 }
    })
}

fn svec_into(m: &Mat<f64>, out: &mut [f64]) {
    let d = m.nrows();
    for q in 0..d {
        for p in 0..=q {
            out[svec_index(p, q)] = if p == q {
                m[(p, p)]
            } else {
                (m[(p, q)] + m[(q, p)]) / SQRT_2
            };
        }
    }
}

fn inf_norm(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The problem's data in the form the iteration needs.
struct Data {
    n: usize,
    m: usize,
    cones: Vec<Cone>,
    /// (row in the stacked svec, unknown, value) of A.
    trip: Vec<(usize, usize, f64)>,
    b: Vec<f64>,
    q: Vec<f64>,
}

impl Data {
    fn new(p: &LmiProblem) -> Self {
        let mut cones = Vec::with_capacity(p.constraints.len());
        let mut trip = Vec::new();
        let mut b = Vec::new();
        for c in &p.constraints {
            let off = b.len();
            b.extend_from_slice(&c.b);
            // c.a is sorted by (unknown, row).
            let mut cols: Vec<(usize, Entries)> = Vec::new();
            for &(r, k, v) in &c.a {
                trip.push((off + r, k, v));
                let (pp, qq) = svec_pos(r);
                let v = if pp == qq { v } else { v / SQRT_2 };
                match cols.last_mut() {
                    Some((j, e)) if *j == k => e.push((pp, qq, v)),
                    _ => cols.push((k, vec![(pp, qq, v)])),
                }
            }
            cones.push(Cone {
                d: c.dim,
                off,
                cols,
            });
        }
        Self {
            n: p.n_scalars,
            m: b.len(),
            cones,
            trip,
            b,
            q: p.q.clone(),
        }
    }

    /// A·x.
    fn ax(&self, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; self.m];
        for &(r, k, v) in &self.trip {
            y[r] += v * x[k];
        }
        y
    }

    /// Aᵀ·y.
    fn aty(&self, y: &[f64]) -> Vec<f64> {
        let mut x = vec![0.0; self.n];
        for &(r, k, v) in &self.trip {
            x[k] += v * y[r];
        }
        x
    }

    fn cone_mats(&self, v: &[f64]) -> Vec<Mat<f64>> {
        self.cones
            .iter()
            .map(|c| smat(&v[c.off..c.off + c.d * (c.d + 1) / 2], c.d))
            .collect()
    }

    fn stack(&self, mats: &[Mat<f64>]) -> Vec<f64> {
        let mut out = vec![0.0; self.m];
        for (c, m) in self.cones.iter().zip(mats) {
            svec_into(m, &mut out[c.off..c.off + c.d * (c.d + 1) / 2]);
        }
        out
    }

    /// The lower triangle of M = Σ_cones Aᵀ·(W⁻¹ ⊗ W⁻¹)·A, W⁻¹ per cone.
    fn schur(&self, winv: &[Mat<f64>]) -> Mat<f64> {
        let mut M = Mat::<f64>::zeros(self.n, self.n);
        for (cone, w) in self.cones.iter().zip(winv) {
            let d = cone.d;
            let mut t = Mat::<f64>::zeros(d, d);
            for (jj, (j, ej)) in cone.cols.iter().enumerate() {
                // T = W⁻¹·A_j·W⁻¹ = Σ v·(w_p w_qᵀ + w_q w_pᵀ) (once for p = q).
                t.fill(0.0);
                for &(p, q, v) in ej {
                    for bcol in 0..d {
                        let wq = v * w[(bcol, q)];
                        let wp = v * w[(bcol, p)];
                        let col = t.col_mut(bcol).try_as_col_major_mut().expect("contiguous");
                        let col = col.as_slice_mut();
                        let wpc = w.col(p).try_as_col_major().expect("contiguous");
                        let wpc = wpc.as_slice();
                        if p == q {
                            for a in 0..d {
                                col[a] += wpc[a] * wq;
                            }
                        } else {
                            let wqc = w.col(q).try_as_col_major().expect("contiguous");
                            let wqc = wqc.as_slice();
                            for a in 0..d {
                                col[a] += wpc[a] * wq + wqc[a] * wp;
                            }
                        }
                    }
                }
                // M_ij += trace(A_i T) for i ≥ j.
                for (i, ei) in &cone.cols[jj..] {
                    let mut s = 0.0;
                    for &(p, q, v) in ei {
                        s += if p == q {
                            v * t[(p, p)]
                        } else {
                            2.0 * v * t[(p, q)]
                        };
                    }
                    M[(*i, *j)] += s;
                }
            }
        }
        M
    }
}

/// Cholesky factor L (S = L·Lᵀ) or None when S is not positive definite.
fn chol(s: &Mat<f64>) -> Option<Mat<f64>> {
    let llt = s.llt(Side::Lower).ok()?;
    Some(llt.L().to_owned())
}

/// S⁻¹ for S ≻ 0.
fn spd_inverse(s: &Mat<f64>) -> Option<Mat<f64>> {
    let llt = s.llt(Side::Lower).ok()?;
    Some(llt.solve(Mat::<f64>::identity(s.nrows(), s.nrows())))
}

fn nt_scaling(s: &Mat<f64>, z: &Mat<f64>) -> Option<Scaling> {
    let ls = chol(s)?;
    let lz = chol(z)?;
    let prod = lz.transpose() * &ls;
    let svd = prod.svd().ok()?;
    let d = s.nrows();
    let sv = svd.S().column_vector();
    let lambda: Vec<f64> = (0..d).map(|i| sv[i]).collect();
    if lambda.iter().any(|l| !(l.is_finite() && *l > 0.0)) {
        return None;
    }
    let u = svd.U();
    let v = svd.V();
    let r = Mat::from_fn(d, d, |i, j| {
        (0..d).map(|k| ls[(i, k)] * v[(k, j)]).sum::<f64>() / lambda[j].sqrt()
    });
    let rti = Mat::from_fn(d, d, |i, j| {
        (0..d).map(|k| lz[(i, k)] * u[(k, j)]).sum::<f64>() / lambda[j].sqrt()
    });
    let winv = &rti * rti.transpose();
    Some(Scaling {
        r,
        rti,
        winv,
        lambda,
    })
}

/// Largest α ≤ `cap` with Λ + α·D ⪰ 0 (D symmetric, Λ diagonal positive).
fn max_step(lambda: &[f64], dm: &Mat<f64>, cap: f64) -> Option<f64> {
    let d = lambda.len();
    let sc = Mat::from_fn(d, d, |i, j| {
        0.5 * (dm[(i, j)] + dm[(j, i)]) / (lambda[i] * lambda[j]).sqrt()
    });
    let ev = sc.self_adjoint_eigenvalues(Side::Lower).ok()?;
    let min = ev.iter().copied().fold(f64::INFINITY, f64::min);
    if !min.is_finite() {
        return None;
    }
    Some(if min < 0.0 { cap.min(-1.0 / min) } else { cap })
}

/// The factorised normal-equations matrix, equilibrated: D·M·D = L·Lᵀ with D = diag(M)^(−1/2).
///
/// The unknowns' diagonals in M span many orders of magnitude near the optimum; with the
/// equilibration a Cholesky that needs a regularisation gets one relative to each unknown's
/// own scale, not to the largest.
struct Normal {
    llt: faer::linalg::solvers::Llt<f64>,
    dscale: Vec<f64>,
}

impl Normal {
    fn new(lower: Mat<f64>) -> Option<Self> {
        let n = lower.nrows();
        let dscale: Vec<f64> = (0..n)
            .map(|i| {
                let d = lower[(i, i)];
                if d > 0.0 && d.is_finite() {
                    1.0 / d.sqrt()
                } else {
                    1.0
                }
            })
            .collect();
        let M = Mat::from_fn(n, n, |i, j| {
            let v = if i >= j { lower[(i, j)] } else { lower[(j, i)] };
            v * dscale[i] * dscale[j]
        });
        let mut reg = 0.0;
        for _ in 0..6 {
            let mut Mr = M.clone();
            for i in 0..n {
                Mr[(i, i)] += reg;
            }
            if let Ok(llt) = Mr.llt(Side::Lower) {
                return Some(Self { llt, dscale });
            }
            reg = if reg == 0.0 { 1e-14 } else { reg * 100.0 };
        }
        None
    }

    fn solve(&self, rhs: &[f64]) -> Vec<f64> {
        let n = rhs.len();
        let b = Mat::from_fn(n, 1, |i, _| rhs[i] * self.dscale[i]);
        let x = self.llt.solve(&b);
        (0..n).map(|i| x[(i, 0)] * self.dscale[i]).collect()
    }
}

/// One Newton direction.
struct Direction {
    dx: Vec<f64>,
    ds: Vec<f64>,
    dz: Vec<f64>,
}

/// Solves the Newton system for the complementarity right-hand side given as
/// U = W⁻¹(R·E·Rᵀ)W⁻¹... per cone, i.e. U = R⁻ᵀ·E·R⁻¹ with Δs̃ + Δz̃ = E in the NT
/// coordinates.
fn direction(
    data: &Data,
    sc: &[Scaling],
    normal: &Normal,
    rp: &[f64],
    rd: &[f64],
    u: &[Mat<f64>],
) -> Direction {
    // M Δx = −r_d − Aᵀ(U + W⁻¹ r_p W⁻¹).
    let rpm = data.cone_mats(rp);
    let uv: Vec<Mat<f64>> = sc
        .iter()
        .zip(u)
        .zip(&rpm)
        .map(|((s, u), rp)| u + &s.winv * rp * &s.winv)
        .collect();
    let atuv = data.aty(&data.stack(&uv));
    let rhs: Vec<f64> = (0..data.n).map(|k| -rd[k] - atuv[k]).collect();
    let dx = normal.solve(&rhs);
    // Δs = −r_p − AΔx, Δz = U − W⁻¹ Δs W⁻¹ (so that Aᵀ Δz = −r_d when Δx solves M exactly).
    let complete = |dx: &[f64]| {
        let adx = data.ax(dx);
        let ds: Vec<f64> = (0..data.m).map(|i| -rp[i] - adx[i]).collect();
        let dsm = data.cone_mats(&ds);
        let dzm: Vec<Mat<f64>> = sc
            .iter()
            .zip(u)
            .zip(&dsm)
            .map(|((s, u), ds)| u - &s.winv * ds * &s.winv)
            .collect();
        (ds, data.stack(&dzm))
    };
    let (ds, dz) = complete(&dx);
    Direction { dx, ds, dz }
}

/// Primal and dual step lengths to the boundary (capped at `cap`), per cone in NT coordinates.
fn steps(data: &Data, sc: &[Scaling], dir: &Direction, cap: f64) -> Option<(f64, f64)> {
    let dsm = data.cone_mats(&dir.ds);
    let dzm = data.cone_mats(&dir.dz);
    let (mut ap, mut ad) = (cap, cap);
    for ((s, ds), dz) in sc.iter().zip(&dsm).zip(&dzm) {
        let dst = s.rti.transpose() * ds * &s.rti;
        let dzt = s.r.transpose() * dz * &s.r;
        ap = max_step(&s.lambda, &dst, ap)?;
        ad = max_step(&s.lambda, &dzt, ad)?;
    }
    Some((ap, ad))
}

fn identity_stack(data: &Data, scale: f64) -> Vec<f64> {
    let mut v = vec![0.0; data.m];
    for c in &data.cones {
        for i in 0..c.d {
            v[c.off + svec_index(i, i)] = scale;
        }
    }
    v
}

/// Moves v into the interior of the cones (CVXOPT's rule): with α the smallest value
/// such that v + α·I ⪰ 0, v becomes v + (1 + α)·I when α ≥ 0 and stays as it is otherwise.
fn shift_to_interior(data: &Data, v: &mut [f64]) -> Option<()> {
    let mut worst = f64::NEG_INFINITY;
    for m in data.cone_mats(v) {
        let ev = m.self_adjoint_eigenvalues(Side::Lower).ok()?;
        let min = ev.iter().copied().fold(f64::INFINITY, f64::min);
        worst = worst.max(-min);
    }
    if !worst.is_finite() {
        return None;
    }
    if worst >= -1e-8 {
        let add = identity_stack(data, 1.0 + worst.max(0.0));
        for (x, a) in v.iter_mut().zip(add) {
            *x += a;
        }
    }
    Some(())
}

/// Solves `p` by the normal-equations interior-point method. The status is `Solved` when
/// Clarabel's criteria are met within `opts.max_iter` iterations, `MaxIterations` when not,
/// and `NumericalError` when a factorisation fails; the caller falls back to Clarabel then.
pub(crate) fn solve_normal(p: &LmiProblem, opts: &SolverOptions) -> LmiSolution {
    let clock = std::time::Instant::now();
    let data = Data::new(p);
    let fail = |status, iterations, x: Vec<f64>| LmiSolution {
        x,
        status,
        objective: f64::NAN,
        objective_dual: f64::NAN,
        iterations,
        solve_time_s: clock.elapsed().as_secs_f64(),
        r_prim: f64::NAN,
        r_dual: f64::NAN,
    };
    let n = data.n;
    // Starting point (CVXOPT's): x = argmin ‖A x − b‖, s = b − A x, z = argmin ‖z‖ with
    // Aᵀz + q = 0, both shifted into the cones' interiors.
    let ident: Vec<Mat<f64>> = data.cones.iter().map(|c| Mat::identity(c.d, c.d)).collect();
    let Some(normal0) = Normal::new(data.schur(&ident)) else {
        return fail(SolverStatus::NumericalError, 0, vec![0.0; n]);
    };
    let mut x = normal0.solve(&data.aty(&data.b));
    let ax = data.ax(&x);
    let mut s: Vec<f64> = (0..data.m).map(|i| data.b[i] - ax[i]).collect();
    let y = normal0.solve(&data.q);
    let mut z: Vec<f64> = data.ax(&y).iter().map(|v| -v).collect();
    if shift_to_interior(&data, &mut s).is_none() || shift_to_interior(&data, &mut z).is_none() {
        return fail(SolverStatus::NumericalError, 0, x);
    }
    let nu: f64 = data.cones.iter().map(|c| c.d as f64).sum();
    let (normb, normq) = (inf_norm(&data.b), inf_norm(&data.q));
    let tol = opts.tol;
    let (mut best_gap, mut best_it) = (f64::INFINITY, 0);
    for it in 0..=opts.max_iter {
        let ax = data.ax(&x);
        let rp: Vec<f64> = (0..data.m).map(|i| ax[i] + s[i] - data.b[i]).collect();
        let mut atz = data.aty(&z);
        // Near the optimum W⁻¹ spans many orders of magnitude and Δz = U − W⁻¹ΔsW⁻¹ is a
        // difference of large terms, so Aᵀz + q drifts away from zero step after step. The
        // Euclidean projection of z onto {Aᵀz + q = 0} (with the well-conditioned AᵀA
        // factorised at the start) removes the drift; it is taken whenever it leaves z in
        // the interior of the cones (else half or a quarter of it), so that z stays a strictly feasible dual point.
        if it > 0 {
            let rd: Vec<f64> = (0..n).map(|k| -atz[k] - data.q[k]).collect();
            let corr = data.ax(&normal0.solve(&rd));
            for t in [1.0, 0.5, 0.25] {
                let zc: Vec<f64> = z.iter().zip(&corr).map(|(z, c)| z + t * c).collect();
                if data
                    .cone_mats(&zc)
                    .iter()
                    .all(|m| m.llt(Side::Lower).is_ok())
                {
                    z = zc;
                    atz = data.aty(&z);
                    break;
                }
            }
        }
        let rd: Vec<f64> = (0..n).map(|k| atz[k] + data.q[k]).collect();
        let pcost = dot(&data.q, &x);
        let dcost = -dot(&data.b, &z);
        let (nx, ns, nz) = (inf_norm(&x), inf_norm(&s), inf_norm(&z));
        let res_p = inf_norm(&rp) / 1f64.max(normb + nx + ns);
        let res_d = inf_norm(&rd) / 1f64.max(normq + nx + nz);
        let gap_abs = (pcost - dcost).abs();
        let gap_rel = gap_abs / 1f64.max(pcost.abs().min(dcost.abs()));
        if opts.verbose {
            eprintln!(
                "ipm {it:3}  pcost {pcost:+.8e}  dcost {dcost:+.8e}  gap {gap_abs:.2e}  pres {res_p:.2e}  dres {res_d:.2e}  {:.3} s",
                clock.elapsed().as_secs_f64()
            );
        }
        // Clarabel's test, or the gap relative to the objective itself (see OBJECTIVE_GAP_REL).
        let gap_obj = (pcost - dcost) / pcost.abs().max(dcost.abs());
        let gap_ok = gap_abs < tol || gap_rel < tol || (gap_obj.abs() <= OBJECTIVE_GAP_REL);
        if gap_ok && res_p < tol && res_d < tol {
            return LmiSolution {
                x,
                status: SolverStatus::Solved,
                objective: pcost,
                objective_dual: dcost,
                iterations: it,
                solve_time_s: clock.elapsed().as_secs_f64(),
                r_prim: res_p,
                r_dual: res_d,
            };
        }
        if it == opts.max_iter
            || !(pcost.is_finite() && dcost.is_finite() && res_p.is_finite() && res_d.is_finite())
        {
            break;
        }
        if gap_abs < 0.9 * best_gap {
            (best_gap, best_it) = (gap_abs, it);
        } else if it >= best_it + STALL_ITERATIONS {
            return fail(SolverStatus::InsufficientProgress, it, x);
        }
        let sm = data.cone_mats(&s);
        let zm = data.cone_mats(&z);
        let Some(sc) = sm
            .iter()
            .zip(&zm)
            .map(|(s, z)| nt_scaling(s, z))
            .collect::<Option<Vec<_>>>()
        else {
            return fail(SolverStatus::NumericalError, it, x);
        };
        let mu = dot(&s, &z) / nu;
        let winv: Vec<Mat<f64>> = sc.iter().map(|s| s.winv.clone()).collect();
        let Some(normal) = Normal::new(data.schur(&winv)) else {
            return fail(SolverStatus::NumericalError, it, x);
        };
        // Predictor: Δs̃ + Δz̃ = −Λ, i.e. U = R⁻ᵀ(−Λ)R⁻¹ = −Z. U is formed from Z and S
        // themselves, not through R: near the optimum R is ill-conditioned and the product
        // would lose the digits that the last iterations need.
        let u_aff: Vec<Mat<f64>> = zm.iter().map(|z| -z).collect();
        let aff = direction(&data, &sc, &normal, &rp, &rd, &u_aff);
        let Some((ap, ad)) = steps(&data, &sc, &aff, 1.0) else {
            return fail(SolverStatus::NumericalError, it, x);
        };
        let mut gap_aff = 0.0;
        for i in 0..data.m {
            gap_aff += (s[i] + ap * aff.ds[i]) * (z[i] + ad * aff.dz[i]);
        }
        let sigma = (gap_aff / (mu * nu)).clamp(0.0, 1.0).powi(3);
        // Corrector: Λ∘(Δs̃ + Δz̃) = σμI − Λ² − Δs̃ₐ∘Δz̃ₐ, so E = −Λ + σμΛ⁻¹ − Λ⁻¹⋄(Δs̃ₐ∘Δz̃ₐ)
        // and U = −Z + σμ·S⁻¹ − R⁻ᵀ(Λ⁻¹⋄(Δs̃ₐ∘Δz̃ₐ))R⁻¹ (only the small last term goes through R).
        let dsm = data.cone_mats(&aff.ds);
        let dzm = data.cone_mats(&aff.dz);
        let mut u_cor = Vec::with_capacity(sc.len());
        for (((s, ds), dz), (zk, sk)) in sc.iter().zip(&dsm).zip(&dzm).zip(zm.iter().zip(&sm)) {
            let dst = s.rti.transpose() * ds * &s.rti;
            let dzt = s.r.transpose() * dz * &s.r;
            let prod = &dst * &dzt;
            let l = &s.lambda;
            let d = l.len();
            let c = Mat::from_fn(d, d, |i, j| (prod[(i, j)] + prod[(j, i)]) / (l[i] + l[j]));
            let Some(sinv) = spd_inverse(sk) else {
                return fail(SolverStatus::NumericalError, it, x);
            };
            u_cor.push(-zk + sinv * faer::Scale(sigma * mu) - &s.rti * c * s.rti.transpose());
        }
        let dir = direction(&data, &sc, &normal, &rp, &rd, &u_cor);
        let Some((ap, ad)) = steps(&data, &sc, &dir, f64::INFINITY) else {
            return fail(SolverStatus::NumericalError, it, x);
        };
        let eta = 0.9 + 0.09 * ap.min(ad).min(1.0);
        let (ap, ad) = ((eta * ap).min(1.0), (eta * ad).min(1.0));
        for k in 0..n {
            x[k] += ap * dir.dx[k];
        }
        for i in 0..data.m {
            s[i] += ap * dir.ds[i];
            z[i] += ad * dir.dz[i];
        }
    }
    fail(SolverStatus::MaxIterations, opts.max_iter, x)
}
