//! Flash and RAM of an ELF32 image, from its section headers (what `size -A` shows, without
//! needing binutils): flash holds every allocated section with contents (vector table, code,
//! read-only data, and the initial values of `.data`), static RAM every allocated writable one
//! (`.data`, `.bss`, `.uninit`) but the regions a runtime reserves for the stack and the heap
//! (`.stack`, `.heap`: riscv-rt's link.x has them; the stack is measured on its own).

use std::path::Path;

/// The static sizes of an image, in bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sizes {
    /// Allocated sections with contents (`SHF_ALLOC`, not `SHT_NOBITS`).
    pub flash: u64,
    /// Allocated writable sections (`SHF_ALLOC | SHF_WRITE`) but `.stack` and `.heap`.
    pub ram: u64,
}

const SHT_NOBITS: u32 = 8;
const SHF_WRITE: u32 = 1;
const SHF_ALLOC: u32 = 2;

/// The sizes of the little-endian ELF32 file at `path`.
pub fn sizes(path: &Path) -> Result<Sizes, String> {
    let b = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    parse(&b).ok_or_else(|| format!("{}: not a little-endian ELF32 image", path.display()))
}

fn parse(b: &[u8]) -> Option<Sizes> {
    let u16_at = |o: usize| Some(u16::from_le_bytes(b.get(o..o + 2)?.try_into().ok()?));
    let u32_at = |o: usize| Some(u32::from_le_bytes(b.get(o..o + 4)?.try_into().ok()?));
    // ELFCLASS32, ELFDATA2LSB.
    if b.get(0..4)? != b"\x7fELF" || *b.get(4)? != 1 || *b.get(5)? != 1 {
        return None;
    }
    let shoff = u32_at(0x20)? as usize;
    let shentsize = u16_at(0x2E)? as usize;
    let shnum = u16_at(0x30)? as usize;
    let shstrndx = u16_at(0x32)? as usize;
    // The section names' string table.
    let names = u32_at(shoff + shstrndx * shentsize + 16)? as usize;
    let name = |off: usize| {
        let s = b.get(names + off..)?;
        Some(&s[..s.iter().position(|&c| c == 0)?])
    };
    let (mut flash, mut ram) = (0u64, 0u64);
    for i in 0..shnum {
        let h = shoff + i * shentsize;
        let (kind, flags, size) = (u32_at(h + 4)?, u32_at(h + 8)?, u32_at(h + 20)? as u64);
        if flags & SHF_ALLOC == 0 {
            continue;
        }
        if kind != SHT_NOBITS {
            flash += size;
        }
        let reserved = matches!(name(u32_at(h)? as usize)?, b".stack" | b".heap");
        if flags & SHF_WRITE != 0 && !reserved {
            ram += size;
        }
    }
    Some(Sizes { flash, ram })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An ELF32 with `.text` (alloc, 100 bytes), `.bss` (alloc + write, nobits, 40), `.stack`
    /// (alloc + write, nobits, 4096) and the names' table.
    fn image() -> Vec<u8> {
        let strtab: &[u8] = b"\0.text\0.bss\0.stack\0.shstrtab\0";
        let shoff = 0x34 + strtab.len();
        let mut b = vec![0u8; shoff + 5 * 40];
        b[0..4].copy_from_slice(b"\x7fELF");
        b[4] = 1;
        b[5] = 1;
        b[0x34..shoff].copy_from_slice(strtab);
        b[0x20..0x24].copy_from_slice(&(shoff as u32).to_le_bytes());
        b[0x2E..0x30].copy_from_slice(&40u16.to_le_bytes());
        b[0x30..0x32].copy_from_slice(&5u16.to_le_bytes());
        b[0x32..0x34].copy_from_slice(&4u16.to_le_bytes());
        let mut section = |i: usize, name: u32, kind: u32, flags: u32, offset: u32, size: u32| {
            let h = shoff + i * 40;
            b[h..h + 4].copy_from_slice(&name.to_le_bytes());
            b[h + 4..h + 8].copy_from_slice(&kind.to_le_bytes());
            b[h + 8..h + 12].copy_from_slice(&flags.to_le_bytes());
            b[h + 16..h + 20].copy_from_slice(&offset.to_le_bytes());
            b[h + 20..h + 24].copy_from_slice(&size.to_le_bytes());
        };
        section(0, 0, 0, 0, 0, 0); // the null section
        section(1, 1, 1, SHF_ALLOC | 4, 0, 100);
        section(2, 7, SHT_NOBITS, SHF_ALLOC | SHF_WRITE, 0, 40);
        section(3, 12, SHT_NOBITS, SHF_ALLOC | SHF_WRITE, 0, 4096);
        section(4, 19, 3, 0, 0x34, strtab.len() as u32);
        b
    }

    #[test]
    fn sums_flash_and_ram_sections() {
        assert_eq!(
            parse(&image()),
            Some(Sizes {
                flash: 100,
                ram: 40
            })
        );
        assert_eq!(parse(b"not an elf"), None);
        let mut elf64 = image();
        elf64[4] = 2;
        assert_eq!(parse(&elf64), None);
    }
}
