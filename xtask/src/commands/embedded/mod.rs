//! `cargo xtask embedded [--json]`: builds the firmware of examples/firmware for Cortex-M4F,
//! Cortex-M7, RV32IMAC and wasm32 (one cargo build per target), runs it under QEMU and node,
//! and compares every estimate bit for bit with the host's run of the same reference plant
//! (docs/embedding.md#figures).
//!
//! Per target and row (strategy × m): instructions per step (QEMU `-icount`, calibrated),
//! whether the bits match the host's, the flash of the no-print image of that row, the stack
//! of one step. Writes `target/embedded/report.json` and the table to
//! `target/embedded/table.txt`; `--json` prints that document on stdout instead of the table
//! (the table then goes to stderr).
//!
//! Exit codes: 2 when a tool is missing (naming scripts/embedded/install.sh) or an argument is
//! wrong, before any build; 1 when a build or a run fails, or an estimate differs from the
//! host's, or an observer did not settle (the table is printed first).

mod elf;
mod targets;
mod toolchain;

use crate::error::CliError;
use dobc_fw_reference::{self as reference, Kind, Plant, STEPS};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;
use std::time::{Duration, Instant};
use targets::{IMAGES, Row, STACK_UNIT, TARGETS, Target};
use toolchain::{INSTALL_HINT, RouteChoice, Toolchain};

/// Arguments of `embedded`.
#[derive(clap::Args, Debug)]
pub struct EmbeddedArgs {
    /// Print the report as JSON on stdout (the table goes to stderr).
    #[arg(long)]
    pub json: bool,
    /// Only these targets (cortex-m4f, cortex-m7, riscv32imac, wasm32); repeatable. Default: all.
    #[arg(long = "target", value_name = "NAME")]
    pub targets: Vec<String>,
    /// Which Rust builds the firmware (see scripts/embedded/install.sh).
    #[arg(long, value_enum, default_value = "auto")]
    pub route: RouteChoice,
}

/// One row of the report.
#[derive(Debug, Clone, Serialize)]
pub struct JsonRow {
    /// Target name.
    pub target: &'static str,
    /// `f64` or `f32`.
    pub float: String,
    /// Channels (1 or 4).
    pub m: usize,
    /// `tdobc`, `causal`, `robust`.
    pub strategy: String,
    /// Mean guest instructions per `step` call (None on wasm32: no instruction counter).
    pub instructions_per_step: Option<u64>,
    /// Fewest and most instructions of one step.
    pub instructions_min_max: Option<[u64; 2]>,
    /// Every estimate of the run has the host's bits (hash of all, last estimate, settled error).
    pub bits_match_host: bool,
    /// f64 rows: `max_i |d̂_i − d̂_host,i| / max_i |d_i|` of the last estimate (0 when the bits
    /// match); f32 rows: `max |d̂_f32 − d̂_f64| / max |d|` over every estimate of the run, the
    /// `f64` observer fed the same samples (docs/embedding.md#how-far-f32-is-from-f64).
    pub max_rel_err_vs_f64: f64,
    /// Flash of the row's no-print image (bare metal), or of the wasm module (all rows).
    pub flash_bytes: u64,
    /// Stack of one `step` call below its caller (bare metal).
    pub stack_bytes: Option<u64>,
    /// The no-print image's static RAM (`.data`, `.bss`).
    pub image_static_ram_bytes: Option<u64>,
    /// The no-print image's whole stack (rounded up to 64 bytes).
    pub image_stack_bytes: Option<u64>,
    /// `size_of` the `FixedDiscreteObserver`.
    pub observer_bytes: Option<u64>,
    /// The observer settled on the disturbance (target's run and no-print image).
    pub settled: bool,
}

