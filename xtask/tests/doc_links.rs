//! The repository documents itself in `docs/`, and code comments point at its sections
//! (`docs/model.md#error-model`). This test keeps those pointers true: every `docs/<page>.md`
//! and `docs/<page>.md#<anchor>` written anywhere in the sources, and every relative Markdown
//! link between the pages, must name an existing page and an anchor that page defines (an
//! explicit `<a id="…">` or a heading's GitHub-style slug).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .canonicalize()
        .expect("workspace root")
}

/// GitHub's heading slug: lower case, letters, digits, `-` and `_` kept, spaces to `-`, the
/// rest dropped.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .collect()
}

fn anchors(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for line in text.lines() {
        if let Some(h) = line.strip_prefix('#') {
            out.insert(slug(h.trim_start_matches('#')));
        }
        let mut rest = line;
        while let Some(k) = rest.find("<a id=\"") {
            rest = &rest[k + 7..];
            if let Some(e) = rest.find('"') {
                out.insert(rest[..e].to_string());
                rest = &rest[e..];
            }
        }
    }
    out
}

fn is_name_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '-' || c == '_'
}

/// (page, anchor) of every `docs/<page>.md[#anchor]` in `text`.
fn doc_refs(text: &str) -> Vec<(String, Option<String>)> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(k) = rest.find("docs/") {
        rest = &rest[k + 5..];
        let name: String = rest.chars().take_while(|&c| is_name_char(c)).collect();
        let after = &rest[name.len()..];
        let Some(after) = after.strip_prefix(".md") else {
            continue;
        };
        let anchor = after
            .strip_prefix('#')
            .map(|a| {
                a.chars()
                    .take_while(|&c| is_name_char(c))
                    .collect::<String>()
            })
            .filter(|a| !a.is_empty());
        out.push((format!("{name}.md"), anchor));
    }
    out
}

/// (target, anchor) of every relative Markdown link `](target.md#anchor)` or `](#anchor)`.
fn md_links(text: &str) -> Vec<(String, Option<String>)> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(k) = rest.find("](") {
        rest = &rest[k + 2..];
        let Some(e) = rest.find(')') else { break };
        let link = &rest[..e];
        if link.contains("://") || link.starts_with("mailto:") {
            continue;
        }
        let (path, anchor) = match link.split_once('#') {
            Some((p, a)) => (p, Some(a.to_string())),
            None => (link, None),
        };
        if path.is_empty() || path.ends_with(".md") {
            out.push((path.to_string(), anchor));
        }
    }
    out
}

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if p.is_dir() {
            if name == "target" || (name.starts_with('.') && name != ".ci") {
                continue;
            }
            sources(&p, out);
        } else if [".rs", ".md", ".toml", ".py", ".sh"]
            .iter()
            .any(|x| name.ends_with(x))
            || name == "run"
        {
            out.push(p);
        }
    }
}

#[test]
fn every_docs_reference_names_a_page_and_an_anchor_that_exist() {
    let root = root();
    let mut pages: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for e in std::fs::read_dir(root.join("docs"))
        .expect("docs/")
        .flatten()
    {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.ends_with(".md") {
            let text = std::fs::read_to_string(e.path()).expect("page");
            pages.insert(name, anchors(&text));
        }
    }
    assert!(pages.len() >= 8, "docs pages: {:?}", pages.keys());

    let mut files = Vec::new();
    sources(&root, &mut files);
    let mut bad = Vec::new();
    let mut checked = 0;
    for f in &files {
        let Ok(text) = std::fs::read_to_string(f) else {
            continue;
        };
        let rel = f.strip_prefix(&root).unwrap_or(f).display().to_string();
        let mut check = |page: &str, anchor: Option<&str>, how: &str| {
            checked += 1;
            match (pages.get(page), anchor) {
                (None, _) => bad.push(format!(
                    "{rel}: {how} names docs/{page}, which does not exist"
                )),
                (Some(a), Some(x)) if !a.contains(x) => {
                    bad.push(format!("{rel}: {how} docs/{page}#{x}: no such anchor"))
                }
                _ => {}
            }
        };
        for (page, anchor) in doc_refs(&text) {
            check(&page, anchor.as_deref(), "reference");
        }
        // Relative links between the pages of docs/.
        if let Some(page) = rel.strip_prefix("docs/").filter(|p| p.ends_with(".md")) {
            for (target, anchor) in md_links(&text) {
                let target = if target.is_empty() {
                    page.to_string()
                } else if let Some(t) = target.strip_prefix("../") {
                    if !root.join(t).exists() {
                        check(&target, None, "link to");
                    }
                    continue;
                } else {
                    target
                };
                check(&target, anchor.as_deref(), "link to");
            }
        }
    }
    assert!(
        checked > 50,
        "only {checked} references found: is the scan broken?"
    );
    assert!(
        bad.is_empty(),
        "{} broken docs references:\n{}",
        bad.len(),
        bad.join("\n")
    );
}

#[test]
fn slugs_follow_github() {
    assert_eq!(slug(" 4. Metrics"), "4-metrics");
    assert_eq!(slug("`train` (plant)"), "train-plant");
    assert_eq!(
        slug("Table 3: position error [m]"),
        "table-3-position-error-m"
    );
    let a = anchors("## 1. What is solved\n<a id=\"theorem-2\"></a>\n");
    assert!(a.contains("theorem-2") && a.contains("1-what-is-solved"));
    assert_eq!(
        doc_refs("see docs/model.md#error-model, docs/report.md and docs/x"),
        vec![
            ("model.md".to_string(), Some("error-model".to_string())),
            ("report.md".to_string(), None)
        ]
    );
}
