//! `examples/c/observer.c`, compiled by the system C compiler against `include/dobc.h` and
//! linked to the static library (and, once more, to the shared one), gives the Rust
//! observer's `d̂` bit for bit at every sample, for every strategy.
//!
//! The C compiler is a real part: without one (`$CC`, else `cc`) the test says so and
//! passes, except under `CI=true`, where it fails.

use dobc::{FixedDiscreteObserver, FixedMatrices, FixedObserver, Strategy};
use std::path::{Path, PathBuf};
use std::process::Command;

#[path = "../../../.ci/real_part.rs"]
mod real_part;

const M: usize = 3;
const NX: usize = 2 * M;
const SAMPLES: usize = 500;

/// The plant and gains of the C example, with the same operations in the same order.
fn plant() -> FixedMatrices<M, NX> {
    let (mass, kappa, drag, l_b) = (64765.0, 80000.0, 0.0622, 30000.0);
    let mut A = [[0.0; NX]; NX];
    let mut B = [[0.0; M]; NX];
    let mut L = [[0.0; NX]; M];
    let mut Bplus = [[0.0; NX]; M];
    for i in 0..M {
        A[i][M + i] = 1.0;
        let deg = if i == 0 || i == M - 1 { 1.0 } else { 2.0 };
        A[M + i][i] = -(kappa * deg) / mass;
        if i > 0 {
            A[M + i][i - 1] = kappa / mass;
        }
        if i < M - 1 {
            A[M + i][i + 1] = kappa / mass;
        }
        A[M + i][M + i] = -drag;
        B[M + i][i] = 1.0 / mass;
        L[i][M + i] = l_b;
        Bplus[i][M + i] = mass;
    }
    FixedMatrices::from_plant(&A, &B, &L, &Bplus)
}

/// The C example's generator and triangle wave.
struct Signals(u64);

impl Signals {
    fn noise(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        2.0 * ((self.0 >> 11) as f64 * (1.0 / 9007199254740992.0)) - 1.0
    }
}

fn tri(k: usize) -> f64 {
    ((k % 200) as f64 - 100.0) / 100.0
}

