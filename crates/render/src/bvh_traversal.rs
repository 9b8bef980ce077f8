//! Closest-hit and occlusion traversal of the BVH's eight-wide nodes (`wide_node.rs`: the
//! topology of obvhs's compressed wide BVH, Ylitie, Karras and Laine 2017, with exact child
//! boxes); the traversal and the node test are pathlab's own, compiled for the CPU it runs on.
//!
//! obvhs's own traversal (`traverse!` with `CwBvhNode::intersect_ray`, read in its source,
//! `cwbvh/simd.rs`, `cwbvh/node.rs`, `cwbvh/traverse_macro.rs`) is not used, for these reasons:
//! - its node test clips every child's interval at a fixed distance of 1e-4, so hits closer than
//!   that are lost whatever the scene's size; here the ray's own interval (0, t_max) is used;
//! - its slab distances are not widened for rounding, so a ray through the edge or corner of a
//!   child box can miss the box of the triangle it hits there (`tests/bvh_brute_force.rs` aims
//!   rays at such corners); here the far distance is widened by a bound on the rounding (pbrt-v4's
//!   conservative slab test, section 6.8.2 of the 4th edition), which holds because the boxes'
//!   planes are exact floats;
//! - its node test is written for SSE2, four lanes at a time, building floats from bytes one at
//!   a time;
//! - it orders children by the ray's octant and tests every pending node again, however far;
//!   here children are visited nearest entry first and a pending child beyond the closest hit
//!   is dropped unread;
//! - its stack holds 32 entries and overwrites the last when full; here it is sized to the
//!   tree's depth (`stack_size`).
//!
//! `multiversion` compiles each traversal for x86-64-v4 (AVX-512), x86-64-v3 (AVX2, FMA) and the
//! baseline, and picks the best the CPU has at run time, so one binary runs on every x86-64 and
//! on other architectures (where only the baseline is built). The versions for AVX run the node
//! test in AVX intrinsics, called safely through `pulp`'s token for the feature (`unsafe` is
//! forbidden here); the baseline runs the same test in plain Rust, which the compiler turns into
//! vector code too. The two compute the same operations in the same order and return the same
//! (a test below compares them), every version visits a superset of the boxes a ray truly meets
//! and then runs the same watertight triangle test in the same order, so every version returns
//! the same hit.

#[cfg(target_arch = "x86")]
use std::arch::x86::{__m256, _CMP_LE_OQ};
#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::{__m256, _CMP_LE_OQ};

use glam::Vec3;
use multiversion::multiversion;
#[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
use pulp::core_arch::x86::Avx;

use crate::offset::gamma;
use crate::triangle::{larger, smaller, ShearedRay, TriangleHit, TriangleVertices};
use crate::wide_node::WideNode;

/// The factor that widens far slab distances, and the closest hit where it culls boxes, against
/// rounding (pbrt-v4's conservative slab test, section 6.8.2). With unit roundoff u, an entry
/// (b - o) * (1 / d) takes three rounded operations, so it is at most (1 + gamma(3)) times the
/// true one. An exit is computed as (b - o) * (factor / d), the factor folded into the ray's
/// inverse (one more rounding), so it is at least factor (1 - u)^4 times the true exit. With the
/// factor 1 + 4 gamma(3), about 1 + 12 u, the exit keeps (1 + 12 u)(1 - 4 u), about 1 + 8 u,
/// above the entry's 1 + 3 u: a box that the ray truly enters at or before it leaves (or before
/// the closest hit, which is widened by the same factor) is never culled.
pub(crate) const SLAB_WIDENING: f32 = 1.0 + 4.0 * gamma(3);

/// What a query asks about: the segment `origin + t direction` for t in (0, `t_max`). The
/// traversals prepare it for the slab and triangle tests themselves, so that the preparation is
/// compiled for the same CPU features as they are, not for the baseline.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RayQuery {
    /// Where the ray starts.
    pub(crate) origin: Vec3,
    /// Its direction; t is measured in its length.
    pub(crate) direction: Vec3,
    /// The end of the segment.
    pub(crate) t_max: f32,
}

