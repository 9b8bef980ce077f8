//! Closest-hit and occlusion traversal of obvhs's compressed wide BVH (Ylitie, Karras and Laine
//! 2017): obvhs builds the tree and defines the node layout; the traversal and the node test are
//! pathlab's own, compiled for the CPU it runs on.
//!
//! obvhs's own traversal (`traverse!` with `CwBvhNode::intersect_ray`, read in its source,
//! `cwbvh/simd.rs`, `cwbvh/node.rs`, `cwbvh/traverse_macro.rs`) is not used, for these reasons:
//! - its node test clips every child's interval at a fixed distance of 1e-4, so hits closer than
//!   that are lost whatever the scene's size; here the ray's own interval (0, t_max) is used;
//! - its slab distances are not widened for rounding, so a ray through the edge or corner of a
//!   child box can miss the box of the triangle it hits there (`tests/bvh_brute_force.rs` aims
//!   rays at such corners); here near and far distances are moved apart by a bound on their
//!   rounding error, in the spirit of pbrt-v4's conservative slab test (section 6.8.2 of the 4th
//!   edition), whose relative form assumes exact planes;
//! - its node test is written for SSE2, four lanes at a time, building floats from bytes one at
//!   a time;
//! - it orders children by the ray's octant and tests every pending node again, however far;
//!   here children are visited nearest entry first and a pending child beyond the closest hit
//!   is dropped unread;
//! - its stack holds 32 entries and overwrites the last when full; here it grows.
//!
//! The node test is plain Rust over the eight children, laid out so that the compiler turns it
//! into eight-lane vector code (bytes widened and converted in one step each, compares collected
//! into a mask). `multiversion` compiles each traversal for x86-64-v4 (AVX-512), x86-64-v3 (AVX2,
//! FMA) and the baseline, and picks the best the CPU has at run time, so one binary runs on every
//! x86-64 and on other architectures (where only the baseline is built). Every version visits a
//! superset of the boxes a ray truly meets and then runs the same watertight triangle test in the
//! same order, so every version returns the same hit.

use glam::Vec3A;
use multiversion::multiversion;
use obvhs::cwbvh::node::CwBvhNode;
use obvhs::cwbvh::CwBvh;
use obvhs::ray::Ray;

use crate::offset::gamma;
use crate::triangle::{ShearedRay, TriangleHit, TriangleVertices};

/// Relative rounding error of a slab distance as computed below, gamma(8) (pbrt-v4's gamma_n):
/// seven rounded operations lead to it (the inverse direction, p - o, two products by it, the
/// byte's product, the sum, the slack's own sum) and one more covers the slack's computation.
const SLAB_GAMMA: f32 = gamma(8);

/// One pending child on the traversal stack: where the ray enters its box, and what it is.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PendingChild {
    /// The ray's entry distance into the child's box (0 when it starts inside).
    t_entry: f32,
    /// An inner node's index in `CwBvh::nodes`, or a leaf's first slot in BVH order.
    index: u32,
    /// The leaf's number of triangles (1 to 3), or 0 for an inner node.
    triangles: u32,
}

/// The closest hit of `ray` in (0, `ray.tmax`) among `triangles` (in BVH slot order), as the slot
/// and the hit. `stack` is scratch space, cleared here.
///
/// Children are visited nearest entry first (their entry distances sorted per node, as Embree
/// does) and a pending child whose entry lies beyond the closest hit found so far is dropped
/// without loading it: obvhs's `traverse!` orders children by the ray's octant only and tests
/// every pending node again.
// The x86-64-v4 and -v3 levels spelled as features (the CPU names also enable `lahfsahf`,
// which stable Rust does not accept).
#[multiversion(targets(
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2+avx512f+avx512bw+avx512cd+avx512dq+avx512vl",
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2"
))]
pub(crate) fn closest_hit(
    cwbvh: &CwBvh,
    triangles: &[TriangleVertices],
    stack: &mut Vec<PendingChild>,
    ray: &Ray,
    sheared: &ShearedRay,
) -> Option<(usize, TriangleHit)> {
    let negative = negative_axes(ray);
    let mut t_max = ray.tmax;
    let mut closest = None;
    stack.clear();
    stack.push(PendingChild { t_entry: 0.0, index: 0, triangles: 0 });
    while let Some(pending) = stack.pop() {
        if pending.t_entry > t_max {
            continue;
        }
        if pending.triangles > 0 {
            let first = pending.index as usize;
            for (slot, triangle) in triangles[first..first + pending.triangles as usize].iter().enumerate() {
                if let Some(hit) = triangle.intersect(sheared, t_max) {
                    t_max = hit.t;
                    closest = Some((first + slot, hit));
                }
            }
            continue;
        }
        let node = &cwbvh.nodes[pending.index as usize];
        let (hit_lanes, t_entry) = child_hits(node, ray, negative, t_max);
        push_nearest_last(stack, node, hit_lanes, &t_entry);
    }
    closest
}

