//! How a scene finds the triangles a ray meets: a tree for most scenes, and for the
//! few-dozen-triangle scenes where a tree's bookkeeping costs more than the tests it saves,
//! blocks of eight triangles tested in vector registers behind one box each
//! (`triangle_blocks.rs`). Both give the watertight test's hits.

use glam::Vec3;

use crate::bvh::{Bvh, BvhHit};
use crate::triangle_blocks::{self, TriangleBlocks};

/// The structure a scene's ray queries go through.
pub enum Accelerator {
    /// obvhs's compressed wide BVH.
    Bvh(Bvh),
    /// Blocks of eight triangles behind their boxes (scenes of at most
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

    /// The structure's name in benchmark output: `bvh` or `blocks`.
    #[must_use]
    pub fn label(&self) -> &'static str {
        match self {
            Self::Bvh(_) => "bvh",
            Self::Blocks(_) => "blocks",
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

#[cfg(test)]
mod tests {
    use super::*;

    /// `count` unit triangles side by side along x, in the plane z = 0.
    fn strip(count: usize) -> Vec<[Vec3; 3]> {
        (0..count)
            .map(|i| {
                let x = i as f32;
                [Vec3::new(x, 0.0, 0.0), Vec3::new(x + 0.5, 0.0, 0.0), Vec3::new(x, 1.0, 0.0)]
            })
            .collect()
    }

    #[test]
    fn scenes_up_to_the_blocks_limit_get_blocks_and_larger_ones_the_tree() {
        let limit = triangle_blocks::MAX_TRIANGLES;
        for (count, blocks_expected) in [(1, true), (limit, true), (limit + 1, false)] {
            let triangles = strip(count);
            let accelerator = Accelerator::build(&triangles);
            let (blocks_built, structure_bytes) = match &accelerator {
                Accelerator::Blocks(blocks) => (true, blocks.memory_bytes()),
                Accelerator::Bvh(bvh) => (false, bvh.memory_bytes()),
            };
            assert_eq!(blocks_built, blocks_expected, "{count} triangles");
            assert_eq!(accelerator.label(), if blocks_expected { "blocks" } else { "bvh" }, "{count} triangles");
            // The structure's own count, which holds at least every triangle's nine coordinates.
            assert_eq!(accelerator.memory_bytes(), structure_bytes, "{count} triangles");
            assert!(structure_bytes >= count * std::mem::size_of::<[Vec3; 3]>(), "{count} triangles");
            // Straight down onto the last triangle, and short of it.
            let origin = Vec3::new(count as f32 - 0.8, 0.2, 1.0);
            let hit = accelerator.closest_hit(origin, -Vec3::Z, f32::INFINITY).map(|hit| hit.triangle);
            assert_eq!(hit, Some(count as u32 - 1), "{count} triangles");
            assert!(accelerator.occluded(origin, -Vec3::Z, f32::INFINITY), "{count} triangles");
            assert!(accelerator.closest_hit(origin, -Vec3::Z, 0.5).is_none(), "{count} triangles");
            assert!(!accelerator.occluded(origin, -Vec3::Z, 0.5), "{count} triangles");
        }
    }
}
