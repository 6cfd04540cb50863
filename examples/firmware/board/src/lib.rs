//! What the firmware needs of the (emulated) board, per architecture:
//!
//! - an instruction counter: on Cortex-M, SysTick at the core clock, which QEMU's `-icount`
//!   drives from the instruction count (24 bits, counting down; calibrated against a loop of
//!   known length, [`calibrate`]); on RISC-V, `minstret` (instructions retired). QEMU has no
//!   cycle model: the DWT cycle counter stays at 0 and `mcycle` equals `minstret`;
//! - stack painting, to measure the stack a call reaches ([`paint_below_sp`], [`stack_used`]);
//! - semihosting: text to the host's stdout ([`Out`]) and the exit status ([`exit`]).
#![no_std]

use core::hint::black_box;
use core::sync::atomic::{Ordering::SeqCst, compiler_fence};

/// Word written below the stack pointer before a measured call.
const PAINT: u32 = 0xA5A5_5A5A;

unsafe extern "C" {
    /// End of `.bss` (both runtimes' link.x define it): the stack may grow down to here.
    static __ebss: u32;
    /// The initial stack pointer (both runtimes' link.x define it).
    static _stack_start: u32;
}

#[cfg(target_arch = "arm")]
mod arch {
    use cortex_m::peripheral::{SYST, syst::SystClkSource};

    pub const COUNTER: &str = "SysTick under -icount";
    const MASK: u32 = 0x00FF_FFFF;

    pub fn init() {
        // SAFETY: called once at start, before anything else uses the core peripherals.
        let mut cp = unsafe { cortex_m::Peripherals::steal() };
        cp.SYST.set_clock_source(SystClkSource::Core);
        cp.SYST.set_reload(MASK);
        cp.SYST.clear_current();
        cp.SYST.enable_counter();
    }

    /// The core: CPUID part number, and whether the FPU does f64 (MVFR0 bits 11:8).
    pub fn core_name() -> (&'static str, bool) {
        // SAFETY: CPUID and MVFR0 are read-only system registers.
        let (cpuid, mvfr0) = unsafe {
            (
                (0xE000_ED00 as *const u32).read_volatile(),
                (0xE000_EF40 as *const u32).read_volatile(),
            )
        };
        let part = match (cpuid >> 4) & 0xFFF {
            0xC24 => "Cortex-M4",
            0xC27 => "Cortex-M7",
            _ => "Cortex-M (other)",
        };
        (part, (mvfr0 >> 8) & 0xF != 0)
    }

    #[inline(always)]
    pub fn now() -> u32 {
        SYST::get_current()
    }

    #[inline(always)]
    pub fn elapsed(t0: u32, t1: u32) -> u32 {
        t0.wrapping_sub(t1) & MASK
    }

    #[inline(always)]
    pub fn spin(n: u32) {
        // SAFETY: a register-only loop.
        unsafe {
            core::arch::asm!("2:", "subs {0}, {0}, #1", "bne 2b", inout(reg) n => _, options(nomem, nostack));
        }
    }

    #[inline(always)]
    pub fn sp() -> usize {
        let sp: usize;
        // SAFETY: reads the stack pointer.
        unsafe {
            core::arch::asm!("mov {}, sp", out(reg) sp, options(nomem, nostack, preserves_flags))
        };
        sp
    }

    pub fn write(bytes: &[u8]) {
        if let Ok(mut out) = cortex_m_semihosting::hio::hstdout() {
            let _ = out.write_all(bytes);
        }
    }

    pub unsafe fn syscall(nr: usize, args: &[usize; 2]) {
        unsafe { cortex_m_semihosting::syscall(nr, args) };
    }

    pub fn halt() -> ! {
        loop {
            cortex_m::asm::wfi();
        }
    }
}

#[cfg(target_arch = "riscv32")]
mod arch {
    use core::arch::asm;

    pub const COUNTER: &str = "minstret";

    pub fn init() {}

    /// The core: RV32 with the extensions of `misa`, and no FPU.
    pub fn core_name() -> (&'static str, bool) {
        let misa: usize;
        // SAFETY: reads a machine-mode CSR (the firmware runs in M-mode).
        unsafe { asm!("csrr {0}, misa", out(reg) misa, options(nomem, nostack)) };
        let imac = (1 << 8) | (1 << 12) | 1 | (1 << 2);
        (
            if misa & imac == imac {
                "RV32IMAC"
            } else {
                "RV32 (other)"
            },
            false,
        )
    }

    #[inline(always)]
    pub fn now() -> u32 {
        let v: u32;
        // SAFETY: reads a CSR.
        unsafe { asm!("csrr {0}, minstret", out(reg) v, options(nomem, nostack)) };
        v
    }

    #[inline(always)]
    pub fn elapsed(t0: u32, t1: u32) -> u32 {
        t1.wrapping_sub(t0)
    }

