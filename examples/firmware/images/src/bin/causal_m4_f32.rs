//! The causal observer at m = 4, in f32 throughout, no printing (see the crate's documentation).
#![no_std]
#![no_main]

use panic_halt as _;

#[cfg_attr(target_arch = "arm", cortex_m_rt::entry)]
#[cfg_attr(target_arch = "riscv32", riscv_rt::entry)]
fn main() -> ! {
    dobc_fw_images::image::<_, _, f32>(
        &dobc_fw_reference::chain4(),
        dobc_fw_reference::Kind::Causal,
    )
}