/// The smallest useful image: one causal observer, m = 1, no printing.
#[derive(Debug, Clone, Serialize)]
pub struct MinImage {
    /// Target.
    pub target: &'static str,
    /// `f64` or `f32` (observer and simulated plant).
    pub float: &'static str,
    /// Flash, bytes.
    pub flash_bytes: u64,
    /// Static RAM, bytes.
    pub static_ram_bytes: u64,
    /// Stack, bytes (rounded up to 64).
    pub stack_bytes: u64,
}

/// `report.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// One row per target, float, m and strategy.
    pub targets: Vec<JsonRow>,
    /// Flash of the smallest useful image on the Cortex-M4F: the smaller of `img-causal-m1`
    /// (`f64`) and `img-causal-m1-f32`.
    pub min_image_flash_bytes: Option<u64>,
    /// That image's figures.
    pub min_image: Option<MinImage>,
    /// Both causal m = 1 images of every bare-metal target.
    pub min_images: Vec<MinImage>,
    /// Samples per run.
    pub steps: u32,
    /// `rustup` or `debian`.
    pub route: &'static str,
    /// The compiler that built the firmware.
    pub rustc: String,
    /// What each target said it is (`core …` line).
    pub cores: Vec<(String, String)>,
    /// Seconds each target took to build and to run.
    pub seconds: Vec<(String, f64, f64)>,
    /// Failed builds or runs.
    pub errors: Vec<String>,
}

/// The host's rows: the same reference loops through the workspace's dobc, `f64` then `f32`.
fn host_rows() -> Vec<Row> {
    fn row<const M: usize, T: dobc::Real>(kind: Kind, o: &reference::Outcome<M, T>) -> Row {
        Row {
            m: M,
            strategy: kind.name().to_string(),
            float: T::NAME.into(),
            hash: o.hash.0,
            d_hat: o.d_hat.iter().map(|v| v.to_f64().to_bits()).collect(),
            settled_err: o.settled_err.to_bits(),
            rel_err: o.rel_err.to_bits(),
            insns: None,
            stack: None,
            observer: None,
        }
    }
    fn rows<const M: usize, const NX: usize>(plant: &Plant<M, NX>, out: &mut Vec<Row>) {
        for kind in Kind::ALL {
            let run = reference::run(plant, kind, STEPS, |ob, dt, X, w| ob.step(dt, X, w, None));
            if let Ok((o, _)) = run {
                out.push(row(kind, &o));
            }
        }
    }
    fn rows_f32<const M: usize, const NX: usize>(plant: &Plant<M, NX>, out: &mut Vec<Row>) {
        for kind in Kind::ALL {
            let run =
                reference::run_f32(plant, kind, STEPS, |ob, dt, X, w| ob.step(dt, X, w, None));
            if let Ok((o, _)) = run {
                out.push(row(kind, &o));
            }
        }
    }
    let mut out = Vec::new();
    rows(&reference::mass_spring(), &mut out);
    rows(&reference::chain4(), &mut out);
    rows_f32(&reference::mass_spring(), &mut out);
    rows_f32(&reference::chain4(), &mut out);
    out
}

/// `max_i |d_i|` of the plant with `m` channels (both halves of a run).
fn d_scale(m: usize) -> f64 {
    if m == 1 {
        reference::mass_spring().d_max()
    } else {
        reference::chain4().d_max()
    }
}

/// `f64` rows: `max_i |d̂_i − d̂_host,i| / max |d|` of the last estimate (0 when the bits
/// match). `f32` rows: the run's own distance to the `f64` observer ([`reference::run_f32`]),
/// which is the distance to the host's `f64` observer since the target's `f64` rows have the
/// host's bits (and the host computes the same figure: `bits_match_host` compares it).
fn rel_err(row: &Row, host: &Row) -> f64 {
    if row.float == "f32" {
        return f64::from_bits(row.rel_err);
    }
    let scale = d_scale(row.m);
    row.d_hat
        .iter()
        .zip(&host.d_hat)
        .map(|(&a, &b)| (f64::from_bits(a) - f64::from_bits(b)).abs() / scale)
        .fold(
            if row.d_hat.len() == host.d_hat.len() {
                0.0
            } else {
                f64::INFINITY
            },
            f64::max,
        )
}