/// A ray prepared for the slab test: origin, inverse direction, and which axes it travels down.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SlabRay {
    /// Where the ray starts.
    pub(crate) origin: [f32; 3],
    /// 1 / d per axis, infinite where d is 0 (or below about 3e-39). A ray parallel to an axis
    /// whose origin lies on a box's plane across it then has the distance 0 * inf = NaN to that
    /// plane: it never crosses the plane, and the box must be kept. `larger` and `smaller` (and
    /// `_mm256_max_ps` and `_mm256_min_ps`) return their second operand when the first is NaN,
    /// and the node test combines the distances so that every NaN ends as a first operand: it
    /// drops out (with the distance it was paired with, which can only move the entry earlier and
    /// the exit later, keeping the box). A finite stand-in for the infinity would make that
    /// distance 0, and cull the box wherever another axis's entry is positive.
    pub(crate) inverse: [f32; 3],
    /// The inverse times `SLAB_WIDENING`, for exits.
    pub(crate) inverse_far: [f32; 3],
    /// Where the inverse is negative, so that a box is entered through its largest coordinate
    /// (taken from the inverse, not from d < 0, so that a component -0 counts as negative on both
    /// sides: obvhs's ray disagreed there and missed every box).
    pub(crate) negative: [bool; 3],
    /// The end of the ray's interval (0, t_max).
    t_max: f32,
}

impl From<&RayQuery> for SlabRay {
    #[inline(always)]
    fn from(&RayQuery { origin, direction, t_max }: &RayQuery) -> Self {
        let inverse = direction.to_array().map(|component| 1.0 / component);
        Self {
            origin: origin.to_array(),
            inverse,
            inverse_far: inverse.map(|inverse| inverse * SLAB_WIDENING),
            negative: inverse.map(|inverse| inverse < 0.0),
            t_max,
        }
    }
}

impl SlabRay {
    /// The planes of `node`'s child boxes through which the ray enters them, per axis.
    #[inline(always)]
    fn near_planes<'node>(&self, node: &'node WideNode) -> [&'node [f32; 8]; 3] {
        [0, 1, 2].map(|axis| &node.bounds[usize::from(self.negative[axis])][axis])
    }

    /// The planes through which it leaves them.
    #[inline(always)]
    fn far_planes<'node>(&self, node: &'node WideNode) -> [&'node [f32; 8]; 3] {
        [0, 1, 2].map(|axis| &node.bounds[usize::from(!self.negative[axis])][axis])
    }
}

/// One pending child on the traversal stack: where the ray enters its box, and what it is.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct PendingChild {
    /// The ray's entry distance into the child's box (0 when it starts inside).
    t_entry: f32,
    /// An inner node's index in the node array, or a leaf's first slot in BVH order.
    index: u32,
    /// The leaf's number of triangles (1 to 3), or 0 for an inner node.
    triangles: u32,
}

impl PendingChild {
    /// The root node, where every query starts.
    const ROOT: Self = Self { t_entry: 0.0, index: 0, triangles: 0 };

    /// Child slot `lane` of `node`, entered at `t_entry`.
    #[inline(always)]
    fn of(node: &WideNode, lane: usize, t_entry: f32) -> Self {
        Self { t_entry, index: node.child[lane], triangles: u32::from(node.triangles[lane]) }
    }
}

/// The stack length a query needs on a tree with `depth` levels of inner nodes: a visited node
/// leaves at most seven of its children pending (the nearest is visited next), and pending
/// children of one level are all popped before any of the level above.
pub(crate) const fn stack_size(depth: usize) -> usize {
    7 * depth + 1
}

/// The closest hit of `ray` in (0, `ray.t_max`) among `triangles` (in BVH slot order), as the
/// slot and the hit. `stack` is scratch space of at least `stack_size` of the tree's depth.
///
/// Children are visited nearest entry first (their entry distances sorted per node, as Embree
/// does); the nearest is visited next without going through the stack, and a pending child whose
/// entry lies beyond the closest hit found so far is dropped without loading it. obvhs's
/// `traverse!` orders children by the ray's octant only and tests every pending node again.
// The x86-64-v4 and -v3 levels spelled as features (the CPU names also enable `lahfsahf`,
// which stable Rust does not accept).
#[multiversion(targets(
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2+avx512f+avx512bw+avx512cd+avx512dq+avx512vl",
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2"
))]
pub(crate) fn closest_hit(
    nodes: &[WideNode],
    triangles: &[TriangleVertices],
    stack: &mut [PendingChild],
    query: &RayQuery,
) -> Option<(usize, TriangleHit)> {
    // `target_cfg_f!` is decided per version at compile time (`selected_target!()`'s feature
    // lookup ran at every query, about 1 000 instructions); the token's check is one load.
    #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
    if multiversion::target::target_cfg_f!(target_feature = "avx") {
        if let Some(avx) = Avx::try_new() {
            return closest_hit_with(avx, nodes, triangles, stack, query);
        }
    }
    portable_closest_hit(nodes, triangles, stack, query)
}

