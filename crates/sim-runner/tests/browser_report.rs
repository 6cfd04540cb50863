//! index.html in a real browser: headless Chromium (Debian's `chromium`, installed by
//! `scripts/browser/install-chromium.sh`) loads the paper run's page, a check script measures
//! every figure, and the page is rendered to a PNG.
//!
//! Without Chromium (`CHROMIUM=/path/to/chromium` overrides the search of `chromium` and
//! `chromium-browser` on PATH) the browser part is skipped, saying so, except under `CI=true`,
//! where it fails (`.ci/run` installs Chromium). Every browser start has a time limit.

use std::io::{Read, Write as _};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use sim_runner::{Scenario, outputs, plot, prepare, report};

#[path = "../../../.ci/real_part.rs"]
mod real_part;

const TIMEOUT: Duration = Duration::from_secs(90);

/// Writes to stderr directly: libtest captures `println!`, and the skip notice must show in
/// CI's log even when the test passes.
macro_rules! say {
    ($($t:tt)*) => {{
        let _ = writeln!(std::io::stderr(), $($t)*);
    }};
}

fn chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    for dir in std::env::split_paths(&path) {
        for name in ["chromium", "chromium-browser"] {
            let p = dir.join(name);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    None
}

/// Runs Chromium headless with `args` and returns its stdout; kills it after [`TIMEOUT`].
fn run_chromium(bin: &Path, profile: &Path, args: &[String]) -> Result<String, String> {
    let _ = std::fs::remove_dir_all(profile);
    std::fs::create_dir_all(profile).map_err(|e| e.to_string())?;
    let mut child = Command::new(bin)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-extensions",
            "--hide-scrollbars",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .map_err(|e| format!("cannot start {}: {e}", bin.display()))?;
    let mut stdout = child.stdout.take().expect("piped stdout");
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = stdout.read_to_string(&mut s);
        s
    });
    let start = Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().map_err(|e| e.to_string())? {
            break st;
        }
        if start.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            let _ = reader.join();
            return Err(format!(
                "chromium did not finish within {TIMEOUT:?}: {args:?}"
            ));
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let out = reader.join().unwrap_or_default();
    if !status.success() {
        return Err(format!("chromium exited with {status}: {args:?}"));
    }
    Ok(out)
}

/// Collects errors from the start of the page on (script errors, failed resource loads,
/// console.error, blocked content).
const CHECK_HEAD: &str = r#"<script>
window.__errors = [];
addEventListener('error', e => __errors.push('error: ' + (e.message || (e.target && (e.target.src || e.target.href || e.target.tagName)) || e.type)), true);
addEventListener('securitypolicyviolation', e => __errors.push('csp: ' + e.blockedURI));
const __ce = console.error; console.error = (...a) => { __errors.push('console: ' + a.join(' ')); __ce(...a); };
</script>"#;

/// After load: one record per figure (its id, the bounding box of its graphic, its caption),
/// the sections present and every resource fetched, written as JSON into `<pre id="check">`.
const CHECK_TAIL: &str = r#"<script>
addEventListener('load', () => {
  const figs = [...document.querySelectorAll('figure')].map(f => {
    const g = f.querySelector('svg, img');
    const r = g ? g.getBoundingClientRect() : {width: 0, height: 0};
    const broken = g && g.tagName === 'IMG' && !(g.complete && g.naturalWidth > 0);
    const cap = f.querySelector('figcaption');
    return {id: f.id, w: r.width, h: r.height, broken: !!broken, caption: cap ? cap.textContent : ''};
  });
  const out = {
    errors: __errors,
    figures: figs,
    sections: [...document.querySelectorAll('h2[id]')].map(h => h.id),
    tables: document.querySelectorAll('table').length,
    resources: performance.getEntriesByType('resource').map(r => r.name),
    parsererrors: document.querySelectorAll('parsererror').length,
  };
  const pre = document.createElement('pre');
  pre.id = 'check';
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});
</script>"#;

fn check_json(dom: &str) -> serde_json::Value {
    let start = dom
        .find("<pre id=\"check\">")
        .unwrap_or_else(|| panic!("no check result in the DOM (the check script did not run)"))
        + "<pre id=\"check\">".len();
    let end = start + dom[start..].find("</pre>").expect("closing </pre>");
    let text = dom[start..end]
        .replace("&quot;", "\"")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&");
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("check JSON: {e}: {text}"))
}