    #[inline(always)]
    pub fn spin(n: u32) {
        // SAFETY: a register-only loop.
        unsafe {
            asm!("2:", "addi {0}, {0}, -1", "bnez {0}, 2b", inout(reg) n => _, options(nomem, nostack));
        }
    }

    #[inline(always)]
    pub fn sp() -> usize {
        let sp: usize;
        // SAFETY: reads the stack pointer.
        unsafe { asm!("mv {}, sp", out(reg) sp, options(nomem, nostack, preserves_flags)) };
        sp
    }

    pub fn write(bytes: &[u8]) {
        if let Ok(mut out) = riscv_semihosting::hio::hstdout() {
            let _ = out.write_all(bytes);
        }
    }

    pub unsafe fn syscall(nr: usize, args: &[usize; 2]) {
        unsafe { riscv_semihosting::syscall(nr, args) };
    }

    pub fn halt() -> ! {
        loop {
            // SAFETY: waits for an interrupt that never comes.
            unsafe { asm!("wfi") };
        }
    }
}

pub use arch::{COUNTER, core_name, elapsed, now};

/// Starts the counter.
pub fn init() {
    arch::init();
}

/// The counter's scale: `insns` instructions took `ticks`; reading it twice costs `overhead`.
#[derive(Debug, Clone, Copy)]
pub struct Calibration {
    /// Instructions of the calibration loop.
    pub insns: u64,
    /// Counter ticks they took.
    pub ticks: u64,
    /// Ticks between two back-to-back reads (subtracted from each measurement).
    pub overhead: u32,
}

impl Calibration {
    /// Instructions for `ticks` counter ticks (rounded to nearest).
    pub fn insns(&self, ticks: u64) -> u64 {
        self.insns_mean(ticks, 1)
    }

    /// Mean instructions of `n` calls that took `ticks` counter ticks in all, rounded as
    /// [`insns`](Self::insns) rounds, so that the mean lies between the fewest and the most.
    pub fn insns_mean(&self, ticks: u64, n: u64) -> u64 {
        let d = self.ticks.max(1) * n.max(1);
        (ticks * self.insns + d / 2) / d
    }
}

/// Runs a loop of `2 n` instructions (a decrement and a branch, n times) between two counter
/// reads, and the smallest cost of two back-to-back reads.
pub fn calibrate() -> Calibration {
    let n = 200_000u32;
    let t0 = now();
    arch::spin(black_box(n));
    let t1 = now();
    let mut overhead = u32::MAX;
    for _ in 0..64 {
        let a = now();
        compiler_fence(SeqCst);
        let b = now();
        overhead = overhead.min(elapsed(a, b));
    }
    Calibration {
        insns: 2 * n as u64,
        ticks: elapsed(t0, t1) as u64,
        overhead,
    }
}

/// The lowest address the stack may reach (a little above the end of `.bss`).
pub fn stack_floor() -> usize {
    &raw const __ebss as usize + 16
}

/// The initial stack pointer.
pub fn stack_top() -> usize {
    &raw const _stack_start as usize
}

/// Fills `[lo, sp)` with a pattern, touching nothing at or above the stack pointer; returns
/// the stack pointer.
#[inline(always)]
pub fn paint_below_sp(lo: usize) -> usize {
    let hi = arch::sp();
    let mut p = lo;
    while p + 4 <= hi {
        // SAFETY: [lo, sp) is free stack below the live frames (this function is inlined into
        // its caller and writes no deeper than the caller's own stack pointer).
        unsafe { (p as *mut u32).write_volatile(PAINT) };
        p += 4;
    }
    hi
}

/// Bytes below `hi` that were written since [`paint_below_sp`]`(lo)`.
pub fn stack_used(lo: usize, hi: usize) -> usize {
    let mut p = lo;
    // SAFETY: [lo, hi) is RAM painted by paint_below_sp.
    while p < hi && unsafe { (p as *const u32).read_volatile() } == PAINT {
        p += 4;
    }
    hi - p
}

/// Text to the host's stdout (semihosting), as `core::fmt::Write`.
pub struct Out;

impl core::fmt::Write for Out {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        arch::write(s.as_bytes());
        Ok(())
    }
}

/// Ends the program: QEMU exits with `status` (semihosting SYS_EXIT_EXTENDED, whose subcode
/// QEMU takes as its exit status on 32-bit guests too).
pub fn exit(status: u8) -> ! {
    const SYS_EXIT_EXTENDED: usize = 0x20;
    const ADP_STOPPED_APPLICATION_EXIT: usize = 0x20026;
    // SAFETY: a semihosting call with its two-word parameter block.
    unsafe {
        arch::syscall(
            SYS_EXIT_EXTENDED,
            &[ADP_STOPPED_APPLICATION_EXIT, status as usize],
        )
    };
    arch::halt()
}
