//! How a scene finds the triangles a ray meets: a tree for most scenes, every triangle in vector
//! registers for the few-dozen-triangle scenes where a tree's bookkeeping costs more than the
//! tests it saves (`triangle_blocks.rs`). Both give the watertight test's hits.

use glam::Vec3;

use crate::bvh::{Bvh, BvhHit};
use crate::triangle_blocks::{self, TriangleBlocks};

/// The structure a scene's ray queries go through.
pub enum Accelerator {
    /// obvhs's compressed wide BVH.
    Bvh(Bvh),
    /// Every triangle tested, eight at a time (scenes of at most
    /// [`triangle_blocks::MAX_TRIANGLES`] triangles).
    Blocks(TriangleBlocks),
}

impl Accelerator {
    /// The faster structure for `triangles` (at least one).
    #[must_use]
    pub fn build(triangles: &[[Vec3; 3]]) -> Self {
        let bvh = Bvh::build(triangles);
        if triangles.len() <= triangle_blocks::MAX_TRIANGLES {
            // The tree's leaf order keeps the triangles of a block together.
            Self::Blocks(TriangleBlocks::new(triangles, bvh.leaf_order()))
        } else {
            Self::Bvh(bvh)
        }
    }

    /// The closest hit along `origin + t direction` for t in (0, `t_max`).
    #[inline]
    #[must_use]
    pub fn closest_hit(&self, origin: Vec3, direction: Vec3, t_max: f32) -> Option<BvhHit> {
        match self {
            Self::Bvh(bvh) => bvh.closest_hit(origin, direction, t_max),
            Self::Blocks(blocks) => blocks.closest_hit(origin, direction, t_max),
        }
    }

    /// True when something lies on `origin + t direction` for t in (0, `t_max`).
    #[inline]
    #[must_use]
    pub fn occluded(&self, origin: Vec3, direction: Vec3, t_max: f32) -> bool {
        match self {
            Self::Bvh(bvh) => bvh.occluded(origin, direction, t_max),
            Self::Blocks(blocks) => blocks.occluded(origin, direction, t_max),
        }
    }

    /// Bytes held by the structure and its copy of the triangles.
    #[must_use]
    pub fn memory_bytes(&self) -> usize {
        match self {
            Self::Bvh(bvh) => bvh.memory_bytes(),
            Self::Blocks(blocks) => blocks.memory_bytes(),
        }
    }
}
