//! Opt-in traces of a run: every `stride`-th grid sample, kept in memory column by column and
//! written as one long CSV (one row per strategy and sample).
//!
//! Nothing is recorded unless a [`TraceRecorder`] is passed to `Prepared::run`. A sampled run
//! can also record its controller's signals at every controller sample
//! ([`TraceRecorder::with_controller_samples`]): what it measured and what it sent, the inputs
//! and outputs of the exported controller (docs/fmu.md#the-test).

use std::io::Write;

/// One recorded run. Per-unit signals are stored sample-major: entry `k * n + i` is unit i at
/// sample k.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Trace {
    /// Strategy name (`tdobc`, `idobc_oracle`, `idobc_causal`).
    pub strategy: String,
    /// Number of units.
    pub n: usize,
    /// Sample times \[s\].
    pub t: Vec<f64>,
    /// Target position x_r \[m\].
    pub x_r: Vec<f64>,
    /// Target speed v_r \[m/s\].
    pub v_r: Vec<f64>,
    /// Position errors x̃_i \[m\].
    pub x_err: Vec<f64>,
    /// Speed errors ṽ_i \[m/s\].
    pub v_err: Vec<f64>,
    /// Lumped disturbance d_i (truth of docs/closed-loop.md#true-disturbance) \[N\].
    pub d: Vec<f64>,
    /// Estimate d̂_i \[N\].
    pub d_hat: Vec<f64>,
    /// Command u_i \[N\].
    pub u: Vec<f64>,
    /// External force O_i(t) \[N\].
    pub o: Vec<f64>,
    /// The command the drive receives (after the limiter and the controller's delay) \[N\];
    /// sampled runs only (empty otherwise; `u` is then the force applied).
    pub command: Vec<f64>,
    /// The force the controller models its drive to apply, F̂ \[N\]; sampled runs whose
    /// observer uses a `controller.drive_model` only (empty otherwise).
    pub f_model: Vec<f64>,
    /// The controller's signals at each of its samples, when asked for
    /// ([`TraceRecorder::with_controller_samples`]) and the run is sampled.
    pub controller: Option<ControllerSamples>,
}

/// A sampled controller's signals at every sample t_k (not thinned by the stride).
/// Per-unit signals are sample-major, as in [`Trace`].
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ControllerSamples {
    /// Sample times t_k \[s\].
    pub t: Vec<f64>,
    /// Measured absolute positions x_m,i \[m\] (the sensors' output).
    pub x_m: Vec<f64>,
    /// Measured speeds v_m,i \[m/s\].
    pub v_m: Vec<f64>,
    /// The command sent to the drive at t_k (after the limiter and the delay line) \[N\].
    pub u: Vec<f64>,
    /// The estimate d̂_i read at t_k \[N\].
    pub d_hat: Vec<f64>,
}

impl Trace {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether no sample was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Coupler deformation x̃_i − x̃_{i+1} of coupler `i` (0-based) at every sample.
    pub fn coupler(&self, i: usize) -> Vec<f64> {
        (0..self.len())
            .map(|k| self.x_err[k * self.n + i] - self.x_err[k * self.n + i + 1])
            .collect()
    }

    /// Unit `i` of a sample-major per-unit signal.
    pub fn unit(signal: &[f64], n: usize, i: usize) -> Vec<f64> {
        signal.iter().skip(i).step_by(n).copied().collect()
    }
}

/// Records every `stride`-th sample pushed by the simulator.
#[derive(Clone, Debug)]
pub struct TraceRecorder {
    stride: usize,
    count: usize,
    controller: bool,
    trace: Trace,
}

/// One sample as the simulator sees it.
#[derive(Clone, Copy, Debug)]
pub struct TraceSample<'a> {
    /// Time \[s\].
    pub t: f64,
    /// x_r \[m\].
    pub x_r: f64,
    /// v_r \[m/s\].
    pub v_r: f64,
    /// x̃ (n).
    pub x_err: &'a [f64],
    /// ṽ (n).
    pub v_err: &'a [f64],
    /// d (n).
    pub d: &'a [f64],
    /// d̂ (n).
    pub d_hat: &'a [f64],
    /// u (n).
    pub u: &'a [f64],
    /// O (n).
    pub o: &'a [f64],
    /// The command the drive receives (n, or empty: not recorded).
    pub command: &'a [f64],
    /// The modelled force F̂ (n, or empty: not recorded).
    pub f_model: &'a [f64],
}

impl TraceRecorder {
    /// A recorder keeping every `stride`-th sample (stride 0 is taken as 1).
    pub fn new(stride: usize) -> Self {
        Self {
            stride: stride.max(1),
            count: 0,
            controller: false,
            trace: Trace::default(),
        }
    }

    /// Also records a sampled run's controller at every sample ([`Trace::controller`]).
    pub fn with_controller_samples(mut self) -> Self {
        self.controller = true;
        self
    }

