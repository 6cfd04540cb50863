//! The causal observer at m = 4, no printing (see the crate's documentation).
#![no_std]
#![no_main]

use dobc::FixedMatrices;
use dobc_fw_reference::{Kind, Plant};
use panic_halt as _;

const PLANT: Plant<4, 8> = dobc_fw_reference::chain4();
/// Formed at compile time.
const MATS: FixedMatrices<4, 8> = PLANT.matrices();

#[cfg_attr(target_arch = "arm", cortex_m_rt::entry)]
#[cfg_attr(target_arch = "riscv32", riscv_rt::entry)]
fn main() -> ! {
    dobc_fw_images::image::<_, _, f64>(&PLANT, &MATS, Kind::Causal)
}
