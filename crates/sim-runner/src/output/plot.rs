//! Hand-written SVG line charts, like the paper's Figs. 5–13: the target curves, then per
//! strategy the position and speed errors, the coupler deformations and the estimation
//! errors. No font files: text uses the viewer's `sans-serif`.
//!
//! Long series are reduced to the min and max of each of ≤ 1000 buckets, so peaks survive.

use std::fmt::Write as _;

use crate::blocks::actuators::{ActuatorsParams, DEFAULT_MIN_SPEED_MPS};
use crate::config::scenario::Scenario;
use crate::metrics::trace::{Trace, Traces};

/// One curve.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates.
    pub y: Vec<f64>,
}

const W: f64 = 720.0;
const H: f64 = 360.0;
const LEFT: f64 = 80.0;
const RIGHT: f64 = 20.0;
const TOP: f64 = 36.0;
const BOTTOM: f64 = 48.0;
const COLORS: [&str; 6] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b",
];
const BUCKETS: usize = 1000;

/// "Nice" tick positions (steps 1, 2, 5 × 10ᵏ) covering [lo, hi].
pub fn ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    let span = (hi - lo).abs().max(f64::MIN_POSITIVE);
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let start = (lo / step).ceil() as i64;
    let end = (hi / step).floor() as i64;
    (start..=end).map(|k| k as f64 * step).collect()
}

fn reduce(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    let len = x.len().min(y.len());
    if len <= 2 * BUCKETS {
        return (0..len).map(|k| (x[k], y[k])).collect();
    }
    let per = len.div_ceil(BUCKETS);
    let mut out = Vec::with_capacity(2 * BUCKETS + 2);
    for b in (0..len).step_by(per) {
        let e = (b + per).min(len);
        let (mut kmin, mut kmax) = (b, b);
        for k in b..e {
            if y[k] < y[kmin] {
                kmin = k;
            }
            if y[k] > y[kmax] {
                kmax = k;
            }
        }
        let (a, c) = if kmin <= kmax {
            (kmin, kmax)
        } else {
            (kmax, kmin)
        };
        out.push((x[a], y[a]));
        if c != a {
            out.push((x[c], y[c]));
        }
    }
    out
}