/// True when any of `triangles` is hit in (0, `ray.tmax`); traversal stops at the first hit.
/// `stack` is scratch space, cleared here. A node's leaf triangles are tested as soon as the node
/// is, before any inner child: a large occluder near the root (a wall) then ends the query
/// early, where visiting leaves in entry order along with inner nodes cost four times the
/// instructions on camera rays through a 100k-triangle mesh.
#[multiversion(targets(
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2+avx512f+avx512bw+avx512cd+avx512dq+avx512vl",
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2"
))]
pub(crate) fn occluded(
    cwbvh: &CwBvh,
    triangles: &[TriangleVertices],
    stack: &mut Vec<PendingChild>,
    ray: &Ray,
    sheared: &ShearedRay,
) -> bool {
    let negative = negative_axes(ray);
    stack.clear();
    stack.push(PendingChild { t_entry: 0.0, index: 0, triangles: 0 });
    while let Some(pending) = stack.pop() {
        let node = &cwbvh.nodes[pending.index as usize];
        let (hit_lanes, t_entry) = child_hits(node, ray, negative, ray.tmax);
        let mut blocked = false;
        for_each_lane(hit_lanes & !u32::from(node.imask), |lane| {
            let (first, count) = node.child_primitives(lane);
            let slots = first as usize..(first + count) as usize;
            blocked =
                blocked || triangles[slots].iter().any(|triangle| triangle.intersect(sheared, ray.tmax).is_some());
        });
        if blocked {
            return true;
        }
        push_nearest_last(stack, node, hit_lanes & u32::from(node.imask), &t_entry);
    }
    false
}

