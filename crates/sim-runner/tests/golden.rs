//! Nothing silently changes: every scenario of `scenarios/` gives, bit for bit, the report saved
//! in `tests/data/golden/` before the sampled controller, sensors and actuators were added
//! (`cargo xtask run scenarios/X.json --out DIR` with the release build of main at 7b4bb82).
//! `metro-b6`, the one sampled scenario (controller, sensors, actuators), came with that loop:
//! its report was saved with the release build of main at 0837499, before the sampled loop got
//! its fixed-size form and before batching, so the sampled loop is guarded too.
//!
//! Every leaf of a saved report (every metric of every strategy, per unit, the synthesis, the
//! scenario echo) must be present in the fresh report with the same value: floats are compared
//! by `to_bits`. Keys that the saved report does not have (a strategy or a metric added later)
//! are allowed, so this test only guards what existed.
//!
//! The saved text is read by a small tokenizer and its numbers parsed by `str::parse::<f64>`
//! (correctly rounded), so that no JSON parser's float shortcut can hide or invent a
//! difference of one ulp.

use std::collections::BTreeMap;
use std::path::Path;

use serde_json::Value;
use sim_runner::{Scenario, prepare, run_report};

/// A leaf of a JSON document: its raw text (number, string, literal).
type Leaves = BTreeMap<String, String>;

/// Splits JSON text into its leaves, keyed by path (`a/b/0/c`).
fn leaves(text: &str) -> Leaves {
    struct P<'a> {
        s: &'a [u8],
        i: usize,
        out: Leaves,
    }
    impl P<'_> {
        fn ws(&mut self) {
            while self.i < self.s.len() && self.s[self.i].is_ascii_whitespace() {
                self.i += 1;
            }
        }
        fn string(&mut self) -> String {
            let start = self.i;
            self.i += 1;
            while self.s[self.i] != b'"' {
                if self.s[self.i] == b'\\' {
                    self.i += 1;
                }
                self.i += 1;
            }
            self.i += 1;
            String::from_utf8(self.s[start..self.i].to_vec()).unwrap()
        }
        fn value(&mut self, path: &str) {
            self.ws();
            match self.s[self.i] {
                b'{' => {
                    self.i += 1;
                    loop {
                        self.ws();
                        if self.s[self.i] == b'}' {
                            self.i += 1;
                            break;
                        }
                        let key = self.string();
                        let key = &key[1..key.len() - 1];
                        self.ws();
                        assert_eq!(self.s[self.i], b':');
                        self.i += 1;
                        self.value(&format!("{path}/{key}"));
                        self.ws();
                        if self.s[self.i] == b',' {
                            self.i += 1;
                        }
                    }
                }
                b'[' => {
                    self.i += 1;
                    let mut k = 0;
                    loop {
                        self.ws();
                        if self.s[self.i] == b']' {
                            self.i += 1;
                            break;
                        }
                        self.value(&format!("{path}/{k}"));
                        k += 1;
                        self.ws();
                        if self.s[self.i] == b',' {
                            self.i += 1;
                        }
                    }
                }
                b'"' => {
                    let s = self.string();
                    self.out.insert(path.to_string(), s);
                }
                _ => {
                    let start = self.i;
                    while self.i < self.s.len() && !b",}] \n\r\t".contains(&self.s[self.i]) {
                        self.i += 1;
                    }
                    let raw = std::str::from_utf8(&self.s[start..self.i]).unwrap();
                    self.out.insert(path.to_string(), raw.to_string());
                }
            }
        }
    }
    let mut p = P {
        s: text.as_bytes(),
        i: 0,
        out: Leaves::new(),
    };
    p.value("");
    p.out
}

/// The fresh value at `path` (exact f64s: built by `to_value`, not parsed from text).
fn at<'a>(v: &'a Value, path: &str) -> Option<&'a Value> {
    path.split('/').skip(1).try_fold(v, |v, k| match v {
        Value::Object(m) => m.get(k),
        Value::Array(a) => a.get(k.parse::<usize>().ok()?),
        _ => None,
    })
}

fn check(name: &str) -> usize {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let golden = std::fs::read_to_string(root.join(format!("tests/data/golden/{name}.json")))
        .unwrap_or_else(|e| panic!("golden report of {name}: {e}"));
    let scenario = Scenario::load(&root.join(format!("../../scenarios/{name}.json"))).unwrap();
    let prepared = prepare(&scenario).unwrap();
    let (report, _) = run_report(&prepared, false).unwrap();
    let fresh = serde_json::to_value(&report).unwrap();
    let mut bad = Vec::new();
    let saved = leaves(&golden);
    for (path, raw) in &saved {
        let Some(now) = at(&fresh, path) else {
            bad.push(format!("{path}: missing (was {raw})"));
            continue;
        };
        let same = match now {
            // Integers stay integers; a float leaf must keep its bits.
            Value::Number(x) if x.is_f64() => raw
                .parse::<f64>()
                .is_ok_and(|g| g.to_bits() == x.as_f64().unwrap().to_bits()),
            other => {
                let text = other.to_string();
                text == *raw
            }
        };
        if !same {
            bad.push(format!("{path}: {now} (was {raw})"));
        }
    }
    assert!(
        bad.is_empty(),
        "{name}: {} of {} saved values differ:\n{}",
        bad.len(),
        saved.len(),
        bad.join("\n")
    );
    saved.len()
}

#[test]
fn every_scenario_matches_its_saved_report_bit_for_bit() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut names: Vec<String> = std::fs::read_dir(root.join("tests/data/golden"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert!(names.len() >= 6, "golden reports: {names:?}");
    for name in &names {
        let n = check(name);
        // Each report holds the three strategies' metrics, per unit, and the synthesis.
        assert!(n > 100, "{name}: only {n} values compared");
    }
}

#[test]
fn the_comparison_sees_a_one_ulp_change() {
    let text = r#"{"a": {"b": [1.5, 0.1]}, "s": "ok", "n": null}"#;
    let l = leaves(text);
    assert_eq!(l["/a/b/1"], "0.1");
    assert_eq!(l["/s"], "\"ok\"");
    assert_eq!(l["/n"], "null");
    let x: f64 = l["/a/b/1"].parse().unwrap();
    let next = f64::from_bits(x.to_bits() + 1);
    assert_ne!(x.to_bits(), next.to_bits());
    assert_eq!(
        format!("{next}").parse::<f64>().unwrap().to_bits(),
        next.to_bits()
    );
}
