//! Swept scenario parameters: `--set PATH=V1,V2,…` and `--grid PATH=START:STOP:COUNT[:log]`.
//!
//! A PATH names any scenario field by its JSON path: object keys joined by `.`, array elements
//! by `[i]` (`observer.c`, `train.masses_kg[0]`, `synthesis.objective.decay_rate`). It works
//! on the scenario's JSON value, so a block added to the scenario later is sweepable without
//! a change here. The JSON is the scenario with its defaults filled in ([`expanded_json`]); a
//! key missing from an object is added, and the scenario's own parsing and validation decide
//! whether the result is a scenario (an unknown key is refused there, naming it).
//!
//! The points of a sweep are the Cartesian product of its axes, the first axis varying
//! slowest (see `docs/sweep.md#swept-parameters`).

use super::error::SweepError;
use crate::config::scenario::Scenario;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

/// Upper limit on the runs of one sweep (all shards): seeds × points × fault vectors × strategies.
pub const MAX_RUNS: u64 = 10_000_000;

/// One swept parameter: a scenario field by its JSON path and the values it takes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// The field's JSON path, e.g. `observer.c` or `train.masses_kg[0]`.
    pub path: String,
    /// Its values, in sweep order (JSON: numbers, strings, anything the field accepts).
    pub values: Vec<Value>,
    /// The command-line option that gave it (`--set` or `--grid`), for error messages.
    #[serde(skip)]
    pub option: &'static str,
}

/// One step of a parsed path.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Seg {
    Key(String),
    Index(usize),
}

fn parse_path(option: &str, text: &str) -> Result<Vec<Seg>, SweepError> {
    let bad = |m: &str| {
        SweepError::arg(
            option,
            format!(
                "PATH {text:?}: {m} (expected keys joined by '.', array elements as [i], e.g. train.masses_kg[0])"
            ),
        )
    };
    let mut segs = Vec::new();
    for part in text.split('.') {
        let (key, mut rest) = part.split_at(part.find('[').unwrap_or(part.len()));
        if key.is_empty() || !key.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_') {
            return Err(bad("empty or malformed key"));
        }
        segs.push(Seg::Key(key.to_string()));
        while !rest.is_empty() {
            let close = rest.find(']').ok_or_else(|| bad("unclosed '['"))?;
            let i: usize = rest[1..close]
                .parse()
                .map_err(|_| bad("an array index is not a non-negative integer"))?;
            segs.push(Seg::Index(i));
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return Err(bad("text after ']'"));
            }
        }
    }
    Ok(segs)
}

