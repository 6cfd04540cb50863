//! sim-runner's modules import downwards only (ARCHITECTURE.md, "sim-runner's layers").
//!
//! The test reads `src/`, finds every path a module uses (`use` trees and inline paths from
//! `crate::`, `super::`, `self::` or a child module; test modules, comments, strings and
//! `pub use` re-exports left out) and resolves each to the module that defines the item,
//! following re-exports. A use from module `a` of an item of module `b` is an edge between the
//! two children of their common ancestor on the way to `a` and to `b` (or between a module and
//! its ancestor). It asserts:
//! - the top-level modules are those of [`LAYERS`], and an edge never points to a higher layer;
//! - under every module, its children and itself form no circle (no two modules import each
//!   other, directly or round a loop), except the circles of [`KNOWN_CIRCLES`], which must still
//!   exist (the list can only shrink).

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The top-level modules, bottom layer first: a module may use its own layer (without a
/// circle) and the layers below it.
const LAYERS: &[&[&str]] = &[
    // Foundations (`base/`): the scenario error, instruction sets, per-unit values.
    &["base"],
    // The blocks (`blocks/`: drive and limiter, disturbance, the controller's drive and encoder
    // models, sensors, random streams), the generic kernel (`kernel/`) and what a run records
    // (`metrics/`: metrics, deployment metrics, traces).
    &["blocks", "kernel", "metrics"],
    // The scenario file, its defaults and validation (`config/`).
    &["config"],
    // Preparing and running designs: every loop (`runner/`).
    &["runner"],
    // Reports, figures, the run page, writing outputs (`output/`).
    &["output"],
    // Monte Carlo sweeps (`sweep/`).
    &["sweep"],
];

/// Circles still to be removed, each as its modules (sorted). None is left: the last,
/// `runner::sampled` ↔ `runner::sampled::fixed`, went when the dispatch took the choice of the
/// sampled loop (`runner/dispatch.rs`).
const KNOWN_CIRCLES: &[&[&str]] = &[];

type Key = Vec<String>;

fn name(k: &[String]) -> String {
    if k.is_empty() {
        "crate".into()
    } else {
        k.join("::")
    }
}

/// Every module file below `src`, by module path.
fn modules(src: &Path) -> BTreeMap<Key, String> {
    fn walk(dir: &Path, src: &Path, out: &mut BTreeMap<Key, String>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(&path, src, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let rel = path.strip_prefix(src).unwrap().with_extension("");
                let mut key: Key = rel
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect();
                if key == ["lib"] || key.last().is_some_and(|l| l == "mod") {
                    key.pop();
                }
                out.insert(key, std::fs::read_to_string(&path).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(src, src, &mut out);
    out
}

/// The source without comments, string and char literals, `#[cfg(test)]` modules, and with
/// `pub(in path)` written `pub(restricted)` (its path is no use).
fn strip(src: &str) -> String {
    let c: Vec<char> = src.chars().collect();
    let mut out = String::with_capacity(src.len());
    let mut i = 0;
    let at = |i: usize, s: &str| {
        s.chars()
            .enumerate()
            .all(|(k, ch)| c.get(i + k) == Some(&ch))
    };
    while i < c.len() {
        if at(i, "//") {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if at(i, "/*") {
            i += 2;
            while i < c.len() && !at(i, "*/") {
                i += 1;
            }
            i += 2;
        } else if c[i] == 'r'
            && (at(i + 1, "\"") || at(i + 1, "#"))
            && !(i > 0 && (c[i - 1].is_alphanumeric() || c[i - 1] == '_'))
        {
            let mut j = i + 1;
            while c.get(j) == Some(&'#') {
                j += 1;
            }
            if c.get(j) != Some(&'"') {
                out.push(c[i]);
                i += 1;
                continue;
            }
            let close: String = std::iter::once('"')
                .chain(std::iter::repeat_n('#', j - i - 1))
                .collect();
            i = j + 1;
            while i < c.len() && !at(i, &close) {
                i += 1;
            }
            i += close.chars().count();
            out.push_str("\"\"");
        } else if c[i] == '"' {
            i += 1;
            while i < c.len() && c[i] != '"' {
                if c[i] == '\\' {
                    i += 1;
                }
                i += 1;
            }
            i += 1;
            out.push_str("\"\"");
        } else if c[i] == '\'' && (c.get(i + 2) == Some(&'\'') || c.get(i + 1) == Some(&'\\')) {
            // A char literal (a lifetime has no closing quote two characters on).
            i += 2;
            while i < c.len() && c[i] != '\'' {
                i += 1;
            }
            i += 1;
            out.push_str("' '");
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    let mut s = remove_test_items(&out);
    while let Some(p) = s.find("pub(in ") {
        let end = p + s[p..].find(')').unwrap();
        s.replace_range(p..=end, "pub(restricted)");
    }
    s
}

/// The end (index after the closing brace) of the block whose `{` is at `open`.
fn block_end(s: &str, open: usize) -> usize {
    let mut depth = 0;
    for (k, ch) in s[open..].char_indices() {
        match ch {
            '{' => depth += 1,
            '}' => {
                depth -= 1;
                if depth == 0 {
                    return open + k + 1;
                }
            }
            _ => {}
        }
    }
    s.len()
}

fn remove_test_items(s: &str) -> String {
    let mut s = s.to_string();
    while let Some(p) = s.find("#[cfg(test)]") {
        let rest = &s[p + "#[cfg(test)]".len()..];
        let item = rest.trim_start();
        let start = s.len() - item.len();
        // The item: to its `;` or its block, whichever comes first.
        let semi = item.find(';').unwrap_or(item.len());
        let brace = item.find('{').unwrap_or(item.len());
        let end = if semi < brace {
            start + semi + 1
        } else {
            block_end(&s, start + brace)
        };
        s.replace_range(p..end, "");
    }
    s
}

fn is_ident(ch: char) -> bool {
    ch.is_alphanumeric() || ch == '_'
}

/// Tokens: identifiers, `::` and single punctuation characters.
fn tokens(s: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut it = s.char_indices().peekable();
    while let Some((i, ch)) = it.next() {
        if is_ident(ch) {
            let mut w = String::from(ch);
            while let Some(&(_, c)) = it.peek() {
                if !is_ident(c) {
                    break;
                }
                w.push(c);
                it.next();
            }
            out.push((i, w));
        } else if ch == ':' && it.peek().is_some_and(|&(_, c)| c == ':') {
            it.next();
            out.push((i, "::".into()));
        } else if !ch.is_whitespace() {
            out.push((i, ch.to_string()));
        }
    }
    out
}

/// The paths of the use tree starting at token `i`; returns them and the index after it.
fn use_tree(t: &[(usize, String)], mut i: usize, prefix: &[String]) -> (Vec<Key>, usize) {
    let mut path = prefix.to_vec();
    loop {
        match t.get(i).map(|x| x.1.as_str()) {
            Some("{") => {
                let mut all = Vec::new();
                i += 1;
                loop {
                    if t.get(i).is_some_and(|x| x.1 == "}") {
                        return (all, i + 1);
                    }
                    let (sub, j) = use_tree(t, i, &path);
                    all.extend(sub);
                    i = j;
                    match t.get(i).map(|x| x.1.as_str()) {
                        Some(",") => i += 1,
                        Some("}") => return (all, i + 1),
                        _ => return (all, i),
                    }
                }
            }
            Some("*") => {
                path.push("*".into());
                return (vec![path], i + 1);
            }
            Some(w) if w.chars().all(is_ident) => {
                path.push(w.into());
                i += 1;
                if t.get(i).is_some_and(|x| x.1 == "::") {
                    i += 1;
                    continue;
                }
                if t.get(i).is_some_and(|x| x.1 == "as") {
                    i += 2;
                }
                return (vec![path], i);
            }
            _ => return (vec![path], i),
        }
    }
}

/// Inline (non-test) `mod name { … }` blocks: (start, end, name).
fn inline_mods(s: &str, t: &[(usize, String)]) -> Vec<(usize, usize, String)> {
    let mut out = Vec::new();
    for w in t.windows(3) {
        if w[0].1 == "mod" && w[2].1 == "{" {
            out.push((w[0].0, block_end(s, w[2].0), w[1].1.clone()));
        }
    }
    out
}

/// One use of a path: the path, whether it is a `pub use` re-export, and the inline modules
/// it is written in.
struct Use {
    path: Key,
    reexport: bool,
    inline: Vec<String>,
}

fn uses(s: &str, children: &BTreeSet<String>) -> Vec<Use> {
    let t = tokens(s);
    let mods = inline_mods(s, &t);
    let inline_at = |o: usize| -> Vec<String> {
        mods.iter()
            .filter(|m| m.0 <= o && o < m.1)
            .map(|m| m.2.clone())
            .collect()
    };
    let mut out = Vec::new();
    let mut in_use = vec![false; t.len()];
    let mut i = 0;
    while i < t.len() {
        if t[i].1 == "use" {
            // `pub use` / `pub(…) use`: a re-export.
            let reexport = (i >= 1 && t[i - 1].1 == "pub")
                || (i >= 4 && t[i - 1].1 == ")" && t[i - 4].1 == "pub");
            let (paths, j) = use_tree(&t, i + 1, &[]);
            for k in i..j.min(t.len()) {
                in_use[k] = true;
            }
            for path in paths {
                out.push(Use {
                    path,
                    reexport,
                    inline: inline_at(t[i].0),
                });
            }
            i = j.max(i + 1);
        } else {
            i += 1;
        }
    }
    // Inline paths: a run of `ident :: ident …` outside `use` declarations; not a method's
    // turbofish (`x.fixed::<N, NX>()`, `fixed` being also a child module's name).
    let mut i = 0;
    while i < t.len() {
        let starts = !in_use[i]
            && t[i].1.chars().all(is_ident)
            && t.get(i + 1).is_some_and(|x| x.1 == "::")
            && t.get(i + 2).is_some_and(|x| x.1 != "<")
            && !(i > 0 && (t[i - 1].1 == "::" || t[i - 1].1 == "."));
        if !starts {
            i += 1;
            continue;
        }
        let mut path = vec![t[i].1.clone()];
        let mut j = i + 1;
        while t.get(j).is_some_and(|x| x.1 == "::")
            && t.get(j + 1).is_some_and(|x| x.1.chars().all(is_ident))
        {
            path.push(t[j + 1].1.clone());
            j += 2;
        }
        out.push(Use {
            path,
            reexport: false,
            inline: inline_at(t[i].0),
        });
        i = j;
    }
    out.retain(|u| {
        let first = u.path[0].as_str();
        matches!(first, "crate" | "super" | "self") || children.contains(first)
    });
    out
}

struct Crate {
    files: BTreeMap<Key, String>,
}

impl Crate {
    fn children(&self, key: &[String]) -> BTreeSet<String> {
        self.files
            .keys()
            .filter(|k| k.len() == key.len() + 1 && k[..key.len()] == *key)
            .map(|k| k[key.len()].clone())
            .collect()
    }

    /// `name → path` of a module's re-exports.
    fn reexports(&self, key: &[String]) -> BTreeMap<String, Key> {
        uses(&self.files[key], &self.children(key))
            .into_iter()
            .filter(|u| u.reexport && u.inline.is_empty())
            .filter_map(|u| Some((u.path.last()?.clone(), u.path)))
            .collect()
    }

    /// The module that defines the item `path` names, written in module `from` (inside its
    /// inline modules `inline`).
    fn resolve(&self, from: &[String], inline: usize, path: &[String], depth: usize) -> Key {
        let mut cur: Key = from.to_vec();
        let mut segs = path;
        // Inline modules are part of their file: `super` from one of them first leaves it.
        let mut inline = inline;
        match segs[0].as_str() {
            "crate" => {
                cur.clear();
                segs = &segs[1..];
            }
            _ => {
                while let Some(s) = segs.first() {
                    match s.as_str() {
                        "super" if inline > 0 => inline -= 1,
                        "super" => {
                            cur.pop();
                        }
                        "self" => {}
                        _ => break,
                    }
                    segs = &segs[1..];
                }
            }
        }
        while let Some(s) = segs.first() {
            let mut next = cur.clone();
            next.push(s.clone());
            if !self.files.contains_key(&next) {
                break;
            }
            cur = next;
            segs = &segs[1..];
        }
        if let Some(item) = segs.first()
            && depth < 16
            && item != "*"
            && let Some(target) = self.reexports(&cur).get(item)
            && target.as_slice() != path
        {
            return self.resolve(&cur.clone(), 0, &target.clone(), depth + 1);
        }
        cur
    }

    /// Every (user module, defining module) pair, test code and re-exports left out.
    fn edges(&self) -> BTreeSet<(Key, Key)> {
        let mut out = BTreeSet::new();
        for (key, text) in &self.files {
            for u in uses(text, &self.children(key)) {
                if u.reexport {
                    continue;
                }
                let to = self.resolve(key, u.inline.len(), &u.path, 0);
                if to != *key {
                    out.insert((key.clone(), to));
                }
            }
        }
        out
    }
}

/// The edge between the modules that `from` and `to` hang from, below their common ancestor
/// (or the ancestor itself when one contains the other).
fn level_edge(from: &[String], to: &[String]) -> (Key, Key) {
    let c = from.iter().zip(to).take_while(|(a, b)| a == b).count();
    let side = |k: &[String]| -> Key { k[..(c + 1).min(k.len())].to_vec() };
    (side(from), side(to))
}

/// The circles (strongly connected components of more than one module) of a graph.
fn circles(edges: &BTreeMap<(Key, Key), Vec<String>>) -> Vec<BTreeSet<Key>> {
    let nodes: BTreeSet<Key> = edges
        .keys()
        .flat_map(|(a, b)| [a.clone(), b.clone()])
        .collect();
    let reach = |start: &Key| -> BTreeSet<Key> {
        let mut seen = BTreeSet::new();
        let mut stack = vec![start.clone()];
        while let Some(v) = stack.pop() {
            for (a, b) in edges.keys() {
                if *a == v && seen.insert(b.clone()) {
                    stack.push(b.clone());
                }
            }
        }
        seen
    };
    let reachable: BTreeMap<Key, BTreeSet<Key>> =
        nodes.iter().map(|n| (n.clone(), reach(n))).collect();
    let mut out: Vec<BTreeSet<Key>> = Vec::new();
    for n in &nodes {
        let scc: BTreeSet<Key> = nodes
            .iter()
            .filter(|m| *m == n || (reachable[n].contains(*m) && reachable[*m].contains(n)))
            .cloned()
            .collect();
        if scc.len() > 1 && !out.contains(&scc) {
            out.push(scc);
        }
    }
    out
}

#[test]
fn modules_import_downwards_only() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let files = modules(&src)
        .into_iter()
        .map(|(k, text)| (k, strip(&text)))
        .collect();
    let krate = Crate { files };
    let edges = krate.edges();
    assert!(
        edges.len() > 100,
        "only {} uses found: the scan is broken",
        edges.len()
    );

    // The layers of the top-level modules.
    let top: BTreeSet<String> = krate.children(&[]);
    let layered: BTreeSet<String> = LAYERS
        .iter()
        .flat_map(|l| l.iter().map(|s| s.to_string()))
        .collect();
    assert_eq!(
        top, layered,
        "every top-level module is in exactly one of LAYERS"
    );
    let layer = |m: &str| LAYERS.iter().position(|l| l.contains(&m)).unwrap();
    let mut upward = Vec::new();
    for (a, b) in &edges {
        if let (Some(x), Some(y)) = (a.first(), b.first())
            && layer(x) < layer(y)
        {
            upward.push(format!("{} uses {}", name(a), name(b)));
        }
    }
    assert!(upward.is_empty(), "imports up the layers: {upward:#?}");

    // No circles at any level.
    let mut level: BTreeMap<(Key, Key), Vec<String>> = BTreeMap::new();
    for (a, b) in &edges {
        level
            .entry(level_edge(a, b))
            .or_default()
            .push(format!("{} uses {}", name(a), name(b)));
    }
    let found = circles(&level);
    let known: Vec<BTreeSet<Key>> = KNOWN_CIRCLES
        .iter()
        .map(|c| {
            c.iter()
                .map(|m| m.split("::").map(String::from).collect())
                .collect()
        })
        .collect();
    let mut report = Vec::new();
    for c in found.iter().filter(|c| !known.contains(c)) {
        let mut why = Vec::new();
        for ((a, b), w) in &level {
            if c.contains(a) && c.contains(b) {
                why.extend(w.iter().cloned());
            }
        }
        report.push(format!(
            "circle {:?}: {why:#?}",
            c.iter().map(|k| name(k)).collect::<Vec<_>>()
        ));
    }
    assert!(report.is_empty(), "{}", report.join("\n"));
    for k in &known {
        assert!(
            found.contains(k),
            "the known circle {:?} is gone: remove it from KNOWN_CIRCLES",
            k.iter().map(|m| name(m)).collect::<Vec<_>>()
        );
    }
}
