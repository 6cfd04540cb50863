//! The causal observer at m = 1, in f32 throughout, no printing (see the crate's documentation).
#![no_std]
#![no_main]

use dobc::FixedMatrices;
use dobc_fw_reference::{Kind, Plant};
use panic_halt as _;

const PLANT: Plant<1, 2> = dobc_fw_reference::mass_spring();
/// Formed at compile time.
const MATS: FixedMatrices<1, 2> = PLANT.matrices();

#[cfg_attr(target_arch = "arm", cortex_m_rt::entry)]
#[cfg_attr(target_arch = "riscv32", riscv_rt::entry)]
fn main() -> ! {
    dobc_fw_images::image::<_, _, f32>(&PLANT, &MATS, Kind::Causal)
}
