//! The acceleration structure: obvhs's compressed wide BVH (CWBVH, Ylitie et al. 2017) over the
//! scene's triangles: obvhs builds it, pathlab keeps its topology with exact child boxes
//! (`wide_node.rs`), traverses it (`bvh_traversal.rs`) and tests its triangles watertight
//! (`triangle.rs`); obvhs's own traversal and triangle test are not used (why: the header of
//! `bvh_traversal.rs`; obvhs's triangle test lets rays slip through shared edges).

use std::cell::RefCell;
use std::time::Duration;

use glam::Vec3;
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::triangle::Triangle;
pub use obvhs::BvhBuildParams;

use crate::bvh_traversal::{self, PendingChild, RayQuery};
use crate::ray_packet::{self, PacketHit, PacketLeaves, RayLanes, PACKET_LANES, PACKET_SCENE_TRIANGLES};
use crate::triangle::{TriangleHit, TriangleVertices};
use crate::wide_node::{self, WideNode};

/// A BVH plus the triangles it indexes, stored in BVH leaf order for locality.
pub struct Bvh {
    /// The tree's nodes, the root first.
    nodes: Vec<WideNode>,
    /// Triangles in the order of the tree's leaves.
    ordered_triangles: Vec<TriangleVertices>,
    /// The scene's triangle index of each slot of `ordered_triangles`.
    triangle_ids: Vec<u32>,
    /// The traversal stack's length this tree needs (`bvh_traversal::stack_size`).
    stack_size: usize,
    /// Whether queries of many rays go by packets ([`Self::takes_packets`]).
    takes_packets: bool,
    /// The tree's leaves in slot order, for the packets: in a scene of at most
    /// [`PACKET_SCENE_TRIANGLES`] triangles, else empty.
    packet_leaves: PacketLeaves,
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
        let ordered_triangles: Vec<TriangleVertices> = cwbvh
            .primitive_indices
            .iter()
            .map(|&id| {
                let [v0, v1, v2] = triangles[id as usize];
                TriangleVertices([v0, v1, v2])
            })
            .collect();
        let (nodes, depth) = wide_node::wide_nodes(&cwbvh, &ordered_triangles);
        let stack_size = bvh_traversal::stack_size(depth);
        let small = ordered_triangles.len() <= PACKET_SCENE_TRIANGLES;
        let takes_packets = small && ray_packet::packets_pay();
        let packet_leaves =
            if small { PacketLeaves::new(&nodes, ordered_triangles.len()) } else { PacketLeaves::default() };
        Self {
            nodes,
            ordered_triangles,
            triangle_ids: cwbvh.primitive_indices,
            stack_size,
            takes_packets,
            packet_leaves,
        }
    }

    /// The closest hit along `origin + t direction` for t in (0, `t_max`).
    #[must_use]
    pub fn closest_hit(&self, origin: Vec3, direction: Vec3, t_max: f32) -> Option<BvhHit> {
        let query = RayQuery { origin, direction, t_max };
        let closest =
            self.with_stack(|stack| bvh_traversal::closest_hit(&self.nodes, &self.ordered_triangles, stack, &query));
        closest.map(|(slot, hit)| BvhHit { triangle: self.triangle_ids[slot], hit })
    }

    /// True when something lies on `origin + t direction` for t in (0, `t_max`): any hit will
    /// do, so traversal stops at the first.
    #[must_use]
    pub fn occluded(&self, origin: Vec3, direction: Vec3, t_max: f32) -> bool {
        let query = RayQuery { origin, direction, t_max };
        self.with_stack(|stack| bvh_traversal::occluded(&self.nodes, &self.ordered_triangles, stack, &query))
    }

    /// True when queries of sixteen rays at once ([`Self::closest_hits_lanes`],
    /// [`Self::occluded_lanes`]) test a packet of rays against the triangles of the leaves its rays
    /// meet (`ray_packet.rs`) instead of walking the tree:
    /// a scene of at most [`PACKET_SCENE_TRIANGLES`] triangles on a CPU where packets pay
    /// ([`ray_packet::packets_pay`]). Both give the same answers.
    #[must_use]
    pub(crate) fn takes_packets(&self) -> bool {
        self.takes_packets
    }

    /// Hands `found` the closest hit of the rays in the first `count` lanes of `rays`, in lane
    /// order: what [`Self::closest_hit`] returns for each, computed as one packet where the scene
    /// takes packets.
    pub(crate) fn closest_hits_lanes(&self, rays: &RayLanes, count: usize, mut found: impl FnMut(Option<BvhHit>)) {
        if self.takes_packets() {
            self.closest_hits_by_packet(rays, count, found);
        } else {
            for lane in 0..count {
                let query = rays.query(lane);
                found(self.closest_hit(query.origin, query.direction, query.t_max));
            }
        }
    }

    /// [`Self::closest_hits_lanes`] by a packet, on any CPU, in a scene of at most
    /// [`PACKET_SCENE_TRIANGLES`] triangles.
    pub(crate) fn closest_hits_by_packet(&self, rays: &RayLanes, count: usize, mut found: impl FnMut(Option<BvhHit>)) {
        debug_assert!(self.packet_leaves.covers(self.ordered_triangles.len()), "a scene too large for packets");
        let mut packet_hits: [PacketHit; PACKET_LANES] = [None; PACKET_LANES];
        let packet_hits = &mut packet_hits[..count];
        ray_packet::closest_hits(&self.ordered_triangles, &self.packet_leaves, rays, packet_hits);
        for &packet_hit in packet_hits.iter() {
            found(packet_hit.map(|(slot, hit)| BvhHit { triangle: self.triangle_ids[slot], hit }));
        }
    }

    /// The bits of the lanes of `used` whose rays in `rays` are occluded: what [`Self::occluded`]
    /// returns for each, computed as one packet where the scene takes packets.
    pub(crate) fn occluded_lanes(&self, rays: &RayLanes, used: u32) -> u32 {
        if self.takes_packets() {
            return self.occluded_by_packet(rays, used);
        }
        (0..PACKET_LANES).filter(|lane| (used >> lane) & 1 != 0).fold(0, |blocked, lane| {
            let query = rays.query(lane);
            blocked | u32::from(self.occluded(query.origin, query.direction, query.t_max)) << lane
        })
    }

    /// [`Self::occluded_lanes`] by a packet, on any CPU, in a scene of at most
    /// [`PACKET_SCENE_TRIANGLES`] triangles.
    pub(crate) fn occluded_by_packet(&self, rays: &RayLanes, used: u32) -> u32 {
        debug_assert!(self.packet_leaves.covers(self.ordered_triangles.len()), "a scene too large for packets");
        ray_packet::occluded(&self.ordered_triangles, &self.packet_leaves, rays, used)
    }

    /// The tree's leaves as the packets read them.
    #[cfg(test)]
    pub(crate) fn packet_leaves(&self) -> &PacketLeaves {
        &self.packet_leaves
    }

    /// The triangles in the order of the tree's leaves.
    #[cfg(test)]
    pub(crate) fn ordered_triangles(&self) -> &[TriangleVertices] {
        &self.ordered_triangles
    }

    /// True when `other` has the same tree and the same leaf order: two builds of one mesh must be
    /// equal whatever the number of threads that built them, or renders would depend on it.
    #[must_use]
    pub fn same_tree(&self, other: &Self) -> bool {
        self.nodes == other.nodes && self.triangle_ids == other.triangle_ids
    }

    /// Bytes held by the nodes, the index, the ordered triangles and the packets' leaves.
    #[must_use]
    pub fn memory_bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<WideNode>()
            + self.triangle_ids.len() * 4
            + self.ordered_triangles.len() * std::mem::size_of::<TriangleVertices>()
            + self.packet_leaves.memory_bytes()
    }
}

thread_local! {
    /// One traversal stack per thread, reused by every query, so that tracing allocates nothing
    /// once it has grown to the deepest tree's needs.
    static STACK: RefCell<Vec<PendingChild>> = const { RefCell::new(Vec::new()) };
}

impl Bvh {
    /// Runs `query` with this thread's traversal stack, grown to this tree's needs (queries never
    /// nest).
    #[inline]
    fn with_stack<R>(&self, query: impl FnOnce(&mut [PendingChild]) -> R) -> R {
        STACK.with_borrow_mut(|stack| {
            if stack.len() < self.stack_size {
                stack.resize(self.stack_size, PendingChild::default());
            }
            query(stack)
        })
    }
}
