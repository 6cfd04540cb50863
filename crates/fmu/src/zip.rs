//! A minimal zip writer: stored entries (no compression), CRC-32, no timestamps.
//!
//! An FMU is a zip archive. Writing one takes three record types and a CRC, about a hundred
//! lines, against a dependency (the `zip` crate brings a compression stack and asks for a newer
//! Rust than the workspace's). Entries are stored: the archive is as large as its files, and
//! the same inputs give the same bytes (every entry is dated 1980-01-01 00:00, the zip epoch).

/// IEEE 802.3 CRC-32 (reflected, polynomial 0xEDB88320), as zip uses it.
pub fn crc32(data: &[u8]) -> u32 {
    const TABLE: [u32; 256] = {
        let mut t = [0u32; 256];
        let mut i = 0;
        while i < 256 {
            let mut c = i as u32;
            let mut k = 0;
            while k < 8 {
                c = if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
                k += 1;
            }
            t[i] = c;
            i += 1;
        }
        t
    };
    let mut c = !0u32;
    for &b in data {
        c = TABLE[((c ^ b as u32) & 0xFF) as usize] ^ (c >> 8);
    }
    !c
}

/// One file of the archive.
pub struct Entry<'a> {
    /// Path inside the archive, `/`-separated.
    pub name: &'a str,
    /// Contents.
    pub data: &'a [u8],
    /// Unix mode bits (0o644, 0o755).
    pub mode: u32,
}

/// Why an archive cannot be written.
#[derive(Debug, PartialEq, Eq)]
pub enum ZipError {
    /// An entry or the archive exceeds what a zip without the zip64 extension holds.
    TooLarge(String),
}

/// The archive of `entries`, in that order.
pub fn archive(entries: &[Entry<'_>]) -> Result<Vec<u8>, ZipError> {
    const DOS_DATE: u16 = (1 << 5) | 1; // 1980-01-01
    let small = |v: usize, what: &str| -> Result<u32, ZipError> {
        u32::try_from(v)
            .ok()
            .filter(|&v| v != u32::MAX)
            .ok_or_else(|| ZipError::TooLarge(what.to_string()))
    };
    if entries.len() >= u16::MAX as usize {
        return Err(ZipError::TooLarge("number of entries".into()));
    }
    let mut out = Vec::new();
    let mut central = Vec::new();
    for e in entries {
        let offset = small(out.len(), e.name)?;
        let size = small(e.data.len(), e.name)?;
        let name_len = u16::try_from(e.name.len())
            .map_err(|_| ZipError::TooLarge(format!("name {}", e.name)))?;
        let crc = crc32(e.data);
        // Local file header.
        out.extend_from_slice(&0x0403_4b50u32.to_le_bytes());
        out.extend_from_slice(&20u16.to_le_bytes()); // version needed: 2.0
        out.extend_from_slice(&0u16.to_le_bytes()); // flags
        out.extend_from_slice(&0u16.to_le_bytes()); // method: stored
        out.extend_from_slice(&0u16.to_le_bytes()); // time 00:00
        out.extend_from_slice(&DOS_DATE.to_le_bytes());
        out.extend_from_slice(&crc.to_le_bytes());
        out.extend_from_slice(&size.to_le_bytes()); // compressed
        out.extend_from_slice(&size.to_le_bytes()); // uncompressed
        out.extend_from_slice(&name_len.to_le_bytes());
        out.extend_from_slice(&0u16.to_le_bytes()); // extra length
        out.extend_from_slice(e.name.as_bytes());
        out.extend_from_slice(e.data);
        // Central directory header.
        central.extend_from_slice(&0x0201_4b50u32.to_le_bytes());
        central.extend_from_slice(&((3u16 << 8) | 20).to_le_bytes()); // made by: Unix, 2.0
        central.extend_from_slice(&20u16.to_le_bytes());
        central.extend_from_slice(&0u16.to_le_bytes());
        central.extend_from_slice(&0u16.to_le_bytes());
        central.extend_from_slice(&0u16.to_le_bytes());
        central.extend_from_slice(&DOS_DATE.to_le_bytes());
        central.extend_from_slice(&crc.to_le_bytes());
        central.extend_from_slice(&size.to_le_bytes());
        central.extend_from_slice(&size.to_le_bytes());
        central.extend_from_slice(&name_len.to_le_bytes());
        central.extend_from_slice(&0u16.to_le_bytes()); // extra
        central.extend_from_slice(&0u16.to_le_bytes()); // comment
        central.extend_from_slice(&0u16.to_le_bytes()); // disk
        central.extend_from_slice(&0u16.to_le_bytes()); // internal attributes
        central.extend_from_slice(&((0o100_000 | e.mode) << 16).to_le_bytes()); // regular file
        central.extend_from_slice(&offset.to_le_bytes());
        central.extend_from_slice(e.name.as_bytes());
    }
    let cd_offset = small(out.len(), "archive")?;
    let cd_size = small(central.len(), "central directory")?;
    out.extend_from_slice(&central);
    small(out.len(), "archive")?;
    let count = entries.len() as u16;
    out.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes()); // this disk
    out.extend_from_slice(&0u16.to_le_bytes()); // disk of the central directory
    out.extend_from_slice(&count.to_le_bytes());
    out.extend_from_slice(&count.to_le_bytes());
    out.extend_from_slice(&cd_size.to_le_bytes());
    out.extend_from_slice(&cd_offset.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes()); // comment
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_check_value() {
        // The standard check value of CRC-32/ISO-HDLC.
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
    }

    #[test]
    fn layout_of_a_two_entry_archive() {
        let z = archive(&[
            Entry {
                name: "a.txt",
                data: b"hello",
                mode: 0o644,
            },
            Entry {
                name: "d/b",
                data: b"",
                mode: 0o755,
            },
        ])
        .unwrap();
        // 2 local headers (30 + name + data), 2 central headers (46 + name), end record (22).
        assert_eq!(z.len(), (30 + 5 + 5) + (30 + 3) + (46 + 5) + (46 + 3) + 22);
        assert_eq!(&z[..4], b"PK\x03\x04");
        assert_eq!(&z[z.len() - 22..z.len() - 18], b"PK\x05\x06");
        // CRC of "hello" in the first local header.
        assert_eq!(z[14..18], crc32(b"hello").to_le_bytes());
    }
}
