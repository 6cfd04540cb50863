//! The reference rows of dobc's embedded check (dobc_fw_reference) as a WebAssembly module:
//! `run_row(i)` runs row `i` (0..`rows()`: TDOBC, causal, robust at m = 1, then at m = 4, in
//! `f64`, then the same six with the `f32` observer, dobc_fw_reference::run_f32) and
//! leaves its report line at `report_ptr()`, `report_len()` bytes long. `run.mjs` runs it in
//! node and prints the lines as the firmware does (without instruction counts: wasm has none).
#![no_std]

use core::fmt::Write;
use dobc_fw_reference::{self as reference, Kind, Outcome, STEPS};

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    core::arch::wasm32::unreachable()
}

/// The last report line.
struct Report {
    bytes: [u8; 512],
    len: usize,
}

impl Write for Report {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        let end = self.len + s.len();
        if end > self.bytes.len() {
            return Err(core::fmt::Error);
        }
        self.bytes[self.len..end].copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

static mut REPORT: Report = Report {
    bytes: [0; 512],
    len: 0,
};

fn report() -> &'static mut Report {
    // SAFETY: wasm32-unknown-unknown is single-threaded and the module's exports do not
    // re-enter; the reference is used by one export call at a time.
    unsafe { &mut *(&raw mut REPORT) }
}

/// The number of rows.
#[unsafe(no_mangle)]
pub extern "C" fn rows() -> u32 {
    12
}

/// Runs row `i`: 1 when its observer settled on the disturbance, 0 when it did not, 2 when it
/// could not be built or `i` is out of range.
#[unsafe(no_mangle)]
pub extern "C" fn run_row(i: u32) -> u32 {
    let r = report();
    r.len = 0;
    let Some(&kind) = Kind::ALL.get(i as usize % 3) else {
        return 2;
    };
    match i / 3 {
        0 => write(
            r,
            kind,
            reference::run(&reference::mass_spring(), kind, STEPS, step),
        ),
        1 => write(
            r,
            kind,
            reference::run(&reference::chain4(), kind, STEPS, step),
        ),
        2 => write(
            r,
            kind,
            reference::run_f32(&reference::mass_spring(), kind, STEPS, step),
        ),
        3 => write(
            r,
            kind,
            reference::run_f32(&reference::chain4(), kind, STEPS, step),
        ),
        _ => 2,
    }
}

#[allow(non_snake_case)]
fn step<const M: usize, const NX: usize, T: dobc::Real>(
    ob: &mut dobc::FixedDiscreteObserver<M, NX, T>,
    dt: T,
    X: &[T; NX],
    w_m: &[T; M],
) -> [T; M] {
    ob.step(dt, X, w_m, None)
}

fn write<const M: usize, F: dobc::Real, O>(
    r: &mut Report,
    kind: Kind,
    run: Result<(Outcome<M, F>, O), dobc::ObserverError>,
) -> u32 {
    let Ok((o, _)) = run else {
        return 2;
    };
    let observer = core::mem::size_of::<O>();
    if reference::write_row(r, kind, &o).is_err() || write!(r, " observer={observer}").is_err() {
        return 2;
    }
    o.settled() as u32
}

/// Where the last report line starts in the module's memory.
#[unsafe(no_mangle)]
pub extern "C" fn report_ptr() -> *const u8 {
    report().bytes.as_ptr()
}

/// The length of the last report line in bytes.
#[unsafe(no_mangle)]
pub extern "C" fn report_len() -> u32 {
    report().len as u32
}