/// The static checks run always; the browser part needs Chromium.
#[test]
fn index_html_renders_in_chromium_with_every_figure() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let scenario = Scenario::load(&root.join("scenarios/paper.json")).expect("paper scenario");
    let prepared = prepare(&scenario).expect("prepare");
    let (rep, traces) = report::run_report(&prepared, true).expect("run");
    let traces = traces.expect("traces");
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("browser_report");
    let _ = std::fs::remove_dir_all(&dir);
    outputs::write_outputs(&dir, &rep, Some(&traces), true).expect("write outputs");
    let expected: Vec<String> = plot::figures(&traces)
        .into_iter()
        .map(|(name, _)| name.trim_end_matches(".svg").to_string())
        .collect();
    assert!(expected.len() >= 14, "{expected:?}");

    // Static: self-contained (no script, nothing fetched from a network address).
    let html = std::fs::read_to_string(dir.join("index.html")).expect("index.html written");
    assert!(!html.contains("<script"), "index.html has a script");
    let outside = html
        .replace("xmlns=\"http://www.w3.org/2000/svg\"", "")
        .matches("://")
        .count();
    assert_eq!(outside, 0, "index.html refers to a URL");

    // Every relative link names a file written beside the page.
    let mut links = 0;
    for part in html.split("href=\"").skip(1) {
        let href = &part[..part.find('"').expect("closing quote")];
        if !href.starts_with('#') {
            links += 1;
            assert!(dir.join(href).is_file(), "link to {href}, not written");
        }
    }
    assert!(links >= 2, "links to report.json and traces.csv");
    for id in &expected {
        assert!(
            html.contains(&format!("<figure id=\"{id}\">")),
            "figure {id} missing"
        );
    }

    let Some(bin) = chromium() else {
        return real_part::missing(
            "chromium",
            "no chromium on PATH, the browser part of browser_report did not run (the static checks of index.html did); \
             install it with scripts/browser/install-chromium.sh, or set CHROMIUM",
        );
    };

    // The page with the check script around it, beside the original (same relative paths).
    let head = html.find("<head>").expect("<head>") + "<head>".len();
    let body_end = html.rfind("</body>").expect("</body>");
    let check = format!(
        "{}{CHECK_HEAD}{}{CHECK_TAIL}{}",
        &html[..head],
        &html[head..body_end],
        &html[body_end..]
    );
    let check_path = dir.join("check.html");
    std::fs::write(&check_path, check).expect("write check.html");
    let url = |p: &Path| format!("file://{}", p.canonicalize().expect("canonical").display());
    let profile = dir.join("chromium-profile");
    let t0 = Instant::now();
    let dom = run_chromium(
        &bin,
        &profile,
        &[
            "--window-size=1200,900".into(),
            "--dump-dom".into(),
            url(&check_path),
        ],
    )
    .expect("chromium --dump-dom");
    let c = check_json(&dom);
    say!("chromium --dump-dom: {:.2} s", t0.elapsed().as_secs_f64());

    assert_eq!(
        c["errors"].as_array().map(Vec::len),
        Some(0),
        "{}",
        c["errors"]
    );
    assert_eq!(c["parsererrors"], 0);
    let resources = c["resources"].as_array().expect("resources");
    assert!(resources.is_empty(), "the page fetched {resources:?}");
    let figs = c["figures"].as_array().expect("figures");
    let ids: Vec<&str> = figs.iter().filter_map(|f| f["id"].as_str()).collect();
    assert_eq!(ids, expected, "figures on the page");
    for f in figs {
        let (w, h) = (
            f["w"].as_f64().unwrap_or(0.0),
            f["h"].as_f64().unwrap_or(0.0),
        );
        assert!(w > 100.0 && h > 50.0, "figure {} has size {w}×{h}", f["id"]);
        assert_eq!(f["broken"], false, "{}", f["id"]);
        assert!(
            f["caption"].as_str().is_some_and(|s| s.len() > 10),
            "{}",
            f["id"]
        );
    }
    let sections: Vec<&str> = c["sections"]
        .as_array()
        .expect("sections")
        .iter()
        .filter_map(|s| s.as_str())
        .collect();
    for s in [
        "paper-comparison",
        "metrics",
        "synthesis",
        "figures",
        "scenario",
    ] {
        assert!(sections.contains(&s), "section {s} missing: {sections:?}");
    }
    assert!(
        c["tables"].as_u64().unwrap_or(0) >= 4,
        "tables: {}",
        c["tables"]
    );

    // The unmodified page rendered to a PNG, tall enough for the whole page.
    let png = dir.join("index.png");
    let t1 = Instant::now();
    run_chromium(
        &bin,
        &profile,
        &[
            "--window-size=1200,9000".into(),
            format!("--screenshot={}", png.display()),
            url(&dir.join("index.html")),
        ],
    )
    .expect("chromium --screenshot");
    let bytes = std::fs::read(&png).expect("PNG written");
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "not a PNG");
    let dim = |k: usize| u32::from_be_bytes(bytes[k..k + 4].try_into().expect("4 bytes"));
    let (w, h) = (dim(16), dim(20));
    assert!(w >= 1000 && h >= 1000, "PNG {w}×{h}");
    assert!(
        bytes.len() > 50_000,
        "PNG of {} bytes: blank page?",
        bytes.len()
    );
    say!(
        "chromium --screenshot: {} ({w}×{h}, {} bytes) in {:.2} s",
        png.display(),
        bytes.len(),
        t1.elapsed().as_secs_f64()
    );
    real_part::used(
        "chromium",
        &format!(
            "crates/sim-runner/tests/browser_report.rs, {} measured the paper page's figures and rendered it ({w}×{h} PNG)",
            bin.display()
        ),
    );
}
