//! SVG figures of a sweep: a metric against a swept parameter (median line, p5–p95 band, per
//! strategy) and box plots of the distribution over seeds (per strategy and point).
//!
//! Hand-written SVG in the style of [`crate::output::plot`] (its tick rule, colours, no font files:
//! text uses the viewer's `sans-serif`), with what sweep figures need besides: logarithmic axes
//! (a metric spanning decades across strategies, a `:log` grid), categorical abscissae (a swept
//! string such as `sim.integrator`) and boxes.

use std::fmt::Write as _;

use crate::output::plot::{fmt_tick, ticks};

const COLORS: [&str; 6] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b",
];
const H: f64 = 400.0;
const LEFT: f64 = 84.0;
const RIGHT: f64 = 170.0;
const TOP: f64 = 40.0;

/// Nearest-rank quantiles of one group of values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quantiles {
    /// Number of values.
    pub n: usize,
    /// Smallest value.
    pub min: f64,
    /// 5th percentile.
    pub p5: f64,
    /// 25th percentile.
    pub p25: f64,
    /// Median.
    pub p50: f64,
    /// 75th percentile.
    pub p75: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Largest value.
    pub max: f64,
}

impl Quantiles {
    /// Sorts `values` in place and takes its nearest-rank quantiles; None when empty.
    pub fn of(values: &mut [f64]) -> Option<Quantiles> {
        if values.is_empty() {
            return None;
        }
        values.sort_unstable_by(f64::total_cmp);
        let q = |p| super::nearest_rank(values, p);
        Some(Quantiles {
            n: values.len(),
            min: values[0],
            p5: q(5),
            p25: q(25),
            p50: q(50),
            p75: q(75),
            p95: q(95),
            max: values[values.len() - 1],
        })
    }
}

/// An axis mapping values to pixels, linear or logarithmic.
#[derive(Clone, Copy, Debug)]
struct Scale {
    lo: f64,
    hi: f64,
    p0: f64,
    p1: f64,
    log: bool,
}

impl Scale {
    fn new(values: impl Iterator<Item = f64>, p0: f64, p1: f64, allow_log: bool) -> Scale {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in values.filter(|v| v.is_finite()) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        if !lo.is_finite() {
            (lo, hi) = (0.0, 1.0);
        }
        let log = allow_log && lo > 0.0 && hi / lo >= 30.0;
        if log {
            (lo, hi) = (
                10f64.powf(lo.log10().floor()),
                10f64.powf(hi.log10().ceil()),
            );
        } else {
            if hi <= lo {
                let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
                (lo, hi) = (lo - d, hi + d);
            }
            let pad = (hi - lo) * 0.05;
            (lo, hi) = (lo - pad, hi + pad);
        }
        Scale {
            lo,
            hi,
            p0,
            p1,
            log,
        }
    }

    fn px(&self, v: f64) -> f64 {
        let f = if self.log {
            (v.max(f64::MIN_POSITIVE).log10() - self.lo.log10())
                / (self.hi.log10() - self.lo.log10())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        };
        self.p0 + f * (self.p1 - self.p0)
    }