/// [`closest_hit`] with the portable node test, kept out of line so that the versions compiled for
/// AVX hold only their own traversal.
#[inline(never)]
fn portable_closest_hit(
    nodes: &[WideNode],
    triangles: &[TriangleVertices],
    stack: &mut [PendingChild],
    query: &RayQuery,
) -> Option<(usize, TriangleHit)> {
    closest_hit_with(PortableNodeTest, nodes, triangles, stack, query)
}

/// The body of [`closest_hit`], with `node_test`.
#[inline(always)]
fn closest_hit_with(
    node_test: impl NodeTest,
    nodes: &[WideNode],
    triangles: &[TriangleVertices],
    stack: &mut [PendingChild],
    query: &RayQuery,
) -> Option<(usize, TriangleHit)> {
    let (ray, sheared) = (&SlabRay::from(query), &ShearedRay::new(query.origin, query.direction));
    // One traversal per dominant axis, so that the triangle test's choice of axes is made once
    // per query, not once per triangle (where it is a mispredicted branch on incoherent rays,
    // unless LLVM happens to move it out of the loop).
    match sheared.axes() {
        [1, 2, 0] => closest_hit_along::<1, 2, 0>(node_test, nodes, triangles, stack, ray, sheared),
        [2, 0, 1] => closest_hit_along::<2, 0, 1>(node_test, nodes, triangles, stack, ray, sheared),
        _ => closest_hit_along::<0, 1, 2>(node_test, nodes, triangles, stack, ray, sheared),
    }
}

/// [`closest_hit_with`] for a ray whose shear maps axes `X`, `Y` and `Z` to x, y and z.
#[inline(always)]
fn closest_hit_along<const X: usize, const Y: usize, const Z: usize>(
    node_test: impl NodeTest,
    nodes: &[WideNode],
    triangles: &[TriangleVertices],
    stack: &mut [PendingChild],
    ray: &SlabRay,
    sheared: &ShearedRay,
) -> Option<(usize, TriangleHit)> {
    // The closest distance so far (or the query's end), and the test's bound, which takes in a
    // hit at exactly that distance: of two triangles at the same least distance (coplanar and
    // overlapping, as some models have) the lower slot wins, whichever the traversal meets
    // first, so that the answer is the packets' too (`ray_packet.rs`, which tests in slot order).
    let mut t_max = ray.t_max;
    let mut limit = t_max.next_up();
    let mut closest: Option<(usize, TriangleHit)> = None;
    let mut pending = 0;
    let mut current = PendingChild::ROOT;
    loop {
        if current.triangles > 0 {
            let first = current.index as usize;
            for (offset, triangle) in triangles[first..first + current.triangles as usize].iter().enumerate() {
                if let Some(hit) = triangle.intersect_along::<X, Y, Z>(sheared, limit) {
                    let slot = first + offset;
                    if hit.t < t_max || closest.is_some_and(|(best, _)| slot < best) {
                        t_max = hit.t;
                        limit = hit.t.next_up();
                        closest = Some((slot, hit));
                    }
                }
            }
        } else {
            let node = &nodes[current.index as usize];
            let (hit_lanes, t_entry) = node_test.child_hits(node, ray, t_max);
            if hit_lanes != 0 {
                current = nearest_pushing_the_rest(stack, &mut pending, node, hit_lanes, &t_entry);
                continue;
            }
        }
        // The nearest pending child that the closest hit has not put out of reach.
        loop {
            if pending == 0 {
                return closest;
            }
            pending -= 1;
            current = stack[pending];
            if current.t_entry <= t_max * SLAB_WIDENING {
                break;
            }
        }
    }
}