fn selected(names: &[String]) -> Result<Vec<Target>, CliError> {
    if names.is_empty() {
        return Ok(TARGETS.to_vec());
    }
    names
        .iter()
        .map(|n| {
            TARGETS
                .iter()
                .find(|t| t.name == n)
                .copied()
                .ok_or_else(|| {
                    let all: Vec<&str> = TARGETS.iter().map(|t| t.name).collect();
                    CliError::Input(format!(
                        "--target {n:?}: expected one of {}",
                        all.join(", ")
                    ))
                })
        })
        .collect()
}

/// Every program the targets need, checked before any build.
fn check_tools(targets: &[Target]) -> Result<(), CliError> {
    let mut missing: Vec<String> = Vec::new();
    for t in targets {
        let p = t.runner.program();
        if !toolchain::on_path(p) && !missing.iter().any(|m| m.starts_with(p)) {
            missing.push(format!("{p} (for {})", t.name));
        }
    }
    if missing.is_empty() {
        Ok(())
    } else {
        Err(CliError::Input(format!(
            "missing {}; {INSTALL_HINT}",
            missing.join(", ")
        )))
    }
}

/// What one no-print image gave.
struct Image {
    strategy: &'static str,
    m: usize,
    float: &'static str,
    flash: u64,
    ram: u64,
    stack: u64,
    settled: bool,
}

/// What one target gave.
struct TargetResult {
    core: String,
    rows: Vec<Row>,
    images: Vec<Image>,
    /// Size of the wasm module.
    module_bytes: Option<u64>,
    all_settled: bool,
}

const RUN_TIMEOUT: Duration = Duration::from_secs(600);

fn run_target(t: &Target, base: &Path) -> Result<TargetResult, String> {
    let bench = t.bench_program(base);
    let is_wasm = matches!(t.runner, targets::Runner::Node);
    // The bench and the images run at once (QEMU counts instructions, not time: the figures do
    // not depend on what else runs).
    let (bench_run, image_runs) = std::thread::scope(|s| {
        let images: Vec<_> = IMAGES
            .iter()
            .filter(|_| !is_wasm)
            .map(|&(bin, strategy, m, float)| {
                let path = t.out_dir(base).join(bin);
                s.spawn(move || -> Result<_, String> {
                    let sizes = elf::sizes(&path)?;
                    let (status, _) = t.run(&path, RUN_TIMEOUT)?;
                    Ok((bin, strategy, m, float, sizes, status))
                })
            })
            .collect();
        let bench_run = t.run(&bench, RUN_TIMEOUT);
        let image_runs: Vec<_> = images
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err("image thread panicked".into()))
            })
            .collect();
        (bench_run, image_runs)
    });
    let (code, text) = bench_run?;
    let (core, rows) = targets::parse_report(&text)?;
    if rows.is_empty() {
        return Err(format!("no rows in its output:\n{text}"));
    }
    let mut images = Vec::new();
    for run in image_runs {
        let (bin, strategy, m, float, sizes, status) = run?;
        let (stack, settled) = match status {
            1..=254 => (status as u64 * STACK_UNIT, true),
            255 => (0, false),
            s => return Err(format!("{bin} exited with {s}, expected 1..=255")),
        };
        images.push(Image {
            strategy,
            m,
            float,
            flash: sizes.flash,
            ram: sizes.ram,
            stack,
            settled,
        });
    }
    let module_bytes = if is_wasm {
        Some(std::fs::metadata(&bench).map_err(|e| e.to_string())?.len())
    } else {
        None
    };
    Ok(TargetResult {
        core,
        rows,
        images,
        module_bytes,
        all_settled: code == 0,
    })
}

