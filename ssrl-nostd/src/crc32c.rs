//! CRC-32C (Castagnoli; reflected, init and final XOR all ones: the catalogue's
//! CRC-32/ISCSI), four bytes per step ("slicing by 4").
//!
//! Why not the `crc` crate: its byte-wise table costs 6.5 instructions per byte on the
//! Cortex-M4F, and its 16-way slices no fewer (its indexing keeps bounds checks); this
//! loop takes a word per step with no bounds check, ~3 per byte, the CRC being a
//! quarter of a snapshot's restore. 4 KiB of tables, built at compile time. The
//! crate's tests check every length and alignment against the `crc` crate.

/// The reflected polynomial.
const POLY: u32 = 0x82F6_3B78;

/// `TABLES[k][b]`: the CRC register's change for byte `b` followed by `k` zero bytes.
static TABLES: [[u32; 256]; 4] = tables();

const fn tables() -> [[u32; 256]; 4] {
    let mut t = [[0u32; 256]; 4];
    let mut n = 0;
    while n < 256 {
        let mut crc = n as u32;
        let mut bit = 0;
        while bit < 8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ POLY
            } else {
                crc >> 1
            };
            bit += 1;
        }
        t[0][n] = crc;
        n += 1;
    }
    let mut k = 1;
    while k < 4 {
        let mut n = 0;
        while n < 256 {
            let previous = t[k - 1][n];
            t[k][n] = (previous >> 8) ^ t[0][(previous & 0xff) as usize];
            n += 1;
        }
        k += 1;
    }
    t
}

/// The CRC-32C of `bytes`. Never inlined: inlined into a restore, its loop lost the
/// registers that hold the tables' addresses (measured: 1,300 more on a full snapshot).
#[inline(never)]
pub(crate) fn checksum(bytes: &[u8]) -> u32 {
    let [t0, t1, t2, t3] = &TABLES;
    let mut crc = !0u32;
    let (words, rest) = bytes.as_chunks::<4>();
    for word in words {
        crc ^= u32::from_le_bytes(*word);
        crc = t3[(crc & 0xff) as usize]
            ^ t2[((crc >> 8) & 0xff) as usize]
            ^ t1[((crc >> 16) & 0xff) as usize]
            ^ t0[(crc >> 24) as usize];
    }
    for &byte in rest {
        crc = t0[((crc ^ u32::from(byte)) & 0xff) as usize] ^ (crc >> 8);
    }
    !crc
}

#[cfg(test)]
mod tests {
    use super::checksum;

    const REFERENCE: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISCSI);

    #[test]
    fn the_catalogue_check_value() {
        assert_eq!(checksum(b"123456789"), 0xE306_9283);
        assert_eq!(checksum(b""), 0);
    }

    #[test]
    fn every_length_and_alignment_matches_the_crc_crate() {
        // A fixed pseudo-random buffer; every start (alignment) and length up to 300.
        let mut state = 0x9E37_79B9u32;
        let data: [u8; 512] = core::array::from_fn(|_| {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state as u8
        });
        for start in 0..8 {
            for len in 0..300 {
                let bytes = &data[start..start + len];
                assert_eq!(checksum(bytes), REFERENCE.checksum(bytes), "{start} {len}");
            }
        }
    }
}