/// True when any of `triangles` is hit in (0, `ray.t_max`); traversal stops at the first hit.
/// `stack` is scratch space of at least `stack_size` of the tree's depth. A node's leaf
/// triangles are tested as soon as the node is, before any inner child: a large occluder near
/// the root (a wall) then ends the query early, where visiting leaves in entry order along with
/// inner nodes cost four times the instructions on camera rays through a 100k-triangle mesh.
#[multiversion(targets(
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2+avx512f+avx512bw+avx512cd+avx512dq+avx512vl",
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2"
))]
pub(crate) fn occluded(
    nodes: &[WideNode],
    triangles: &[TriangleVertices],
    stack: &mut [PendingChild],
    query: &RayQuery,
) -> bool {
    #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
    if multiversion::target::target_cfg_f!(target_feature = "avx") {
        if let Some(avx) = Avx::try_new() {
            return occluded_with(avx, nodes, triangles, stack, query);
        }
    }
    portable_occluded(nodes, triangles, stack, query)
}

/// [`occluded`] with the portable node test, kept out of line so that the versions compiled for
/// AVX hold only their own traversal.
#[inline(never)]
fn portable_occluded(
    nodes: &[WideNode],
    triangles: &[TriangleVertices],
    stack: &mut [PendingChild],
    query: &RayQuery,
) -> bool {
    occluded_with(PortableNodeTest, nodes, triangles, stack, query)
}

/// The body of [`occluded`], with `node_test`.
#[inline(always)]
fn occluded_with(
    node_test: impl NodeTest,
    nodes: &[WideNode],
    triangles: &[TriangleVertices],
    stack: &mut [PendingChild],
    query: &RayQuery,
) -> bool {
    let (ray, sheared) = (&SlabRay::from(query), &ShearedRay::new(query.origin, query.direction));
    let mut pending = 0;
    let mut current = 0;
    loop {
        let node = &nodes[current];
        let (hit_lanes, t_entry) = node_test.child_hits(node, ray, ray.t_max);
        // A plain loop, not a closure or `Iterator::any`: LLVM left those out of line, compiled
        // for the baseline instead of for this traversal's CPU features.
        let mut leaf_lanes = hit_lanes & !u32::from(node.inner);
        while leaf_lanes != 0 {
            let lane = leaf_lanes.trailing_zeros() as usize;
            leaf_lanes &= leaf_lanes - 1;
            let first = node.child[lane] as usize;
            for triangle in &triangles[first..first + usize::from(node.triangles[lane])] {
                if triangle.intersect(sheared, ray.t_max).is_some() {
                    return true;
                }
            }
        }
        let inner_lanes = hit_lanes & u32::from(node.inner);
        if inner_lanes != 0 {
            current = nearest_pushing_the_rest(stack, &mut pending, node, inner_lanes, &t_entry).index as usize;
        } else if pending == 0 {
            return false;
        } else {
            pending -= 1;
            current = stack[pending].index as usize;
        }
    }
}

/// The nearest of the children of `node` in `hit_lanes` (at least one); the others are pushed
/// onto `stack[..*pending]`, farthest entry first, so that the nearest of them is popped next.
/// One or two children, the common cases, take no sort; more take an insertion sort. Of two
/// children with the same entry, the higher slot comes first.
#[inline(always)]
fn nearest_pushing_the_rest(
    stack: &mut [PendingChild],
    pending: &mut usize,
    node: &WideNode,
    hit_lanes: u32,
    t_entry: &[f32; 8],
) -> PendingChild {
    let first_lane = hit_lanes.trailing_zeros() as usize;
    let others = hit_lanes & (hit_lanes - 1);
    let first = PendingChild::of(node, first_lane, t_entry[first_lane]);
    if others == 0 {
        return first;
    }
    if others & (others - 1) == 0 {
        let second_lane = others.trailing_zeros() as usize;
        let second = PendingChild::of(node, second_lane, t_entry[second_lane]);
        let (nearer, farther) = if first.t_entry < second.t_entry { (first, second) } else { (second, first) };
        stack[*pending] = farther;
        *pending += 1;
        return nearer;
    }
    let first_new = *pending;
    for_each_lane(hit_lanes, |lane| {
        let child = PendingChild::of(node, lane, t_entry[lane]);
        let mut position = *pending;
        while position > first_new && stack[position - 1].t_entry < child.t_entry {
            stack[position] = stack[position - 1];
            position -= 1;
        }
        stack[position] = child;
        *pending += 1;
    });
    *pending -= 1;
    stack[*pending]
}