/// `cargo xtask embedded`.
pub fn main(args: EmbeddedArgs) -> Result<(), CliError> {
    let targets = selected(&args.targets)?;
    let mut triples: Vec<&str> = targets.iter().map(|t| t.triple).collect();
    triples.dedup();
    let tc: Toolchain = toolchain::detect(args.route, &triples)?;
    check_tools(&targets)?;
    let base = crate::paths::workspace_root()
        .join("target")
        .join("embedded")
        .join(tc.route.name());
    eprintln!(
        "embedded: {} route, {}; builds in {}",
        tc.route.name(),
        tc.version,
        base.display()
    );
    let host = host_rows();
    let mut report = Report {
        targets: Vec::new(),
        min_image_flash_bytes: None,
        min_image: None,
        min_images: Vec::new(),
        steps: STEPS,
        route: tc.route.name(),
        rustc: tc.version.clone(),
        cores: Vec::new(),
        seconds: Vec::new(),
        errors: Vec::new(),
    };
    let mut ok = true;
    // Every target at once: each has its own build directory, its build is mostly one
    // single-threaded link-time optimisation, and QEMU counts instructions, not time, so the
    // figures do not depend on what runs beside them. The results are taken in the targets'
    // order.
    let outcomes: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = targets
            .iter()
            .map(|t| {
                let (tc, base) = (&tc, &base);
                s.spawn(move || {
                    let t0 = Instant::now();
                    t.build(tc, base)?;
                    let build_s = t0.elapsed().as_secs_f64();
                    eprintln!("embedded: {:<12} built in {build_s:.0} s", t.name);
                    let t1 = Instant::now();
                    let result = run_target(t, base).map_err(|e| format!("{}: {e}", t.name));
                    let run_s = t1.elapsed().as_secs_f64();
                    eprintln!("embedded: {:<12} ran in {run_s:.0} s", t.name);
                    Ok::<_, String>((build_s, run_s, result))
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err("target thread panicked".into()))
            })
            .collect()
    });
    for (t, outcome) in targets.iter().zip(outcomes) {
        let (build_s, run_s, result) = match outcome {
            Ok(o) => o,
            Err(e) => {
                report.errors.push(e);
                ok = false;
                continue;
            }
        };
        report.seconds.push((t.name.to_string(), build_s, run_s));
        let r = match result {
            Ok(r) => r,
            Err(e) => {
                report.errors.push(e);
                ok = false;
                continue;
            }
        };
        ok &= r.all_settled;
        report.cores.push((t.name.to_string(), r.core.clone()));
        for row in &r.rows {
            let h = host
                .iter()
                .find(|h| h.m == row.m && h.strategy == row.strategy && h.float == row.float);
            let bits = h.is_some_and(|h| {
                h.hash == row.hash
                    && h.d_hat == row.d_hat
                    && h.settled_err == row.settled_err
                    && h.rel_err == row.rel_err
            });
            ok &= bits;
            let image = r
                .images
                .iter()
                .find(|i| i.strategy == row.strategy && i.m == row.m && i.float == row.float);
            ok &= image.is_none_or(|i| i.settled);
            report.targets.push(JsonRow {
                target: t.name,
                float: row.float.clone(),
                m: row.m,
                strategy: row.strategy.clone(),
                instructions_per_step: row.insns.map(|i| i[0]),
                instructions_min_max: row.insns.map(|i| [i[1], i[2]]),
                bits_match_host: bits,
                max_rel_err_vs_f64: h.map_or(f64::INFINITY, |h| rel_err(row, h)),
                flash_bytes: image.map(|i| i.flash).or(r.module_bytes).unwrap_or(0),
                stack_bytes: row.stack,
                image_static_ram_bytes: image.map(|i| i.ram),
                image_stack_bytes: image.map(|i| i.stack),
                observer_bytes: row.observer,
                settled: r.all_settled && image.is_none_or(|i| i.settled),
            });
        }
        for i in r
            .images
            .iter()
            .filter(|i| i.strategy == "causal" && i.m == 1)
        {
            let min = MinImage {
                target: t.name,
                float: i.float,
                flash_bytes: i.flash,
                static_ram_bytes: i.ram,
                stack_bytes: i.stack,
            };
            let smaller = report
                .min_image
                .as_ref()
                .is_none_or(|m| m.flash_bytes > i.flash);
            if t.name == "cortex-m4f" && smaller {
                report.min_image_flash_bytes = Some(i.flash);
                report.min_image = Some(min.clone());
            }
            report.min_images.push(min);
        }
    }
    let missing_rows = targets.len() * host.len() > report.targets.len();
    let table = table(&report);
    let json = serde_json::to_string_pretty(&report)
        .map_err(|e| CliError::Failure(format!("report: {e}")))?;
    let dir = crate::paths::workspace_root()
        .join("target")
        .join("embedded");
    let path = dir.join("report.json");
    std::fs::create_dir_all(&dir)
        .and_then(|_| std::fs::write(&path, format!("{json}\n")))
        .map_err(|e| crate::error::io_failure(&path, e))?;
    // The table too, so that .ci/run shows the figures of its test's run without rerunning it.
    let table_path = dir.join("table.txt");
    std::fs::write(&table_path, &table).map_err(|e| crate::error::io_failure(&table_path, e))?;
    if args.json {
        eprint!("{table}");
        outln!("{json}");
    } else {
        outln!("{table}");
        outln!("report: {}", path.display());
    }
    if !ok || missing_rows {
        let mut why: Vec<String> = report
            .errors
            .iter()
            .map(|e| e.replace('\n', " | "))
            .collect();
        if report.targets.iter().any(|r| !r.bits_match_host) {
            why.push("estimates differ from the host's (bits_match_host false above)".into());
        }
        if report.targets.iter().any(|r| !r.settled) {
            why.push("an observer did not settle (settled false above)".into());
        }
        if why.is_empty() {
            why.push("rows are missing".into());
        }
        return Err(CliError::Failure(why.join("; ")));
    }
    Ok(())
}

