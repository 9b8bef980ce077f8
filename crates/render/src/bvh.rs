//! The acceleration structure: obvhs's compressed wide BVH (CWBVH, Ylitie et al. 2017) over the
//! scene's triangles: obvhs builds it, pathlab traverses it (`bvh_traversal.rs`) and tests its
//! triangles watertight (`triangle.rs`); obvhs's own traversal and triangle test are not used
//! (why: the header of `bvh_traversal.rs`; obvhs's triangle test lets rays slip through shared
//! edges).

use std::cell::RefCell;
use std::time::Duration;

use glam::Vec3;
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::cwbvh::CwBvh;
use obvhs::ray::Ray;
use obvhs::triangle::Triangle;
pub use obvhs::BvhBuildParams;

use crate::bvh_traversal::{self, PendingChild};
use crate::triangle::{ShearedRay, TriangleHit, TriangleVertices};

/// A BVH plus the triangles it indexes, stored in BVH leaf order for locality.
pub struct Bvh {
    cwbvh: CwBvh,
    /// Triangles in the order of `cwbvh.primitive_indices`.
    ordered_triangles: Vec<TriangleVertices>,
    /// The scene's triangle index of each slot of `ordered_triangles`.
    triangle_ids: Vec<u32>,
}

/// The closest hit of a ray: which triangle, where on it, and how far.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BvhHit {
    /// Index of the triangle in the scene.
    pub triangle: u32,
    /// Distance and barycentric coordinates.
    pub hit: TriangleHit,
}

impl Bvh {
    /// Builds the BVH over `triangles` (at least one) with the renderer's build parameters.
    #[must_use]
    pub fn build(triangles: &[[Vec3; 3]]) -> Self {
        Self::build_with_params(triangles, BvhBuildParams::medium_build())
    }

    /// Builds the BVH over `triangles` (at least one) with obvhs build parameters of your choice
    /// (for benchmarks of build time against traversal speed).
    #[must_use]
    pub fn build_with_params(triangles: &[[Vec3; 3]], params: BvhBuildParams) -> Self {
        let obvhs_triangles: Vec<Triangle> = triangles
            .iter()
            .map(|[v0, v1, v2]| Triangle { v0: (*v0).into(), v1: (*v1).into(), v2: (*v2).into() })
            .collect();
        let cwbvh = build_cwbvh_from_tris(&obvhs_triangles, params, &mut Duration::default());
        drop(obvhs_triangles);
        let ordered_triangles = cwbvh
            .primitive_indices
            .iter()
            .map(|&id| {
                let [v0, v1, v2] = triangles[id as usize];
                TriangleVertices([v0, v1, v2])
            })
            .collect();
        let triangle_ids = cwbvh.primitive_indices.clone();
        Self { cwbvh, ordered_triangles, triangle_ids }
    }

    /// The closest hit along `origin + t direction` for t in (0, `t_max`).
    #[must_use]
    pub fn closest_hit(&self, origin: Vec3, direction: Vec3, t_max: f32) -> Option<BvhHit> {
        let direction = without_negative_zeros(direction);
        let sheared = ShearedRay::new(origin, direction);
        let ray = Ray::new(origin.into(), direction.into(), 0.0, t_max);
        let closest =
            with_stack(|stack| bvh_traversal::closest_hit(&self.cwbvh, &self.ordered_triangles, stack, &ray, &sheared));
        closest.map(|(slot, hit)| BvhHit { triangle: self.triangle_ids[slot], hit })
    }

    /// True when something lies on `origin + t direction` for t in (0, `t_max`): any hit will
    /// do, so traversal stops at the first.
    #[must_use]
    pub fn occluded(&self, origin: Vec3, direction: Vec3, t_max: f32) -> bool {
        let direction = without_negative_zeros(direction);
        let sheared = ShearedRay::new(origin, direction);
        let ray = Ray::new(origin.into(), direction.into(), 0.0, t_max);
        with_stack(|stack| bvh_traversal::occluded(&self.cwbvh, &self.ordered_triangles, stack, &ray, &sheared))
    }

    /// The scene's index of each triangle in the order of the tree's leaves, where neighbours
    /// lie close together.
    #[must_use]
    pub fn leaf_order(&self) -> &[u32] {
        &self.triangle_ids
    }

    /// True when `other` has the same tree and the same leaf order: two builds of one mesh must be
    /// equal whatever the number of threads that built them, or renders would depend on it.
    #[must_use]
    pub fn same_tree(&self, other: &Self) -> bool {
        self.cwbvh == other.cwbvh && self.triangle_ids == other.triangle_ids
    }

    /// Bytes held by the nodes, the index and the ordered triangles.
    #[must_use]
    pub fn memory_bytes(&self) -> usize {
        self.cwbvh.nodes.len() * std::mem::size_of::<obvhs::cwbvh::node::CwBvhNode>()
            + self.triangle_ids.len() * 4
            + self.ordered_triangles.len() * std::mem::size_of::<TriangleVertices>()
    }
}

/// `direction` with every -0 component made +0. obvhs 0.4 takes a ray's octant from `d < 0`
/// (false for -0) but its inverse direction from the sign bit (-1 / epsilon for -0), so the node
/// test compares the slabs in the wrong order on that axis and the ray misses every node: a
/// camera or mirror ray with a -0 component went through the whole scene. IEEE addition of +0
/// turns -0 into +0 and leaves every other value alone.
#[inline]
fn without_negative_zeros(direction: Vec3) -> Vec3 {
    direction + Vec3::ZERO
}

thread_local! {
    /// One traversal stack per thread, reused by every query, so that tracing allocates nothing
    /// once it has grown to the tree's needs (a node adds at most seven entries net, so 512 cover
    /// 73 levels; it grows past that rather than overflow).
    static STACK: RefCell<Vec<PendingChild>> = RefCell::new(Vec::with_capacity(512));
}

/// Runs `query` with this thread's traversal stack (queries never nest).
#[inline]
fn with_stack<R>(query: impl FnOnce(&mut Vec<PendingChild>) -> R) -> R {
    STACK.with_borrow_mut(query)
}