/// Calls `visit` with the index of every set bit of `lanes`, lowest first.
#[inline(always)]
fn for_each_lane(lanes: u32, mut visit: impl FnMut(usize)) {
    let mut remaining = lanes;
    while remaining != 0 {
        visit(remaining.trailing_zeros() as usize);
        remaining &= remaining - 1;
    }
}

/// A node test: which children of `node` the ray meets in (0, `t_max`), as a mask of child
/// slots, and where it enters each child's box (both conservative: `SLAB_WIDENING`). Every
/// implementation computes the same operations in the same order, so they return the same.
trait NodeTest: Copy {
    /// The children's mask and entry distances.
    fn child_hits(self, node: &WideNode, ray: &SlabRay, t_max: f32) -> (u32, [f32; 8]);
}

/// The node test in plain Rust, for every target.
#[derive(Clone, Copy)]
struct PortableNodeTest;

impl NodeTest for PortableNodeTest {
    #[inline(always)]
    fn child_hits(self, node: &WideNode, ray: &SlabRay, t_max: f32) -> (u32, [f32; 8]) {
        let [near_x, near_y, near_z] = ray.near_planes(node);
        let [far_x, far_y, far_z] = ray.far_planes(node);
        let [origin_x, origin_y, origin_z] = ray.origin;
        let [inverse_x, inverse_y, inverse_z] = ray.inverse;
        let [far_inverse_x, far_inverse_y, far_inverse_z] = ray.inverse_far;
        let t_max = t_max * SLAB_WIDENING;
        // One loop over the eight children with every operand a plain array element, which the
        // compiler turns into eight-lane code.
        let mut hit_lanes = 0u32;
        let mut entries = [0.0; 8];
        for lane in 0..8 {
            let t_near = larger(
                larger((near_x[lane] - origin_x) * inverse_x, (near_y[lane] - origin_y) * inverse_y),
                larger((near_z[lane] - origin_z) * inverse_z, 0.0),
            );
            let t_far = smaller(
                smaller((far_x[lane] - origin_x) * far_inverse_x, (far_y[lane] - origin_y) * far_inverse_y),
                smaller((far_z[lane] - origin_z) * far_inverse_z, t_max),
            );
            entries[lane] = t_near;
            hit_lanes |= u32::from(t_near <= t_far) << lane;
        }
        // Empty slots have empty boxes, but no box is worth testing there.
        (hit_lanes & u32::from(node.occupied), entries)
    }
}

