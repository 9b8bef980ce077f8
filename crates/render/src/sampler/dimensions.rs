//! The dimension layout of a camera path: which numbers each decision draws.
//!
//! A path sample is a sequence of groups of four dimensions. Group 0 is the camera's; path
//! vertex `depth` (1 for the camera ray's hit) owns two groups, one for light sampling and one
//! for the continuation, so each decision of each bounce has dimensions of its own whether or
//! not the decisions before it were taken:
//!
//! | group | 0 | 1 | 2 | 3 |
//! |---|---|---|---|---|
//! | camera | pixel jitter x | pixel jitter y | | |
//! | light of vertex `d` | light point u | light point v | light pick | |
//! | BSDF of vertex `d` | direction u | direction v | lobe choice | roulette |
//!
//! The two-dimensional decisions sit on a group's first two dimensions, which every sampler
//! stratifies as a pair (for Sobol points, the (0, 2)-sequence of its first two dimensions).
//! Groups are randomised independently of each other (padding, Burley 2020, sec. 4;
//! Kollig and Keller 2002), so a deep bounce is sampled as well as the first.

use glam::Vec2;

/// The group of the camera ray's numbers.
pub const CAMERA_GROUP: u32 = 0;

/// The group of the light sample of the vertex at the end of path segment `depth` (>= 1).
#[inline]
#[must_use]
pub const fn light_group(depth: u32) -> u32 {
    2 * depth - 1
}

/// The group of the continuation (BSDF) sample and roulette of the vertex at `depth` (>= 1).
#[inline]
#[must_use]
pub const fn bsdf_group(depth: u32) -> u32 {
    2 * depth
}

/// The numbers of a camera ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraSample {
    /// Position in the pixel, in [0, 1)^2.
    pub pixel_jitter: Vec2,
}

/// The numbers of one path vertex, one field per decision (pbrt-v4's named sample records).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VertexSample {
    /// Picks the emitter of light sampling.
    pub light_pick: f32,
    /// Places the point on the picked emitter.
    pub light_point: Vec2,
    /// Chooses the BRDF lobe of the continuation.
    pub bsdf_lobe: f32,
    /// Draws the continuation direction from the chosen lobe.
    pub bsdf_direction: Vec2,
    /// Decides Russian roulette after the continuation.
    pub roulette: f32,
}