fn render(segs: &[Seg]) -> String {
    let mut s = String::new();
    for seg in segs {
        match seg {
            Seg::Key(k) if s.is_empty() => s.push_str(k),
            Seg::Key(k) => {
                s.push('.');
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// Sets the field at `segs` of `root` to `value`. A missing key of an object is added (with
/// empty objects for missing intermediate keys); an array index must be within the array.
fn set_path(root: &mut Value, segs: &[Seg], value: Value) -> Result<(), String> {
    let mut cur = root;
    for (k, seg) in segs.iter().enumerate() {
        let last = k + 1 == segs.len();
        let here = render(&segs[..k]);
        let here = if here.is_empty() {
            "the scenario".to_string()
        } else {
            here
        };
        cur = match seg {
            Seg::Key(key) => {
                if cur.is_null() && k > 0 {
                    *cur = Value::Object(Map::new());
                }
                let Value::Object(map) = cur else {
                    return Err(format!("{here} is {}, not an object", kind(cur)));
                };
                if !map.contains_key(key) {
                    if !last && matches!(segs[k + 1], Seg::Index(_)) {
                        return Err(format!("{} does not exist", render(&segs[..=k])));
                    }
                    map.insert(key.clone(), Value::Object(Map::new()));
                }
                map.get_mut(key).expect("just inserted")
            }
            Seg::Index(i) => {
                let Value::Array(items) = cur else {
                    return Err(format!("{here} is {}, not an array", kind(cur)));
                };
                let len = items.len();
                items.get_mut(*i).ok_or_else(|| {
                    format!("index {i} is beyond the length {len} of {here} (indices 0..{len})")
                })?
            }
        };
    }
    *cur = value;
    Ok(())
}

/// The scenario as the JSON value PATHs refer to: every section with its defaults, and
/// `synthesis.objective` as the default objective when the file names none (so that
/// `synthesis.objective.decay_rate` sweeps the default objective's decay rate).
pub fn expanded_json(scenario: &Scenario) -> Value {
    let mut v = serde_json::to_value(scenario).expect("a Scenario always serializes");
    if scenario.synthesis.objective.is_none()
        && let Some(Value::Object(sy)) = v.get_mut("synthesis")
    {
        sy.insert(
            "objective".into(),
            serde_json::to_value(lmi_synth::Objective::default())
                .expect("an Objective always serializes"),
        );
    }
    v
}

/// A number as JSON: integral values below 2^53 as integers (so that integer fields accept a
/// grid value like 10), others as floats. The value is the same f64 either way.
pub fn number_value(x: f64) -> Value {
    if x.fract() == 0.0 && x.abs() < 9_007_199_254_740_992.0 {
        Value::from(x as i64)
    } else {
        serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
    }
}

fn split_assignment<'a>(
    option: &str,
    text: &'a str,
    form: &str,
) -> Result<(&'a str, &'a str), SweepError> {
    let (path, rhs) = text
        .split_once('=')
        .ok_or_else(|| SweepError::arg(option, format!("{text:?} lacks '=' (expected {form})")))?;
    Ok((path.trim(), rhs.trim()))
}

/// Splits on commas outside brackets, braces and strings.
fn split_values(text: &str) -> Vec<&str> {
    let (mut depth, mut in_str, mut esc, mut start) = (0i32, false, false, 0usize);
    let mut out = Vec::new();
    for (i, c) in text.char_indices() {
        if in_str {
            match (esc, c) {
                (true, _) => esc = false,
                (false, '\\') => esc = true,
                (false, '"') => in_str = false,
                _ => {}
            }
            continue;
        }
        match c {
            '"' => in_str = true,
            '[' | '{' => depth += 1,
            ']' | '}' => depth -= 1,
            ',' if depth == 0 => {
                out.push(text[start..i].trim());
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push(text[start..].trim());
    out
}

/// Normalizes parsed JSON numbers the way grid values are written (see [`number_value`]).
fn normalize(v: Value) -> Value {
    match v {
        Value::Number(n) if n.is_f64() => number_value(n.as_f64().unwrap_or(f64::NAN)),
        other => other,
    }
}

/// Parses `--set PATH=V1,V2,…`: each value is JSON (`5e3`, `true`, `[1,2]`, `"x"`), or else
/// taken as a string (`rk4`). Commas inside brackets, braces and quotes do not split.
///
/// ```
/// let a = sim_runner::sweep::parse_set("observer.c=5e3, 2e4").unwrap();
/// assert_eq!(a.path, "observer.c");
/// assert_eq!(a.values, vec![serde_json::json!(5000), serde_json::json!(20000)]);
/// ```
pub fn parse_set(text: &str) -> Result<Axis, SweepError> {
    const F: &str = "--set";
    let (path, rhs) = split_assignment(F, text, "PATH=V1,V2,...")?;
    let segs = parse_path(F, path)?;
    let option = format!("{F} {path}");
    if rhs.is_empty() {
        return Err(SweepError::arg(
            &option,
            "empty list of values (expected PATH=V1,V2,...)",
        ));
    }
    let mut values = Vec::new();
    for item in split_values(rhs) {
        if item.is_empty() {
            return Err(SweepError::arg(
                &option,
                format!("empty value in {rhs:?} (expected PATH=V1,V2,...)"),
            ));
        }
        let v = serde_json::from_str::<Value>(item)
            .map(normalize)
            .unwrap_or_else(|_| Value::String(item.to_string()));
        values.push(v);
    }
    Ok(Axis {
        path: render(&segs),
        values,
        option: F,
    })
}

/// An exact decimal `mantissa · 10^exp`.
#[derive(Clone, Copy, Debug)]
struct Exact {
    mantissa: i128,
    exp: i32,
}

fn parse_exact(option: &str, what: &str, text: &str) -> Result<Exact, SweepError> {
    let bad = || {
        SweepError::arg(
            option,
            format!("{what} {text:?} is not a decimal number like 5e3, 0.25 or -1.5e-2"),
        )
    };
    let t = text.trim();
    let (num, exp) = match t.find(['e', 'E']) {
        Some(i) => (&t[..i], t[i + 1..].parse::<i32>().map_err(|_| bad())?),
        None => (t, 0),
    };
    let (neg, num) = match num.strip_prefix('-') {
        Some(rest) => (true, rest),
        None => (false, num.strip_prefix('+').unwrap_or(num)),
    };
    let (int, frac) = num.split_once('.').unwrap_or((num, ""));
    if (int.is_empty() && frac.is_empty())
        || !int.bytes().chain(frac.bytes()).all(|b| b.is_ascii_digit())
    {
        return Err(bad());
    }
    let digits = format!("{int}{frac}");
    let digits = digits.trim_start_matches('0');
    if digits.len() > 17 || !(-30..=30).contains(&exp) {
        return Err(SweepError::arg(
            option,
            format!(
                "{what} {text:?} has too many digits or too large an exponent (at most 17 digits, exponent within ±30)"
            ),
        ));
    }
    let m: i128 = if digits.is_empty() {
        0
    } else {
        digits.parse().map_err(|_| bad())?
    };
    Ok(Exact {
        mantissa: if neg { -m } else { m },
        exp: exp - frac.len() as i32,
    })
}

/// The f64 nearest to `num / den` (both exact integers), or None when either is too large for
/// the division of two exact doubles to be the correctly rounded quotient.
fn exact_ratio(num: i128, den: i128) -> Option<f64> {
    const LIMIT: i128 = 1 << 53;
    (num.abs() <= LIMIT && den > 0 && den <= LIMIT).then(|| num as f64 / den as f64)
}

/// The values of `--grid START:STOP:COUNT[:log]`.
///
/// Linear: value_k = (START·(COUNT−1−k) + STOP·k)/(COUNT−1), computed in integers on the
/// decimal digits and divided once (correctly rounded), so the ends are exactly START and STOP
/// as typed and no step is accumulated. `log`: value_k = START·(STOP/START)^(k/(COUNT−1)),
/// each from k directly and rounded to 15 significant digits, the ends exactly START and STOP;
/// START and STOP must be nonzero and of one sign. COUNT = 1 gives START.
///
/// ```
/// let v = sim_runner::sweep::grid_values("0.1:0.4:4").unwrap();
/// assert_eq!(v, vec![0.1, 0.2, 0.3, 0.4]); // the same doubles as typing them
/// let l = sim_runner::sweep::grid_values("1e3:1e5:3:log").unwrap();
/// assert_eq!(l[0], 1e3);
/// assert_eq!(l[2], 1e5);
/// assert!((l[1] - 1e4).abs() < 1e-9);
/// ```
pub fn grid_values(spec: &str) -> Result<Vec<f64>, SweepError> {
    grid_values_for("--grid", spec)
}

fn grid_values_for(option: &str, spec: &str) -> Result<Vec<f64>, SweepError> {
    let form = "START:STOP:COUNT or START:STOP:COUNT:log";
    let parts: Vec<&str> = spec.split(':').map(str::trim).collect();
    let log = match parts.as_slice() {
        [_, _, _] => false,
        [_, _, _, "log"] => true,
        [_, _, _, other] => {
            return Err(SweepError::arg(
                option,
                format!("{other:?} is not 'log' (expected {form})"),
            ));
        }
        _ => {
            return Err(SweepError::arg(option, format!("{spec:?} is not {form}")));
        }
    };
    let a = parse_exact(option, "START", parts[0])?;
    let b = parse_exact(option, "STOP", parts[1])?;
    let count: i64 = parts[2]
        .parse()
        .map_err(|_| SweepError::arg(option, format!("COUNT {:?} is not an integer", parts[2])))?;
    if count < 1 {
        return Err(SweepError::arg(
            option,
            format!("COUNT {count} must be at least 1"),
        ));
    }
    if count as u64 > MAX_RUNS {
        return Err(SweepError::arg(
            option,
            format!("COUNT {count} is more than {MAX_RUNS}"),
        ));
    }
    let c = count as i128;
    let e = a.exp.min(b.exp);
    let lift = |x: Exact| x.mantissa * 10i128.pow((x.exp - e) as u32);
    let (ai, bi) = (lift(a), lift(b));
    let scale_num = if e > 0 { 10i128.pow(e as u32) } else { 1 };
    let scale_den = if e < 0 { 10i128.pow((-e) as u32) } else { 1 };
    let too_many = || {
        SweepError::arg(
            option,
            format!(
                "{spec:?}: START, STOP and COUNT have too many digits together for exact values"
            ),
        )
    };
    let endpoint = |x: i128| exact_ratio(x * scale_num, scale_den).ok_or_else(too_many);
    let (va, vb) = (endpoint(ai)?, endpoint(bi)?);
    if count == 1 {
        return Ok(vec![va]);
    }
    if log {
        if ai == 0 || bi == 0 || (ai < 0) != (bi < 0) {
            return Err(SweepError::arg(
                option,
                format!(
                    "a log grid from {} to {} passes through 0 (START and STOP must be nonzero and of one sign)",
                    parts[0], parts[1]
                ),
            ));
        }
        let sign = if ai < 0 { -1.0 } else { 1.0 };
        let (la, lb) = (va.abs().ln(), vb.abs().ln());
        let m = (count - 1) as f64;
        return Ok((0..count)
            .map(|k| match k {
                0 => va,
                k if k == count - 1 => vb,
                // Rounded to 15 significant digits, so that exact powers come out exact
                // (0.25:8:6:log gives 2, not 1.9999999999999998); the others are irrational
                // anyway and lose nothing that matters.
                k => {
                    let v = sign * (la + (lb - la) * (k as f64 / m)).exp();
                    format!("{v:.14e}").parse().unwrap_or(v)
                }
            })
            .collect());
    }
    (0..c)
        .map(|k| {
            let num = (ai * (c - 1 - k) + bi * k)
                .checked_mul(scale_num)
                .ok_or_else(too_many)?;
            let den = (c - 1).checked_mul(scale_den).ok_or_else(too_many)?;
            exact_ratio(num, den).ok_or_else(too_many)
        })
        .collect()
}

/// Parses `--grid PATH=START:STOP:COUNT[:log]` (see [`grid_values`]).
pub fn parse_grid(text: &str) -> Result<Axis, SweepError> {
    const F: &str = "--grid";
    let (path, rhs) = split_assignment(F, text, "PATH=START:STOP:COUNT[:log]")?;
    let segs = parse_path(F, path)?;
    let values = grid_values_for(&format!("{F} {path}"), rhs)?;
    Ok(Axis {
        path: render(&segs),
        values: values.into_iter().map(number_value).collect(),
        option: F,
    })
}

/// The swept parameters of a sweep, checked against its base scenario, and their points.
#[derive(Clone, Debug, PartialEq)]
pub struct Points {
    axes: Vec<Axis>,
    segs: Vec<Vec<Seg>>,
    base: Value,
    count: u64,
}

/// The scenario's message on one line, without serde's " at line L column C" (a position in the
/// generated JSON, not in the user's file).
fn one_line(s: &str) -> String {
    let mut out = s.split_whitespace().collect::<Vec<_>>().join(" ");
    while let Some(i) = out.find(" at line ") {
        let rest = &out[i + " at line ".len()..];
        let end = rest
            .find(" column ")
            .map(|j| j + " column ".len())
            .and_then(|j| {
                let digits = rest[j..].bytes().take_while(u8::is_ascii_digit).count();
                (digits > 0
                    && rest[..j - " column ".len()]
                        .bytes()
                        .all(|b| b.is_ascii_digit()))
                .then_some(j + digits)
            });
        match end {
            Some(e) => out.replace_range(i..i + " at line ".len() + e, ""),
            None => break,
        }
    }
    out
}

fn value_text(v: &Value) -> String {
    v.to_string()
}

impl Points {
    /// Checks the axes against `base`: distinct, non-overlapping paths, none under
    /// `faults.rho` (use `--rho`), and every value of every axis gives a valid scenario; when
    /// there is more than one axis, every point of the product is checked too. Errors name the
    /// option, the path and the value.
    pub fn new(base: &Scenario, axes: Vec<Axis>) -> Result<Points, SweepError> {
        let json = expanded_json(base);
        let mut segs: Vec<Vec<Seg>> = Vec::with_capacity(axes.len());
        for a in &axes {
            let option = format!("{} {}", a.option, a.path);
            let s = parse_path(a.option, &a.path)?;
            if a.values.is_empty() {
                return Err(SweepError::arg(&option, "empty list of values"));
            }
            if matches!(s.as_slice(), [Seg::Key(f), Seg::Key(r), ..] if f == "faults" && r == "rho")
            {
                return Err(SweepError::arg(
                    &option,
                    "the fault vectors are swept with --rho or --rho-grid, not --set/--grid",
                ));
            }
            for (b, other) in axes.iter().zip(&segs) {
                let (short, long) = if other.len() <= s.len() {
                    (other, &s)
                } else {
                    (&s, other)
                };
                if long[..short.len()] == short[..] {
                    return Err(SweepError::arg(
                        &option,
                        format!(
                            "two options on the same path ({} {} and {option})",
                            b.option, b.path
                        ),
                    ));
                }
            }
            segs.push(s);
        }
        let mut count: u64 = 1;
        for a in &axes {
            count = count.saturating_mul(a.values.len() as u64);
        }
        let points = Points {
            axes,
            segs,
            base: json,
            count,
        };
        // Each value on its own first, so the error names exactly the option and value.
        for (k, a) in points.axes.iter().enumerate() {
            for v in &a.values {
                let mut j = points.base.clone();
                points.check(&mut j, &[(k, v)])?;
            }
        }
        if points.axes.len() > 1 && count <= MAX_RUNS {
            for p in 0..count {
                let mut j = points.base.clone();
                let assign: Vec<(usize, &Value)> = points
                    .digits(p)
                    .into_iter()
                    .enumerate()
                    .map(|(k, d)| (k, &points.axes[k].values[d]))
                    .collect();
                points.check(&mut j, &assign)?;
            }
        }
        Ok(points)
    }

    /// No swept parameter: one point, the base scenario.
    pub fn none(base: &Scenario) -> Points {
        Points {
            axes: Vec::new(),
            segs: Vec::new(),
            base: expanded_json(base),
            count: 1,
        }
    }

    fn check(&self, j: &mut Value, assign: &[(usize, &Value)]) -> Result<Scenario, SweepError> {
        let label = || {
            assign
                .iter()
                .map(|(k, v)| {
                    format!(
                        "{} {}={}",
                        self.axes[*k].option,
                        self.axes[*k].path,
                        value_text(v)
                    )
                })
                .collect::<Vec<_>>()
                .join(", ")
        };
        for (k, v) in assign {
            set_path(j, &self.segs[*k], (*v).clone()).map_err(|m| SweepError::arg(&label(), m))?;
        }
        let text = serde_json::to_string(j).expect("JSON always serializes");
        Scenario::from_json_str(&text)
            .map_err(|e| SweepError::arg(&label(), one_line(&e.to_string())))
    }

    /// The axes, in point order (first slowest).
    pub fn axes(&self) -> &[Axis] {
        &self.axes
    }

    /// Number of points (the product of the axes' lengths; 1 without axes).
    pub fn count(&self) -> u64 {
        self.count
    }

    fn digits(&self, point: u64) -> Vec<usize> {
        let mut d = vec![0usize; self.axes.len()];
        let mut rest = point;
        for (k, a) in self.axes.iter().enumerate().rev() {
            let len = a.values.len() as u64;
            d[k] = (rest % len) as usize;
            rest /= len;
        }
        d
    }

    /// The scenario of point `index` (0-based, `< count()`).
    pub fn scenario(&self, index: u64) -> Result<Scenario, SweepError> {
        let mut j = self.base.clone();
        let assign: Vec<(usize, &Value)> = self
            .digits(index)
            .into_iter()
            .enumerate()
            .map(|(k, d)| (k, &self.axes[k].values[d]))
            .collect();
        self.check(&mut j, &assign)
    }
}

/// The values of point `index` of `axes` (first axis slowest) as `{path: value}`.
pub fn point_values(axes: &[Axis], index: u64) -> Map<String, Value> {
    let mut out = Map::new();
    let mut rest = index;
    for a in axes.iter().rev() {
        let len = a.values.len().max(1) as u64;
        out.insert(a.path.clone(), a.values[(rest % len) as usize].clone());
        rest /= len;
    }
    out
}