/// The node test in AVX intrinsics. LLVM reduces the portable test's eight compares to a mask
/// with an `and` and a chain of six shuffles and `or`s, on the path from a node's load to the
/// next; here it is one `vmovmskps`.
#[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
impl NodeTest for Avx {
    #[inline(always)]
    fn child_hits(self, node: &WideNode, ray: &SlabRay, t_max: f32) -> (u32, [f32; 8]) {
        let [near_x, near_y, near_z] = ray.near_planes(node).map(|plane| pulp::cast::<_, __m256>(*plane));
        let [far_x, far_y, far_z] = ray.far_planes(node).map(|plane| pulp::cast::<_, __m256>(*plane));
        let [origin_x, origin_y, origin_z] = ray.origin.map(|value| self._mm256_set1_ps(value));
        let [inverse_x, inverse_y, inverse_z] = ray.inverse.map(|value| self._mm256_set1_ps(value));
        let [far_inverse_x, far_inverse_y, far_inverse_z] = ray.inverse_far.map(|value| self._mm256_set1_ps(value));
        let distance = |plane, origin, inverse| self._mm256_mul_ps(self._mm256_sub_ps(plane, origin), inverse);
        // `_mm256_max_ps(a, b)` is `larger(a, b)` lane by lane (b where either is NaN), and
        // `_mm256_min_ps` is `smaller`.
        let t_near = self._mm256_max_ps(
            self._mm256_max_ps(distance(near_x, origin_x, inverse_x), distance(near_y, origin_y, inverse_y)),
            self._mm256_max_ps(distance(near_z, origin_z, inverse_z), self._mm256_setzero_ps()),
        );
        let t_far = self._mm256_min_ps(
            self._mm256_min_ps(distance(far_x, origin_x, far_inverse_x), distance(far_y, origin_y, far_inverse_y)),
            self._mm256_min_ps(distance(far_z, origin_z, far_inverse_z), self._mm256_set1_ps(t_max * SLAB_WIDENING)),
        );
        let hit_lanes = self._mm256_movemask_ps(self._mm256_cmp_ps::<_CMP_LE_OQ>(t_near, t_far)) as u32;
        (hit_lanes & u32::from(node.occupied), pulp::cast(t_near))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::SampleStream;

    /// A coordinate in [-4, 4) on a grid of quarters.
    fn grid_coordinate(stream: &mut SampleStream) -> f32 {
        (stream.next_1d() * 32.0).floor() * 0.25 - 4.0
    }

    /// A node whose occupied slots hold random boxes around [-4, 4]^3 on a grid of quarters, so
    /// that ray origins (on the same grid) often lie exactly on a box's plane; some boxes are
    /// flat along an axis, and about one slot in five is empty.
    fn random_node(stream: &mut SampleStream) -> WideNode {
        let mut node = WideNode::EMPTY;
        let mut coordinate = || grid_coordinate(stream);
        for lane in 0..8 {
            if coordinate() < -3.2 {
                continue;
            }
            node.occupied |= 1 << lane;
            for axis in 0..3 {
                let (a, b) = (coordinate(), coordinate());
                node.bounds[0][axis][lane] = a.min(b);
                node.bounds[1][axis][lane] = a.max(b);
            }
        }
        node
    }

    /// A ray from a grid point, in a random direction; three in eight have a component +0 or -0
    /// (an inverse of the largest float), one of those three along an axis.
    fn random_ray(stream: &mut SampleStream, index: u64) -> RayQuery {
        let mut coordinate = || grid_coordinate(stream);
        let origin = Vec3::new(coordinate(), coordinate(), coordinate());
        let mut direction = Vec3::new(stream.next_1d(), stream.next_1d(), stream.next_1d()) - 0.5;
        match index % 8 {
            0 => direction.x = 0.0,
            1 => direction.y = -0.0,
            2 => direction = Vec3::new(0.0, -0.0, direction.z.signum()),
            _ => {}
        }
        let t_max = if index.is_multiple_of(3) { f32::INFINITY } else { 8.0 * stream.next_1d() };
        RayQuery { origin, direction, t_max }
    }

    #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
    #[test]
    fn the_avx_node_test_returns_what_the_portable_one_returns() {
        let avx = Avx::try_new().expect("this test compares the AVX node test with the portable one: it needs AVX");
        let (mut lanes_tested, mut lanes_hit) = (0u32, 0u32);
        for index in 0..50_000 {
            let mut stream = SampleStream::new(11, index, 0);
            let node = random_node(&mut stream);
            let mut query = random_ray(&mut stream, index);
            let ray = SlabRay::from(&query);
            if index % 5 == 4 {
                // A closest hit just before a box's entry, which only the widening keeps.
                let (lanes, entries) = PortableNodeTest.child_hits(&node, &ray, f32::INFINITY);
                if lanes != 0 && entries[lanes.trailing_zeros() as usize] > 0.0 {
                    query.t_max = f32::from_bits(entries[lanes.trailing_zeros() as usize].to_bits() - 1);
                }
            }
            let (portable_lanes, portable_entries) = PortableNodeTest.child_hits(&node, &ray, query.t_max);
            let (avx_lanes, avx_entries) = avx.child_hits(&node, &ray, query.t_max);
            assert_eq!(portable_lanes, avx_lanes, "node {node:?}, ray {query:?}");
            for lane in 0..8 {
                if avx_lanes & (1 << lane) != 0 {
                    assert_eq!(portable_entries[lane].to_bits(), avx_entries[lane].to_bits(), "lane {lane}");
                }
            }
            lanes_tested += node.occupied.count_ones();
            lanes_hit += avx_lanes.count_ones();
        }
        // Both outcomes must be common, or the comparison says little (about 27 000 of the
        // 320 000 boxes are hit).
        assert!(lanes_hit > 10_000 && lanes_tested - lanes_hit > 10_000, "{lanes_hit} of {lanes_tested} hit");
    }
}