/// Pushes the children of `node` in `hit_lanes`, farthest entry first, so that the nearest is
/// popped next (an insertion sort: at most eight).
#[inline(always)]
fn push_nearest_last(stack: &mut Vec<PendingChild>, node: &CwBvhNode, hit_lanes: u32, t_entry: &[f32; 8]) {
    let first_new = stack.len();
    for_each_lane(hit_lanes, |lane| {
        let child = pending_child(node, lane, t_entry[lane]);
        let mut position = stack.len();
        stack.push(child);
        while position > first_new && stack[position - 1].t_entry < child.t_entry {
            stack[position] = stack[position - 1];
            position -= 1;
        }
        stack[position] = child;
    });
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

/// Child slot `lane` of `node` as a stack entry (obvhs's own decoding of `child_meta`).
#[inline(always)]
fn pending_child(node: &CwBvhNode, lane: usize, t_entry: f32) -> PendingChild {
    if node.imask & (1 << lane) != 0 {
        PendingChild { t_entry, index: node.child_node_index(lane), triangles: 0 }
    } else {
        let (first, count) = node.child_primitives(lane);
        PendingChild { t_entry, index: first, triangles: count }
    }
}

/// Which axes the ray travels down, as obvhs's octant takes them (`d < 0`).
#[inline(always)]
fn negative_axes(ray: &Ray) -> [bool; 3] {
    [ray.direction.x < 0.0, ray.direction.y < 0.0, ray.direction.z < 0.0]
}

/// Which children of `node` the ray meets in (0, `t_max`), as a mask of child slots, and where it
/// enters each child's box.
#[inline(always)]
fn child_hits(node: &CwBvhNode, ray: &Ray, negative: [bool; 3], t_max: f32) -> (u32, [f32; 8]) {
    // Child bounds are bytes on a grid of origin p and power-of-two spacing: the ray is moved to
    // the grid once, so each slab distance is one multiply-add per byte.
    let scale = node.compute_extent() * ray.inv_direction;
    let offset = (Vec3A::from(node.p) - ray.origin) * ray.inv_direction;
    // Each distance is byte * scale + offset with |byte| <= 255: its rounding error is at most
    // gamma(8) (255 |scale| + |offset|) on that axis, and near and far distances are moved apart
    // by that much, so a ray meeting a child box exactly at an edge or corner (where two axes'
    // distances are equal) still enters it. The error is absolute, not relative to t: offset and
    // byte * scale can nearly cancel, and pbrt's relative 1 + 2 gamma(3) on t_far assumes the
    // planes are exact, which quantised planes p + q e are not.
    let slack = (scale.abs() * 255.0 + offset.abs()) * SLAB_GAMMA;
    let (offset_near, offset_far) = (offset - slack, offset + slack);
    let near_far = |min: &[u8; 8], max: &[u8; 8], negative: bool| if negative { (*max, *min) } else { (*min, *max) };
    let (near_x, far_x) = near_far(&node.child_min_x, &node.child_max_x, negative[0]);
    let (near_y, far_y) = near_far(&node.child_min_y, &node.child_max_y, negative[1]);
    let (near_z, far_z) = near_far(&node.child_min_z, &node.child_max_z, negative[2]);
    // One loop over the eight children with every operand a plain array element, which the
    // compiler turns into eight-lane code (`[u8; 8]::map` per axis was not vectorised).
    let mut hit_lanes = 0u32;
    let mut entries = [0.0; 8];
    for lane in 0..8 {
        let slab = |byte: u8, scale: f32, offset: f32| f32::from(byte) * scale + offset;
        let t_near = larger(
            larger(slab(near_x[lane], scale.x, offset_near.x), slab(near_y[lane], scale.y, offset_near.y)),
            larger(slab(near_z[lane], scale.z, offset_near.z), 0.0),
        );
        let t_far = smaller(
            smaller(slab(far_x[lane], scale.x, offset_far.x), slab(far_y[lane], scale.y, offset_far.y)),
            smaller(slab(far_z[lane], scale.z, offset_far.z), t_max),
        );
        entries[lane] = t_near;
        hit_lanes |= u32::from(t_near <= t_far) << lane;
    }
    // Empty slots (meta 0) have no box worth the name.
    (hit_lanes & occupied_lanes(u64::from_le_bytes(node.child_meta)), entries)
}

/// Bit i set where byte i of `meta` is not zero: the high bit of each byte after adding 0x7f to
/// its low seven bits (or its own high bit), then gathered into the top byte by one multiply
/// (bit 8i lands on bit 56 + i; the other products fall outside it).
#[inline(always)]
fn occupied_lanes(meta: u64) -> u32 {
    const LOW_SEVEN: u64 = 0x7f7f_7f7f_7f7f_7f7f;
    let high_bits = (((meta & LOW_SEVEN) + LOW_SEVEN) | meta) & !LOW_SEVEN;
    ((high_bits >> 7).wrapping_mul(0x0102_0408_1020_4080) >> 56) as u32
}

/// `a` if it is larger, else `b`: one `max` instruction (`f32::max` also orders NaN, which costs
/// a blend; a NaN slab distance here only comes from a NaN ray, which the renderer never traces).
#[inline(always)]
fn larger(a: f32, b: f32) -> f32 {
    if a > b {
        a
    } else {
        b
    }
}

/// `a` if it is smaller, else `b`.
#[inline(always)]
fn smaller(a: f32, b: f32) -> f32 {
    if a < b {
        a
    } else {
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn occupied_lanes_marks_exactly_the_nonzero_bytes() {
        for pattern in 0u32..256 {
            for value in [1u8, 0x80, 0xff, 0x21, 0x7f] {
                let bytes: [u8; 8] = std::array::from_fn(|lane| if pattern & (1 << lane) != 0 { value } else { 0 });
                assert_eq!(occupied_lanes(u64::from_le_bytes(bytes)), pattern, "{bytes:?}");
            }
        }
    }
}
