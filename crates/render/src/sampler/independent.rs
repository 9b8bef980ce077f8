//! Independent counter-based random numbers: every value is a hash of (seed, pixel, sample index,
//! dimension).
//!
//! Because nothing is carried from one sample to the next, a render is a pure function of its
//! inputs: the number of threads, the order of tiles and the split into progressive passes cannot
//! change a single bit of the output (the design of pbrt-v4's `IndependentSampler`, keyed by a
//! hash rather than a seeded stream).

use glam::Vec2;
use multiversion::multiversion;

use super::dimensions::{bsdf_group, light_group, VertexSample, CAMERA_GROUP};

/// A stream of uniform numbers in [0, 1) for one sample of one pixel.
#[derive(Clone, Copy, Debug)]
pub struct SampleStream {
    key: u64,
    dimension: u64,
}

/// The independent sampler's numbers of one sample, by group of the layout in
/// [`super::dimensions`]: dimension `d` of group `g` is number `4 g + d` of the sample's stream.
#[derive(Clone, Copy, Debug)]
pub(super) struct IndependentPoint {
    stream: SampleStream,
}

impl IndependentPoint {
    /// Sample `sample_index` of pixel `pixel_index` under `seed`.
    pub(super) fn new(seed: u64, pixel_index: u64, sample_index: u64) -> Self {
        Self { stream: SampleStream::new(seed, pixel_index, sample_index) }
    }

    /// The four numbers of group `group`.
    #[inline]
    pub(super) fn group(&self, group: u32) -> [f32; 4] {
        let mut stream = self.stream;
        stream.dimension = 4 * u64::from(group);
        [stream.next_1d(), stream.next_1d(), stream.next_1d(), stream.next_1d()]
    }

    /// The key the numbers are hashed from.
    pub(super) fn key(&self) -> u64 {
        self.stream.key
    }

    /// The sample whose numbers are hashed from `key` ([`Self::key`]).
    pub(super) fn from_key(key: u64) -> Self {
        Self { stream: SampleStream { key, dimension: 0 } }
    }
}

/// Camera samples whose keys and numbers [`camera_numbers`] draws in one pass.
pub(super) const CAMERA_LANES: usize = 16;

/// The key of sample `samples[lane]` of pixel `pixels[lane]` under `seed` in each lane, and the
/// first two numbers of its camera group (the pixel jitter).
///
/// The same operations as [`SampleStream::new`] and [`SampleStream::next_1d`], in lanes, so each
/// lane is what `PixelSample::new` and `PixelSample::camera` return, bit for bit. Drawn one path
/// at a time, the key's four 64-bit mixes and the jitter's two took nearly half the camera
/// stage's time (`docs/performance.md`).
#[multiversion(targets(
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2+avx512f+avx512bw+avx512cd+avx512dq+avx512vl",
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2"
))]
pub(super) fn camera_numbers(
    seed: u64,
    pixels: &[u64; CAMERA_LANES],
    samples: &[u64; CAMERA_LANES],
    keys: &mut [u64; CAMERA_LANES],
    jitter: &mut [[f32; CAMERA_LANES]; 2],
) {
    for lane in 0..CAMERA_LANES {
        let key = stream_key(seed, pixels[lane], samples[lane]);
        keys[lane] = key;
        for (offset, numbers) in jitter.iter_mut().enumerate() {
            numbers[lane] = number(key, 4 * u64::from(CAMERA_GROUP) + offset as u64);
        }
    }
}

/// Vertices whose numbers [`vertex_numbers`] draws in one pass.
pub(super) const VERTEX_LANES: usize = 16;

