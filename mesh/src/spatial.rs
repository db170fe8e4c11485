//! Spatial keys: integer positions along space-filling curves, so that points close in space
//! get close keys. Sorting by such a key is an ordering hint only (insertion order, memory
//! layout, cell renumbering); no key ever decides anything geometric.
//!
//! - [`hilbert_key`]: the 3D Hilbert curve (Hilbert 1891), computed with Skilling's
//!   transpose algorithm ("Programming the Hilbert curve", AIP Conf. Proc. 707, 2004) on
//!   [`HILBERT_BITS`] bits per axis. Consecutive keys are face-adjacent grid cells.
//! - [`morton_key`]: the Z-order (Morton 1966, "A computer oriented geodetic data base and a
//!   new technique in file sequencing") on [`MORTON_BITS`] bits per axis: the bits of the
//!   three coordinates interleaved, cheaper than Hilbert and good enough for a memory layout.
//!
//! Quantising a float coordinate to the grid is the caller's business (each caller picks its
//! box and its rounding); the keys take integer grid coordinates.

/// Bits per axis of [`hilbert_key`] (3 × 21 = 63 bits).
pub const HILBERT_BITS: u32 = 21;

/// Bits per axis of [`morton_key`] (3 × 10 = 30 bits).
pub const MORTON_BITS: u32 = 10;

/// The Hilbert index of a point with integer coordinates below 2^[`HILBERT_BITS`] (Skilling's
/// transpose algorithm, 2004): the coordinates are turned into the transposed Hilbert index
/// in place, then their bits are interleaved, most significant first.
#[must_use]
pub fn hilbert_key(mut x: [u32; 3]) -> u64 {
    // Inverse undo of excess work.
    let m = 1u32 << (HILBERT_BITS - 1);
    let mut q = m;
    while q > 1 {
        let p = q - 1;
        for i in 0..3 {
            if x[i] & q != 0 {
                x[0] ^= p;
            } else {
                let t = (x[0] ^ x[i]) & p;
                x[0] ^= t;
                x[i] ^= t;
            }
        }
        q >>= 1;
    }
    // Gray encode.
    x[1] ^= x[0];
    x[2] ^= x[1];
    let mut t = 0;
    q = m;
    while q > 1 {
        if x[2] & q != 0 {
            t ^= q - 1;
        }
        q >>= 1;
    }
    for v in &mut x {
        *v ^= t;
    }
    // Interleave the transposed bits, most significant first: bit b of x[k] goes to bit
    // 3b + 2 − k.
    spread21(x[0]) << 2 | spread21(x[1]) << 1 | spread21(x[2])
}

/// The Morton (Z-order) index of a point with integer coordinates below 2^[`MORTON_BITS`]
/// (higher bits are ignored): bit b of axis k goes to bit 3b + k.
#[inline]
#[must_use]
pub fn morton_key(q: [u64; 3]) -> u64 {
    spread10(q[0]) | spread10(q[1]) << 1 | spread10(q[2]) << 2
}

/// The low 21 bits of `v`, moved to bits 0, 3, 6, … (magic-number bit spreading).
fn spread21(v: u32) -> u64 {
    let mut x = u64::from(v) & 0x1f_ffff;
    x = (x | x << 32) & 0x001f_0000_0000_ffff;
    x = (x | x << 16) & 0x001f_0000_ff00_00ff;
    x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
    x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
    (x | x << 2) & 0x1249_2492_4924_9249
}

/// The low 10 bits of `v`, moved to bits 0, 3, 6, … (magic-number bit spreading).
#[inline]
fn spread10(v: u64) -> u64 {
    let mut x = v & 0x3ff;
    x = (x | (x << 16)) & 0x0300_00ff;
    x = (x | (x << 8)) & 0x0300_f00f;
    x = (x | (x << 4)) & 0x030c_30c3;
    (x | (x << 2)) & 0x0924_9249
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hilbert_keys_walk_a_continuous_curve() {
        // On a 2^k grid, consecutive keys are face-adjacent cells: that is the curve.
        let n = 8u32;
        let mut cells: Vec<(u64, [u32; 3])> = Vec::new();
        for x in 0..n {
            for y in 0..n {
                for z in 0..n {
                    // Scale to the top bits so that the key uses the full resolution.
                    let s = 1 << (HILBERT_BITS - 3);
                    cells.push((hilbert_key([x * s, y * s, z * s]), [x, y, z]));
                }
            }
        }
        cells.sort_unstable();
        for w in cells.windows(2) {
            let d: u32 = (0..3).map(|k| w[0].1[k].abs_diff(w[1].1[k])).sum();
            assert_eq!(d, 1, "{:?} -> {:?}", w[0].1, w[1].1);
        }
        let mut keys: Vec<u64> = cells.iter().map(|c| c.0).collect();
        keys.dedup();
        assert_eq!(keys.len(), 512);
    }

    #[test]
    fn spread_puts_bit_b_at_3b() {
        for b in 0..HILBERT_BITS {
            assert_eq!(spread21(1 << b), 1u64 << (3 * b));
        }
        assert_eq!(spread21((1 << HILBERT_BITS) - 1), 0x1249_2492_4924_9249);
        for b in 0..MORTON_BITS {
            assert_eq!(spread10(1 << b), 1u64 << (3 * b));
        }
        assert_eq!(spread10(1 << MORTON_BITS), 0);
    }

    #[test]
    fn morton_interleaves_x_then_y_then_z() {
        assert_eq!(morton_key([1, 0, 0]), 1);
        assert_eq!(morton_key([0, 1, 0]), 2);
        assert_eq!(morton_key([0, 0, 1]), 4);
        assert_eq!(morton_key([1023; 3]), (1 << 30) - 1);
    }
}