fn opt(v: Option<u64>) -> String {
    v.map_or_else(|| "-".into(), |v| v.to_string())
}

/// The report as a Markdown table.
fn table(r: &Report) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "dobc on embedded targets ({} samples per run; {} route, {})",
        r.steps, r.route, r.rustc
    );
    for (t, core) in &r.cores {
        let _ = writeln!(s, "  {t}: {core}");
    }
    let _ = writeln!(
        s,
        "| target | float | m | strategy | instructions/step (min-max) | bits = host | max rel err vs f64 | flash B | step stack B | image RAM B (static + stack) | observer B |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|");
    for row in &r.targets {
        let insns = match (row.instructions_per_step, row.instructions_min_max) {
            (Some(m), Some([a, b])) => format!("{m} ({a}-{b})"),
            _ => "-".into(),
        };
        let ram = match (row.image_static_ram_bytes, row.image_stack_bytes) {
            (Some(a), Some(b)) => format!("{} ({a} + {b})", a + b),
            _ => "-".into(),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {:.1e} | {} | {} | {} | {} |",
            row.target,
            row.float,
            row.m,
            row.strategy,
            insns,
            if row.bits_match_host { "yes" } else { "NO" },
            row.max_rel_err_vs_f64,
            row.flash_bytes,
            opt(row.stack_bytes),
            ram,
            opt(row.observer_bytes),
        );
    }
    let _ = writeln!(
        s,
        "smallest useful images (one causal observer, m = 1, the closed loop with a simulated plant, no printing, opt-level s):"
    );
    for m in &r.min_images {
        let _ = writeln!(
            s,
            "  {} {}: {} B flash, {} B static RAM, {} B stack",
            m.target, m.float, m.flash_bytes, m.static_ram_bytes, m.stack_bytes
        );
    }
    for (t, b, run) in &r.seconds {
        let _ = writeln!(s, "  {t}: build {b:.0} s, run {run:.0} s");
    }
    for e in &r.errors {
        let _ = writeln!(s, "error: {e}");
    }
    s
}