    /// Starts a new trace (drops what was recorded), reserving room for `samples` grid samples.
    pub fn start(&mut self, strategy: &str, n: usize, samples: usize) {
        let keep = samples / self.stride + 2;
        let per_unit = || Vec::with_capacity(keep * n);
        self.count = 0;
        self.trace = Trace {
            strategy: strategy.to_string(),
            n,
            t: Vec::with_capacity(keep),
            x_r: Vec::with_capacity(keep),
            v_r: Vec::with_capacity(keep),
            x_err: per_unit(),
            v_err: per_unit(),
            d: per_unit(),
            d_hat: per_unit(),
            u: per_unit(),
            o: per_unit(),
            controller: None,
            command: Vec::new(),
            f_model: Vec::new(),
        };
    }

    /// Offers a controller sample at t_k: the measurements and what was sent (kept when
    /// [`Self::with_controller_samples`] asked for them).
    #[inline]
    pub fn offer_controller(&mut self, t: f64, x_m: &[f64], v_m: &[f64], u: &[f64], d_hat: &[f64]) {
        if !self.controller {
            return;
        }
        let c = self.trace.controller.get_or_insert_with(Default::default);
        c.t.push(t);
        c.x_m.extend_from_slice(x_m);
        c.v_m.extend_from_slice(v_m);
        c.u.extend_from_slice(u);
        c.d_hat.extend_from_slice(d_hat);
    }

    /// Offers a grid sample; kept when its index is a multiple of the stride. `last` forces the
    /// final sample in.
    #[inline]
    pub fn offer(&mut self, s: &TraceSample<'_>, last: bool) {
        let keep = self.count.is_multiple_of(self.stride) || last;
        self.count += 1;
        if !keep {
            return;
        }
        let t = &mut self.trace;
        t.t.push(s.t);
        t.x_r.push(s.x_r);
        t.v_r.push(s.v_r);
        t.x_err.extend_from_slice(s.x_err);
        t.v_err.extend_from_slice(s.v_err);
        t.d.extend_from_slice(s.d);
        t.d_hat.extend_from_slice(s.d_hat);
        t.u.extend_from_slice(s.u);
        t.o.extend_from_slice(s.o);
        t.command.extend_from_slice(s.command);
        t.f_model.extend_from_slice(s.f_model);
    }

    /// The trace recorded since the last `start`.
    pub fn take(&mut self) -> Trace {
        std::mem::take(&mut self.trace)
    }
}

/// The traces of a report (one per strategy).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Traces {
    /// In strategy order.
    pub runs: Vec<Trace>,
}

impl Traces {
    /// Writes the long CSV: `strategy,t_s,x_r_m,v_r_mps` then per unit i
    /// `x_err_i_m,v_err_i_mps,d_i_n,d_hat_i_n,u_i_n,o_i_n` (units 1-based), one row per sample.
    pub fn write_csv<W: Write>(&self, mut w: W) -> std::io::Result<()> {
        let n = self.runs.first().map_or(0, |r| r.n);
        write!(w, "strategy,t_s,x_r_m,v_r_mps")?;
        for i in 1..=n {
            write!(
                w,
                ",x_err_{i}_m,v_err_{i}_mps,d_{i}_n,d_hat_{i}_n,u_{i}_n,o_{i}_n"
            )?;
        }
        writeln!(w)?;
        for r in &self.runs {
            for k in 0..r.len() {
                write!(w, "{},{},{},{}", r.strategy, r.t[k], r.x_r[k], r.v_r[k])?;
                for i in 0..r.n {
                    let j = k * r.n + i;
                    write!(
                        w,
                        ",{},{},{},{},{},{}",
                        r.x_err[j], r.v_err[j], r.d[j], r.d_hat[j], r.u[j], r.o[j]
                    )?;
                }
                writeln!(w)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stride_and_csv() {
        let mut rec = TraceRecorder::new(2);
        rec.start("tdobc", 2, 5);
        for k in 0..5 {
            let v = [k as f64, -(k as f64)];
            let s = TraceSample {
                t: k as f64,
                x_r: 0.0,
                v_r: 1.0,
                x_err: &v,
                v_err: &v,
                d: &v,
                d_hat: &v,
                u: &v,
                o: &v,
                command: &[],
                f_model: &[],
            };
            rec.offer(&s, k == 4);
        }
        let tr = rec.take();
        assert_eq!(tr.t, vec![0.0, 2.0, 4.0]);
        assert_eq!(tr.coupler(0), vec![0.0, 4.0, 8.0]);
        assert_eq!(Trace::unit(&tr.x_err, 2, 1), vec![0.0, -2.0, -4.0]);
        let mut out = Vec::new();
        Traces { runs: vec![tr] }.write_csv(&mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 4);
        assert!(lines[0].starts_with("strategy,t_s,x_r_m,v_r_mps,x_err_1_m"));
        assert_eq!(lines[0].split(',').count(), 4 + 12);
        assert_eq!(lines[2], "tdobc,2,0,1,2,2,2,2,2,2,-2,-2,-2,-2,-2,-2");
    }
}