fn strategies() -> [(&'static str, Strategy); 4] {
    let (c, delta, ell) = (20000.0, 50.0, 20.0);
    [
        ("tdobc", Strategy::Tdobc),
        ("idobc_oracle", Strategy::IdobcOracle { c, delta }),
        ("idobc_causal", Strategy::IdobcCausal { c, delta, ell }),
        (
            "idobc_robust",
            Strategy::IdobcRobust {
                c,
                delta,
                ell,
                noise_gain: 2.0,
                noise_tau_s: 1.0,
            },
        ),
    ]
}

/// `d̂` after every sample, from the Rust observer, as bits.
fn rust_bits(strategy: Strategy) -> Vec<[u64; M]> {
    let mut sig = Signals(42);
    let mut x = [0.0; NX];
    for v in x.iter_mut() {
        *v = 0.02 * sig.noise();
    }
    let obs = FixedObserver::new(strategy, &plant()).expect("the example's observer");
    let mut obs = FixedDiscreteObserver::new(obs, &x);
    let oracle = matches!(strategy, Strategy::IdobcOracle { .. });
    (1..=SAMPLES)
        .map(|k| {
            for (i, v) in x.iter_mut().enumerate() {
                *v = 0.01 * tri(k + 17 * i) + 0.001 * sig.noise();
            }
            let w: [f64; M] = std::array::from_fn(|i| 5000.0 * tri(3 * k + 50 * i));
            let mut e = [0.0; M];
            for v in e.iter_mut() {
                *v = 80.0 * sig.noise();
            }
            let d = obs.step(0.02, &x, &w, oracle.then_some(&e));
            d.map(f64::to_bits)
        })
        .collect()
}

/// The `d_hat K BITS…` lines of the example's output.
fn parse(stdout: &str) -> Vec<[u64; M]> {
    stdout
        .lines()
        .filter_map(|l| l.strip_prefix("d_hat "))
        .map(|l| {
            let words: Vec<&str> = l.split_whitespace().collect();
            assert_eq!(words.len(), M + 1, "line {l:?}");
            std::array::from_fn(|i| u64::from_str_radix(words[i + 1], 16).expect("hex bits"))
        })
        .collect()
}

/// The C compiler, or None (then the caller skips, or fails under CI=true).
fn compiler() -> Option<String> {
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let ok = Command::new(&cc)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    ok.then_some(cc)
}

/// The directory holding `libdobc_ffi.a` and `.so`, and the profile's name. `cargo test` builds
/// the library as a dependency of the tests and leaves its artifacts in `target/<profile>/deps`
/// beside the test executable; `cargo build -p dobc-ffi` puts them in `target/<profile>`.
fn lib_dir() -> (PathBuf, PathBuf) {
    let exe = std::env::current_exe().expect("test executable");
    let deps = exe.parent().expect("target/<profile>/deps").to_path_buf();
    let profile = deps.parent().expect("target/<profile>").to_path_buf();
    let name = PathBuf::from(profile.file_name().expect("profile directory"));
    if deps.join("libdobc_ffi.a").is_file() {
        (deps, name)
    } else {
        (profile, name)
    }
}

fn run(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap_or_else(|e| panic!("{cmd:?}: {e}"));
    assert!(
        out.status.success(),
        "{cmd:?} failed ({}):\n{}{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("UTF-8 output")
}

#[test]
fn c_example_is_bit_identical_to_the_rust_observer() {
    let Some(cc) = compiler() else {
        return real_part::missing(
            "cc",
            "no C compiler ($CC or cc on PATH): the C example was not compiled",
        );
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let source = root.join("../../examples/c/observer.c");
    let include = root.join("include");
    let (libs, profile) = lib_dir();
    let static_lib = libs.join("libdobc_ffi.a");
    assert!(
        static_lib.is_file(),
        "{} is missing: cargo builds the staticlib with the tests",
        static_lib.display()
    );
    let out_dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("dobc-ffi-c")
        .join(profile);
    std::fs::create_dir_all(&out_dir).expect("output directory");
    // ISO C, every warning an error, and no fused multiply-add, so that the C side computes
    // its signals with exactly the operations of the Rust side.
    let flags = [
        "-std=c99",
        "-Wall",
        "-Wextra",
        "-Wpedantic",
        "-Werror",
        "-ffp-contract=off",
        "-O2",
    ];
    let exe_static = out_dir.join("observer-static");
    run(Command::new(&cc)
        .args(flags)
        .arg("-I")
        .arg(&include)
        .arg(&source)
        .arg(&static_lib)
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(&exe_static));
    let exe_shared = out_dir.join("observer-shared");
    run(Command::new(&cc)
        .args(flags)
        .arg("-I")
        .arg(&include)
        .arg(&source)
        .arg("-L")
        .arg(&libs)
        .args(["-l:libdobc_ffi.so", "-o"])
        .arg(&exe_shared));

    for (name, strategy) in strategies() {
        let want = rust_bits(strategy);
        let text = run(Command::new(&exe_static).args([name, &SAMPLES.to_string()]));
        let got = parse(&text);
        assert_eq!(got.len(), SAMPLES, "{name}: one line per sample");
        for (k, (g, w)) in got.iter().zip(&want).enumerate() {
            assert_eq!(g, w, "{name}: d̂ bits after sample {}", k + 1);
        }
        // The run exercised the observer: d̂ moved well away from 0.
        let last = want[SAMPLES - 1].map(f64::from_bits);
        assert!(last.iter().any(|d| d.abs() > 100.0), "{name}: {last:?}");
        assert!(
            text.contains("after reset: d_hat = 0 0 0"),
            "{name}: reset\n{text}"
        );
        let shared = run(Command::new(&exe_shared)
            .args([name, &SAMPLES.to_string()])
            .env("LD_LIBRARY_PATH", &libs));
        assert_eq!(shared, text, "{name}: shared library against static");
    }
    real_part::used(
        "cc",
        &format!(
            "crates/dobc-ffi/tests/c_example.rs compiled examples/c/observer.c with {cc}, linked to libdobc_ffi.a and .so: {SAMPLES} samples x 4 strategies bit-identical to Rust"
        ),
    );
}