/// A tick label: `0`, three significant decimals without trailing zeros, or `1.0e5` style
/// outside [1e-2, 1e4).
pub(crate) fn fmt_tick(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e4 || v.abs() < 1e-2 {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// A complete SVG document with one chart.
pub fn line_chart(title: &str, x_label: &str, y_label: &str, series: &[Series]) -> String {
    let reduced: Vec<Vec<(f64, f64)>> = series.iter().map(|s| reduce(&s.x, &s.y)).collect();
    let pts = reduced
        .iter()
        .flatten()
        .filter(|(x, y)| x.is_finite() && y.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if !x0.is_finite() {
        (x0, x1, y0, y1) = (0.0, 1.0, -1.0, 1.0);
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    if y1 <= y0 {
        let pad = if y0 == 0.0 { 1.0 } else { 0.1 * y0.abs() };
        (y0, y1) = (y0 - pad, y1 + pad);
    } else {
        let pad = 0.05 * (y1 - y0);
        (y0, y1) = (y0 - pad, y1 + pad);
    }
    let (pw, ph) = (W - LEFT - RIGHT, H - TOP - BOTTOM);
    let sx = |x: f64| LEFT + (x - x0) / (x1 - x0) * pw;
    let sy = |y: f64| TOP + (y1 - y) / (y1 - y0) * ph;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="{W}" height="{H}" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{}" y="22" text-anchor="middle" font-size="14">{}</text>"#,
        W / 2.0,
        esc(title)
    );
    for t in ticks(x0, x1, 8) {
        let x = sx(t);
        let _ = writeln!(
            s,
            r##"<line x1="{x:.1}" y1="{TOP}" x2="{x:.1}" y2="{:.1}" stroke="#e0e0e0"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
            TOP + ph,
            TOP + ph + 16.0,
            fmt_tick(t)
        );
    }
    for t in ticks(y0, y1, 6) {
        let y = sy(t);
        let _ = writeln!(
            s,
            r##"<line x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#e0e0e0"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
            LEFT + pw,
            LEFT - 6.0,
            y + 4.0,
            fmt_tick(t)
        );
    }
    let _ = writeln!(
        s,
        r#"<rect x="{LEFT}" y="{TOP}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
    );
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
        LEFT + pw / 2.0,
        H - 10.0,
        esc(x_label)
    );
    let _ = writeln!(
        s,
        r#"<text x="16" y="{:.1}" text-anchor="middle" transform="rotate(-90 16 {:.1})">{}</text>"#,
        TOP + ph / 2.0,
        TOP + ph / 2.0,
        esc(y_label)
    );
    for (k, (ser, pts)) in series.iter().zip(&reduced).enumerate() {
        let color = COLORS[k % COLORS.len()];
        let mut d = String::new();
        let mut pen = false;
        for &(x, y) in pts {
            if !(x.is_finite() && y.is_finite()) {
                pen = false;
                continue;
            }
            let _ = write!(
                d,
                "{}{:.1},{:.1} ",
                if pen { "L" } else { "M" },
                sx(x),
                sy(y)
            );
            pen = true;
        }
        let _ = writeln!(
            s,
            r#"<path d="{}" fill="none" stroke="{color}" stroke-width="1.2"/>"#,
            d.trim_end()
        );
        let ly = TOP + 14.0 + 16.0 * k as f64;
        let lx = LEFT + pw - 130.0;
        let _ = writeln!(
            s,
            r#"<line x1="{lx:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{color}" stroke-width="2"/><text x="{:.1}" y="{ly:.1}">{}</text>"#,
            ly - 4.0,
            lx + 20.0,
            ly - 4.0,
            lx + 26.0,
            esc(&ser.label)
        );
    }
    s.push_str("</svg>\n");
    s
}

fn per_unit(tr: &Trace, signal: &[f64], label: &str) -> Vec<Series> {
    (0..tr.n)
        .map(|i| Series {
            label: format!("{label} {}", i + 1),
            x: tr.t.clone(),
            y: Trace::unit(signal, tr.n, i),
        })
        .collect()
}

/// One figure of a report: its file name, a caption for a report page, and the SVG text.
#[derive(Clone, Debug)]
pub struct Figure {
    /// File name, e.g. `tdobc_coupler.svg`.
    pub file: String,
    /// One sentence saying what is plotted and which of the paper's figures it compares with.
    pub caption: String,
    /// The SVG document.
    pub svg: String,
}

/// The paper's figure number showing `kind` (0 position, 1 speed, 2 coupler, 3 estimation
/// error) for a strategy: Figs. 6–9 for IDOBC, 10–13 for TDOBC.
fn paper_figure(strategy: &str, kind: usize) -> Option<usize> {
    match strategy {
        "tdobc" => Some(10 + kind),
        s if s.starts_with("idobc") => Some(6 + kind),
        _ => None,
    }
}

fn caption(what: &str, strategy: &str, kind: usize) -> String {
    let paper = paper_figure(strategy, kind).map_or(String::new(), |f| {
        format!(" Compare with the paper's Fig. {f}.")
    });
    format!("{what}, strategy {strategy}.{paper}")
}

/// The figures of a report: `fig05_target_position.svg`, `fig05_target_speed.svg`,
/// `position_error_overlay.svg` (unit 1, every strategy; with more than one run), then per
/// strategy `<strategy>_position_error.svg`, `_speed_error.svg`, `_coupler.svg`,
/// `_estimation_error.svg`. Returns (file name, SVG text).
pub fn figures(traces: &Traces) -> Vec<(String, String)> {
    captioned_figures(traces)
        .into_iter()
        .map(|f| (f.file, f.svg))
        .collect()
}

/// The figures of [`figures`], with captions.
pub fn captioned_figures(traces: &Traces) -> Vec<Figure> {
    let mut out = Vec::new();
    let mut push = |file: String, caption: String, svg: String| {
        out.push(Figure { file, caption, svg });
    };
    if let Some(tr) = traces.runs.first() {
        let target = |y: &[f64], label: &str| Series {
            label: label.into(),
            x: tr.t.clone(),
            y: y.to_vec(),
        };
        push(
            "fig05_target_position.svg".into(),
            "Target position x_r(t) of unit 1 (the paper's Fig. 5, left).".into(),
            line_chart(
                "Target position x_r(t)",
                "t [s]",
                "x_r [m]",
                &[target(&tr.x_r, "x_r")],
            ),
        );
        push(
            "fig05_target_speed.svg".into(),
            "Target speed v_r(t) of unit 1 (the paper's Fig. 5, right).".into(),
            line_chart(
                "Target speed v_r(t)",
                "t [s]",
                "v_r [m/s]",
                &[target(&tr.v_r, "v_r")],
            ),
        );
    }
    if traces.runs.len() > 1 {
        let series: Vec<Series> = traces
            .runs
            .iter()
            .map(|tr| Series {
                label: tr.strategy.clone(),
                x: tr.t.clone(),
                y: Trace::unit(&tr.x_err, tr.n, 0),
            })
            .collect();
        push(
            "position_error_overlay.svg".into(),
            "Position error x̃_1(t) of unit 1, every strategy on one axis.".into(),
            line_chart(
                "Position error of unit 1, every strategy",
                "t [s]",
                "x̃_1 [m]",
                &series,
            ),
        );
    }
    for tr in &traces.runs {
        let st = &tr.strategy;
        push(
            format!("{st}_position_error.svg"),
            caption("Position error x̃_i(t) of every unit", st, 0),
            line_chart(
                &format!("Position error ({st})"),
                "t [s]",
                "x̃ [m]",
                &per_unit(tr, &tr.x_err, "unit"),
            ),
        );
        push(
            format!("{st}_speed_error.svg"),
            caption("Speed error ṽ_i(t) of every unit", st, 1),
            line_chart(
                &format!("Speed error ({st})"),
                "t [s]",
                "ṽ [m/s]",
                &per_unit(tr, &tr.v_err, "unit"),
            ),
        );
        let couplers: Vec<Series> = (0..tr.n.saturating_sub(1))
            .map(|i| Series {
                label: format!("coupler {}-{}", i + 1, i + 2),
                x: tr.t.clone(),
                y: tr.coupler(i),
            })
            .collect();
        push(
            format!("{st}_coupler.svg"),
            caption(
                "Coupler deformation x_i − x_{i+1} − S of every coupler",
                st,
                2,
            ),
            line_chart(
                &format!("Coupler deformation ({st})"),
                "t [s]",
                "x_i − x_{i+1} − S [m]",
                &couplers,
            ),
        );
        let e: Vec<f64> = tr.d_hat.iter().zip(&tr.d).map(|(a, b)| a - b).collect();
        push(
            format!("{st}_estimation_error.svg"),
            caption(
                "Disturbance estimation error e_i = d̂_i − d_i of every unit",
                st,
                3,
            ),
            line_chart(
                &format!("Estimation error d̂ − d ({st})"),
                "t [s]",
                "e [N]",
                &per_unit(tr, &e, "unit"),
            ),
        );
    }
    out
}

/// The figures of a run page: [`captioned_figures`], then for a sampled run, per strategy,
/// `<strategy>_drive.svg` ([`drive_figure`]).
pub fn run_figures(traces: &Traces, scenario: &Scenario) -> Vec<Figure> {
    let mut out = captioned_figures(traces);
    let default = ActuatorsParams::default();
    let act = scenario.actuators.as_ref().unwrap_or(&default);
    out.extend(traces.runs.iter().filter_map(|tr| drive_figure(tr, act)));
    out
}

/// Unit 1's command (what the drive receives, after the limiter and the controller's delay),
/// the modelled force F̂ (with a `controller.drive_model` in the observer), the force the drive
/// applies, and the limits of `act`: traction min(max_traction, P / max(v, v_min)) with the
/// true speed v (the limiter uses the measured one), and −max_brake. None for a trace without
/// commands (the continuous loop).
pub fn drive_figure(tr: &Trace, act: &ActuatorsParams) -> Option<Figure> {
    if tr.command.is_empty() {
        return None;
    }
    let st = &tr.strategy;
    let unit = |signal: &[f64], label: &str| Series {
        label: label.into(),
        x: tr.t.clone(),
        y: Trace::unit(signal, tr.n, 0),
    };
    let mut series = vec![unit(&tr.command, "command")];
    if !tr.f_model.is_empty() {
        series.push(unit(&tr.f_model, "modelled F̂"));
    }
    series.push(unit(&tr.u, "applied"));
    let first = |f: &Option<crate::base::per_unit::PerUnit<f64>>| f.as_ref().map(|p| *p.get(0));
    let (traction, power) = (first(&act.max_traction_n), first(&act.max_power_w));
    if traction.is_some() || power.is_some() {
        let v_min = act.min_speed_mps.unwrap_or(DEFAULT_MIN_SPEED_MPS);
        let y = (0..tr.len())
            .map(|k| {
                let v = tr.v_r[k] + tr.v_err[k * tr.n];
                traction
                    .unwrap_or(f64::INFINITY)
                    .min(power.map_or(f64::INFINITY, |p| p / v.max(v_min)))
            })
            .collect();
        series.push(Series {
            label: "traction limit".into(),
            x: tr.t.clone(),
            y,
        });
    }
    if let Some(b) = first(&act.max_brake_n) {
        series.push(Series {
            label: "brake limit".into(),
            x: tr.t.clone(),
            y: vec![-b; tr.len()],
        });
    }
    Some(Figure {
        file: format!("{st}_drive.svg"),
        caption: format!(
            "Unit 1's command, modelled force and applied force with the drive's limits, \
             strategy {st}."
        ),
        svg: line_chart(
            &format!("Drive of unit 1 ({st})"),
            "t [s]",
            "force [N]",
            &series,
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_ticks() {
        assert_eq!(
            ticks(0.0, 150.0, 8),
            (0..=7).map(|k| k as f64 * 20.0).collect::<Vec<_>>()
        );
        let t = ticks(-0.0031, 0.0012, 6);
        assert!(t.contains(&0.0) && t.len() >= 4 && t.len() <= 10, "{t:?}");
    }

    #[test]
    fn chart_is_well_formed_and_keeps_peaks() {
        let x: Vec<f64> = (0..20_000).map(|k| k as f64 * 0.01).collect();
        let mut y = vec![0.0; x.len()];
        y[12_345] = 5.0;
        let svg = line_chart(
            "t <1>",
            "t [s]",
            "y",
            &[Series {
                label: "a&b".into(),
                x,
                y,
            }],
        );
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains("t &lt;1&gt;") && svg.contains("a&amp;b"));
        // The spike survives the reduction: some path point sits at the top of the plot.
        let top = TOP + 0.05 / 1.1 * (H - TOP - BOTTOM);
        assert!(svg.contains(&format!(",{top:.1}")), "spike lost");
        assert_eq!(svg.matches("<path").count(), 1);
    }
}