    fn ticks(&self) -> Vec<f64> {
        if self.log {
            let (a, b) = (
                self.lo.log10().round() as i32,
                self.hi.log10().round() as i32,
            );
            let step = ((b - a) / 6).max(1);
            (a..=b)
                .step_by(step as usize)
                .map(|e| 10f64.powi(e))
                .collect()
        } else {
            ticks(self.lo, self.hi, 6)
        }
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn header(out: &mut String, w: f64, h: f64, title: &str) {
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(out, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    let _ = writeln!(
        out,
        r#"<text x="{}" y="22" text-anchor="middle" font-size="14">{}</text>"#,
        w / 2.0,
        esc(title)
    );
}

fn y_axis(out: &mut String, y: &Scale, x0: f64, x1: f64, label: &str) {
    for t in y.ticks() {
        let py = y.px(t);
        let _ = writeln!(
            out,
            r##"<line x1="{x0}" y1="{py:.1}" x2="{x1}" y2="{py:.1}" stroke="#e4e4e4"/><text x="{}" y="{:.1}" text-anchor="end">{}</text>"##,
            x0 - 6.0,
            py + 4.0,
            fmt_tick(t)
        );
    }
    let mid = (y.p0 + y.p1) / 2.0;
    let _ = writeln!(
        out,
        r#"<text transform="translate(16 {mid:.1}) rotate(-90)" text-anchor="middle">{}{}</text>"#,
        esc(label),
        if y.log { " (log scale)" } else { "" }
    );
}

fn legend(out: &mut String, x: f64, names: &[String], band: bool) {
    for (k, name) in names.iter().enumerate() {
        let c = COLORS[k % COLORS.len()];
        let y = TOP + 12.0 + 20.0 * k as f64;
        if band {
            let _ = writeln!(
                out,
                r#"<rect x="{x}" y="{}" width="22" height="10" fill="{c}" fill-opacity="0.2"/>"#,
                y - 5.0
            );
        }
        let _ = writeln!(
            out,
            r#"<line x1="{x}" y1="{y}" x2="{}" y2="{y}" stroke="{c}" stroke-width="2"/><text x="{}" y="{}">{}</text>"#,
            x + 22.0,
            x + 28.0,
            y + 4.0,
            esc(name)
        );
    }
}

/// One strategy's curve on a [`band_chart`]: per abscissa, the quantiles (None: no value there).
#[derive(Clone, Debug)]
pub struct Band {
    /// Legend text (the strategy).
    pub label: String,
    /// Quantiles per abscissa, in the order of the chart's abscissae.
    pub points: Vec<Option<Quantiles>>,
}

/// The abscissae of a [`band_chart`]: numbers, or categories drawn evenly spaced.
#[derive(Clone, Debug)]
pub enum Abscissae {
    /// Numeric values (a log axis when all are positive and span a factor ≥ 30).
    Numbers(Vec<f64>),
    /// Labels, evenly spaced.
    Categories(Vec<String>),
}

/// The metric against one swept parameter: per band, the median as a line with markers and
/// p5–p95 as a shaded band.
pub fn band_chart(
    title: &str,
    x_label: &str,
    y_label: &str,
    x: &Abscissae,
    bands: &[Band],
) -> String {
    let w = 760.0;
    let (x0, x1, y0, y1) = (LEFT, w - RIGHT, TOP, H - 56.0);
    let n = match x {
        Abscissae::Numbers(v) => v.len(),
        Abscissae::Categories(c) => c.len(),
    };
    let (xs, xscale): (Vec<f64>, Option<Scale>) = match x {
        Abscissae::Numbers(v) => {
            let s = Scale::new(v.iter().copied(), x0, x1, true);
            (v.iter().map(|&t| s.px(t)).collect(), Some(s))
        }
        Abscissae::Categories(_) => {
            let step = (x1 - x0) / n.max(1) as f64;
            ((0..n).map(|k| x0 + step * (k as f64 + 0.5)).collect(), None)
        }
    };
    let all = bands
        .iter()
        .flat_map(|b| b.points.iter().flatten().flat_map(|q| [q.p5, q.p95, q.p50]));
    let y = Scale::new(all, y1, y0, true);
    let mut out = String::new();
    header(&mut out, w, H, title);
    y_axis(&mut out, &y, x0, x1, y_label);
    match (&xscale, x) {
        (Some(s), _) => {
            for t in s.ticks() {
                let px = s.px(t);
                let _ = writeln!(
                    out,
                    r##"<line x1="{px:.1}" y1="{y0}" x2="{px:.1}" y2="{y1}" stroke="#f0f0f0"/><text x="{px:.1}" y="{}" text-anchor="middle">{}</text>"##,
                    y1 + 16.0,
                    fmt_tick(t)
                );
            }
        }
        (None, Abscissae::Categories(labels)) => {
            for (px, l) in xs.iter().zip(labels) {
                let _ = writeln!(
                    out,
                    r#"<text x="{px:.1}" y="{}" text-anchor="middle">{}</text>"#,
                    y1 + 16.0,
                    esc(l)
                );
            }
        }
        _ => {}
    }
    let _ = writeln!(
        out,
        r#"<text x="{}" y="{}" text-anchor="middle">{}{}</text>"#,
        (x0 + x1) / 2.0,
        H - 14.0,
        esc(x_label),
        if xscale.is_some_and(|s| s.log) {
            " (log scale)"
        } else {
            ""
        }
    );
    let _ = writeln!(
        out,
        r##"<rect x="{x0}" y="{y0}" width="{}" height="{}" fill="none" stroke="#888"/>"##,
        x1 - x0,
        y1 - y0
    );
    for (k, b) in bands.iter().enumerate() {
        let c = COLORS[k % COLORS.len()];
        let pts: Vec<(f64, Quantiles)> = xs
            .iter()
            .zip(&b.points)
            .filter_map(|(&px, q)| q.map(|q| (px, q)))
            .collect();
        if pts.is_empty() {
            continue;
        }
        let mut poly = String::new();
        for (px, q) in pts.iter() {
            let _ = write!(poly, "{px:.2},{:.2} ", y.px(q.p95));
        }
        for (px, q) in pts.iter().rev() {
            let _ = write!(poly, "{px:.2},{:.2} ", y.px(q.p5));
        }
        let _ = writeln!(
            out,
            r#"<polygon points="{}" fill="{c}" fill-opacity="0.18" stroke="none"/>"#,
            poly.trim_end()
        );
        let line: Vec<String> = pts
            .iter()
            .map(|(px, q)| format!("{px:.2},{:.2}", y.px(q.p50)))
            .collect();
        let _ = writeln!(
            out,
            r#"<polyline points="{}" fill="none" stroke="{c}" stroke-width="2"/>"#,
            line.join(" ")
        );
        for (px, q) in &pts {
            let _ = writeln!(
                out,
                r#"<circle cx="{px:.2}" cy="{:.2}" r="3" fill="{c}"/>"#,
                y.px(q.p50)
            );
        }
    }
    let names: Vec<String> = bands.iter().map(|b| b.label.clone()).collect();
    legend(&mut out, x1 + 14.0, &names, true);
    let _ = writeln!(
        out,
        r##"<text x="{}" y="{}" font-size="11" fill="#555">line: median; band: p5–p95</text>"##,
        x1 + 14.0,
        TOP + 24.0 + 20.0 * names.len() as f64
    );
    out.push_str("</svg>\n");
    out
}

/// One box of a [`box_chart`].
#[derive(Clone, Debug)]
pub struct BoxGroup {
    /// The label under its slot (the point).
    pub label: String,
    /// Per strategy, in legend order, its quantiles (None: no value).
    pub boxes: Vec<Option<Quantiles>>,
}

/// Box plots: per slot (point) one box per strategy: box p25–p75, a line at the median,
/// whiskers to p5 and p95, dots at the minimum and maximum.
pub fn box_chart(title: &str, y_label: &str, strategies: &[String], groups: &[BoxGroup]) -> String {
    let ns = strategies.len().max(1);
    let slot = (ns as f64 * 16.0 + 14.0).max(48.0);
    let w = (LEFT + RIGHT + slot * groups.len() as f64).max(760.0);
    let label_room = 16.0
        + 6.5
            * groups
                .iter()
                .map(|g| g.label.chars().count())
                .max()
                .unwrap_or(0)
                .min(40) as f64;
    let h = H + label_room.max(40.0) - 40.0;
    let (x0, x1, y0, y1) = (LEFT, w - RIGHT, TOP, h - label_room - 24.0);
    let all = groups
        .iter()
        .flat_map(|g| g.boxes.iter().flatten().flat_map(|q| [q.min, q.max]));
    let y = Scale::new(all, y1, y0, true);
    let mut out = String::new();
    header(&mut out, w, h, title);
    y_axis(&mut out, &y, x0, x1, y_label);
    let _ = writeln!(
        out,
        r##"<rect x="{x0}" y="{y0}" width="{}" height="{}" fill="none" stroke="#888"/>"##,
        x1 - x0,
        y1 - y0
    );
    let step = (x1 - x0) / groups.len().max(1) as f64;
    let bw = ((step - 14.0) / ns as f64).clamp(4.0, 14.0);
    for (j, g) in groups.iter().enumerate() {
        let cx = x0 + step * (j as f64 + 0.5);
        let _ = writeln!(
            out,
            r#"<text transform="translate({cx:.1} {:.1}) rotate(-40)" text-anchor="end" font-size="11">{}</text>"#,
            y1 + 14.0,
            esc(&g.label)
        );
        for (k, q) in g.boxes.iter().enumerate() {
            let Some(q) = q else { continue };
            let c = COLORS[k % COLORS.len()];
            let bx = cx - bw * ns as f64 / 2.0 + bw * k as f64;
            let mid = bx + bw / 2.0;
            let (t, b) = (y.px(q.p75), y.px(q.p25));
            let _ = writeln!(
                out,
                r#"<line x1="{mid:.1}" y1="{:.1}" x2="{mid:.1}" y2="{:.1}" stroke="{c}"/><rect x="{:.1}" y="{t:.1}" width="{:.1}" height="{:.1}" fill="{c}" fill-opacity="0.25" stroke="{c}"/><line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{c}" stroke-width="2"/><circle cx="{mid:.1}" cy="{:.1}" r="1.8" fill="{c}"/><circle cx="{mid:.1}" cy="{:.1}" r="1.8" fill="{c}"/>"#,
                y.px(q.p95),
                y.px(q.p5),
                bx + 1.0,
                bw - 2.0,
                (b - t).max(0.5),
                bx + 1.0,
                y.px(q.p50),
                bx + bw - 1.0,
                y.px(q.p50),
                y.px(q.min),
                y.px(q.max),
            );
        }
    }
    legend(&mut out, x1 + 14.0, strategies, false);
    let _ = writeln!(
        out,
        r##"<text x="{}" y="{}" font-size="11" fill="#555"><tspan x="{0}">box: p25–p75, line: median</tspan><tspan x="{0}" dy="14">whiskers: p5–p95</tspan><tspan x="{0}" dy="14">dots: min and max</tspan></text>"##,
        x1 + 14.0,
        TOP + 24.0 + 20.0 * strategies.len() as f64
    );
    out.push_str("</svg>\n");
    out
}