/// The [`VertexSample`] of each lane: that of the vertex at the end of path segment
/// `depths[lane]` (at least 1) of the sample with key `keys[lane]`.
///
/// Each number is [`SampleStream::next_1d`]'s hash of the key and the number's dimension, the
/// same operations in lanes, so each lane is what `PixelSample::vertex` returns, bit for bit.
/// Eight numbers a vertex, each two 64-bit products, cost the scalar sampler 5 to 6 % of a
/// render; with AVX-512 each step is one instruction for eight vertices. The light group's
/// fourth number, which no decision uses, is left out.
#[multiversion(targets(
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2+avx512f+avx512bw+avx512cd+avx512dq+avx512vl",
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2"
))]
pub(super) fn vertex_numbers(
    keys: &[u64; VERTEX_LANES],
    depths: &[u32; VERTEX_LANES],
    numbers: &mut [VertexSample; VERTEX_LANES],
) {
    // Numbers 0 to 2 of the light group, then 0 to 3 of the BSDF group.
    let mut drawn = [[0.0f32; VERTEX_LANES]; 7];
    for (index, lanes) in drawn.iter_mut().enumerate() {
        for lane in 0..VERTEX_LANES {
            let (group, offset) =
                if index < 3 { (light_group(depths[lane]), index) } else { (bsdf_group(depths[lane]), index - 3) };
            lanes[lane] = number(keys[lane], 4 * u64::from(group) + offset as u64);
        }
    }
    let [light_x, light_y, light_pick, bsdf_x, bsdf_y, bsdf_lobe, roulette] = drawn;
    for (lane, vertex) in numbers.iter_mut().enumerate() {
        *vertex = VertexSample {
            light_pick: light_pick[lane],
            light_point: Vec2::new(light_x[lane], light_y[lane]),
            bsdf_lobe: bsdf_lobe[lane],
            bsdf_direction: Vec2::new(bsdf_x[lane], bsdf_y[lane]),
            roulette: roulette[lane],
        };
    }
}

/// 2^-24: turns the top 24 bits of a hash into a float in [0, 1) with every value exact.
const UNIT_FROM_BITS: f32 = 1.0 / 16_777_216.0;

impl SampleStream {
    /// The stream of sample `sample_index` of pixel `pixel_index` under `seed`.
    #[must_use]
    pub fn new(seed: u64, pixel_index: u64, sample_index: u64) -> Self {
        Self { key: stream_key(seed, pixel_index, sample_index), dimension: 0 }
    }

    /// The next uniform number in [0, 1).
    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        let value = number(self.key, self.dimension);
        self.dimension += 1;
        value
    }

    /// The next two uniform numbers in [0, 1)^2.
    #[inline]
    pub fn next_2d(&mut self) -> Vec2 {
        let first = self.next_1d();
        Vec2::new(first, self.next_1d())
    }

    /// The next uniform number in [0, 1) with 53 bits, for the f64 code paths.
    #[inline]
    pub fn next_f64(&mut self) -> f64 {
        let bits = mix64(self.key ^ self.dimension.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        self.dimension += 1;
        (bits >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }
}

/// The key of the stream of sample `sample_index` of pixel `pixel_index` under `seed`.
#[inline(always)]
fn stream_key(seed: u64, pixel_index: u64, sample_index: u64) -> u64 {
    let key = mix64(mix64(seed ^ 0x9E37_79B9_7F4A_7C15) ^ pixel_index.wrapping_mul(0xD1B5_4A32_D192_ED03))
        ^ mix64(sample_index.wrapping_add(0x8CB9_2BA7_2F3D_8DD7));
    mix64(key)
}

/// Number `dimension` of the stream with key `key`, a uniform number in [0, 1).
#[inline(always)]
fn number(key: u64, dimension: u64) -> f32 {
    let bits = mix64(key ^ dimension.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    (bits >> 40) as f32 * UNIT_FROM_BITS
}

/// The SplitMix64 finaliser (Steele, Lea and Flood 2014): a bijective 64-bit mixer whose output
/// passes BigCrush when fed a counter.
#[inline(always)]
#[must_use]
pub fn mix64(mut value: u64) -> u64 {
    value = (value ^ (value >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    value = (value ^ (value >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    value ^ (value >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_pure_functions_of_their_key() {
        let mut first = SampleStream::new(7, 1234, 56);
        let mut again = SampleStream::new(7, 1234, 56);
        for _ in 0..100 {
            assert_eq!(first.next_1d().to_bits(), again.next_1d().to_bits());
        }
        let mut other_sample = SampleStream::new(7, 1234, 57);
        let mut reference = SampleStream::new(7, 1234, 56);
        let same = (0..100).filter(|_| other_sample.next_1d() == reference.next_1d()).count();
        assert!(same < 3, "neighbouring sample indices must give unrelated streams");
    }

    #[test]
    fn values_lie_in_the_unit_interval_with_the_right_mean() {
        let mut total = 0.0f64;
        let count = 200_000;
        for sample in 0..count {
            let value = SampleStream::new(1, 0, sample).next_1d();
            assert!((0.0..1.0).contains(&value));
            total += f64::from(value);
        }
        // The mean of n uniforms has standard deviation 1/sqrt(12 n); 5 sigma never flakes here
        // because the seed is fixed.
        let sigma = (1.0 / (12.0 * count as f64)).sqrt();
        assert!((total / count as f64 - 0.5).abs() < 5.0 * sigma);
    }
}
