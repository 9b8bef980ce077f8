//! Owen-scrambled Sobol points (Burley, "Practical Hash-based Owen Scrambling", JCGT 9(4), 2020),
//! computed with the `sobol_burley` crate's parts (`scrambled_point` says why not by its
//! `sample_4d`): Kuo and Joe's generator matrices, a hashed nested uniform scramble of the points
//! and a hashed nested uniform shuffle of the index.
//!
//! Each group of four dimensions of the layout in [`super::dimensions`] is the first four
//! dimensions of a Sobol sequence with its own scramble and shuffle, seeded by (seed, pixel,
//! replica, group): padding (Burley 2020, sec. 4), so that groups are independent and no
//! decision of a deep bounce is left to the sequence's weak high dimensions; the number of
//! groups is unbounded. A per-pixel seed decorrelates pixels instead of pbrt-v4's
//! `ZSobolSampler`, whose Morton-index layout needs the sample count in advance: here a render
//! can go on without end and every power-of-two prefix of a pixel's samples is well stratified.
//! The shuffle is a nested uniform scramble of the index, which maps the first 2^m indices
//! onto an aligned block of 2^m points of the sequence, itself a (t, m, 4)-net; the first two
//! dimensions, a (0, 2)-sequence, put each of those points in its own elementary interval of
//! area 2^-m.
//!
//! The crate's sequence has 2^16 points; a replica's samples past them are independent
//! numbers (still unbiased, no longer stratified).

use std::sync::OnceLock;

use multiversion::multiversion;
use sobol_burley::parts::{hash, hash_int4, owen_scramble_int4_rev, owen_scramble_rev, sobol_int4_rev, Int4};

use super::independent::{mix64, IndependentPoint};

/// Points per scrambled sequence.
pub(super) const SEQUENCE_LENGTH: u64 = 1 << 16;

/// The Sobol sampler's numbers of one sample.
#[derive(Clone, Copy, Debug)]
pub(super) enum SobolPoint {
    /// Point `index` of the sequences keyed by `key` (one per group).
    Sequence { index: u32, key: u64 },
    /// A sample past the sequence's length.
    PastSequence(IndependentPoint),
}

impl SobolPoint {
    /// Sample `index` of replica `replica` of pixel `pixel_index` under `seed`.
    pub(super) fn new(seed: u64, pixel_index: u64, replica: u64, index: u64) -> Self {
        let key = mix64(
            mix64(seed ^ 0x5DEE_CE66_D1CE_4E5B)
                ^ pixel_index.wrapping_mul(0xD1B5_4A32_D192_ED03)
                ^ mix64(replica.wrapping_add(0x2545_F491_4F6C_DD1D)),
        );
        match u32::try_from(index) {
            Ok(index) if u64::from(index) < SEQUENCE_LENGTH => Self::Sequence { index, key },
            _ => Self::PastSequence(IndependentPoint::new(key, pixel_index, index)),
        }
    }

    /// The four numbers of group `group`.
    #[inline]
    pub(super) fn group(&self, group: u32) -> [f32; 4] {
        match *self {
            Self::Sequence { index, key } => {
                let group_seed = (mix64(key ^ u64::from(group).wrapping_mul(0x9E37_79B9_7F4A_7C15)) >> 32) as u32;
                scrambled_point(index, group_seed)
            }
            Self::PastSequence(point) => point.group(group),
        }
    }
}

/// The unscrambled points of the sequence's first four dimensions by the hexadecimal digits of
/// a bit-reversed index: entry `[position][digit]` is `sobol_burley::parts::sobol_int4_rev` of
/// that digit alone at that position (its top four bits first). A point is the XOR of the
/// direction vectors its index's bits select, so it is the XOR of four entries: four loads
/// instead of the crate's loop over the set bits, whose exit the CPU mispredicts on random
/// indices (a branch per bit instead made the whole render 25 % slower).
type DigitTable = [[[u32; 4]; 16]; 4];

/// [`DigitTable`], computed once from the crate's own function.
static DIGIT_TABLE: OnceLock<DigitTable> = OnceLock::new();

/// Point `index` of the first four dimensions of the Sobol sequence scrambled and shuffled by
/// `seed`: `sobol_burley::sample_4d(index, 0, seed)`, bit for bit (a test pins it), its steps
/// composed here from the crate's `parts`, so that they compile for the CPU's features.
/// `sample_4d` itself is not inlined and stays compiled for the x86-64 baseline, where the
/// crate's vector code, written for SSE2, takes five instructions for a lane-wise 32-bit
/// multiplication and fifteen for a bit reversal: with Sobol points it was 28 % of a sampling
/// profile of the Cornell box. The workspace takes the crate without its `simd` feature, whose
/// portable code is the same integer arithmetic, and LLVM turns it into one AVX2 or AVX-512
/// (GFNI) instruction each here.
#[multiversion(targets(
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2+avx512f+avx512bw+avx512cd+avx512dq+avx512vl+gfni",
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2"
))]
fn scrambled_point(index: u32, seed: u32) -> [f32; 4] {
    // The constants are `sample_4d`'s.
    let shuffled_rev_index = owen_scramble_rev(index.reverse_bits(), hash(seed ^ 0x79c6_8e4a));
    let table = DIGIT_TABLE.get_or_init(|| {
        std::array::from_fn(|position| {
            std::array::from_fn(|digit| sobol_int4_rev((digit as u32) << (28 - 4 * position), 0).into())
        })
    });
    // The sequence's 2^16 points use the top sixteen bits of the reversed index.
    let digit = |position: usize| ((shuffled_rev_index >> (28 - 4 * position)) & 0xf) as usize;
    let sobol: [u32; 4] = std::array::from_fn(|lane| {
        table[0][digit(0)][lane] ^ table[1][digit(1)][lane] ^ table[2][digit(2)][lane] ^ table[3][digit(3)][lane]
    });
    let scramble = Int4::from([seed.wrapping_mul(0x9c8f_2d3b); 4])
        ^ Int4::from([0x912f_69ba, 0x174f_18ab, 0x691e_72ca, 0xb40c_c1b8]);
    owen_scramble_int4_rev(Int4::from(sobol), hash_int4(scramble)).reverse_bits().to_f32_norm()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::SampleStream;

    #[test]
    fn points_are_the_crates_bit_for_bit() {
        // Every index of the sequence under a few seeds, and random pairs under many.
        let mut stream = SampleStream::new(59, 0, 0);
        let seeds: Vec<u32> = (0..4).map(|_| (mix64(stream.next_f64().to_bits()) >> 32) as u32).collect();
        let every_index = seeds.iter().flat_map(|&seed| (0..SEQUENCE_LENGTH as u32).map(move |index| (index, seed)));
        let random = (0..100_000).map(|_| {
            let bits = mix64(stream.next_f64().to_bits());
            ((bits & 0xffff) as u32, (bits >> 32) as u32)
        });
        let mut checked = 0;
        for (index, seed) in every_index.chain(random).chain([(0, 0), (65_535, u32::MAX)]) {
            let expected = sobol_burley::sample_4d(index, 0, seed).map(f32::to_bits);
            assert_eq!(scrambled_point(index, seed).map(f32::to_bits), expected, "index {index}, seed {seed:#x}");
            checked += 1;
        }
        assert_eq!(checked, 4 * 65_536 + 100_002);
    }
}
