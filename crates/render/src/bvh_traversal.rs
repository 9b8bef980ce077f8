//! Closest-hit and occlusion traversal of obvhs's compressed wide BVH (Ylitie, Karras and Laine
//! 2017) with pathlab's own node test, compiled for the CPU it runs on.
//!
//! obvhs's `traverse!` macro walks the tree and takes the node test as an expression; this file
//! supplies that test instead of obvhs's `CwBvhNode::intersect_ray`, for three reasons found in
//! its source (`cwbvh/simd.rs`, `cwbvh/node.rs`):
//! - it clips every child's interval at a fixed distance of 1e-4, so hits closer than that are
//!   lost whatever the scene's size; here the ray's own interval (0, t_max) is used;
//! - its slab distances are not widened for rounding, so a ray through the edge or corner of a
//!   child box can miss the box of the triangle it hits there (`tests/bvh_brute_force.rs` aims
//!   rays at such corners); here near and far distances are moved apart by a bound on their
//!   rounding error, in the spirit of pbrt-v4's conservative slab test (section 6.8.2 of the 4th
//!   edition), whose relative form assumes exact planes;
//! - it is written for SSE2 four lanes at a time, building floats from bytes one at a time.
//!
//! The test below is plain Rust over the eight children, laid out so that the compiler turns it
//! into eight-lane vector code (bytes widened and converted in one step each, compares collected
//! into a mask). `multiversion` compiles each traversal for x86-64-v4 (AVX-512), x86-64-v3 (AVX2,
//! FMA) and the baseline, and picks the best the CPU has at run time, so one binary runs on every
//! x86-64 and on other architectures (where only the baseline is built). Every version visits a
//! superset of the boxes a ray truly meets and then runs the same watertight triangle test, so
//! every version returns the same hit.

use glam::{UVec2, Vec3A};
use multiversion::multiversion;
use obvhs::cwbvh::node::CwBvhNode;
use obvhs::cwbvh::{CwBvh, Traversal};
use obvhs::ray::Ray;

use crate::triangle::{ShearedRay, TriangleHit, TriangleVertices};

/// Relative rounding error of a slab distance as computed below, gamma(8) = 8 u / (1 - 8 u) with
/// u = 2^-24 (Higham's gamma_n, as pbrt-v4 uses it): seven rounded operations lead to it (the
/// inverse direction, p - o, two products by it, the byte's product, the sum, the slack's own sum)
/// and one more covers the slack's computation.
const SLAB_GAMMA: f32 = 8.0 * (f32::EPSILON * 0.5) / (1.0 - 8.0 * (f32::EPSILON * 0.5));

/// The closest hit of `ray` in (0, `ray.tmax`) among `triangles` (in BVH slot order), as the slot
/// and the hit. `state` must have been reset for the ray's direction.
// The x86-64-v4 and -v3 levels spelled as features (the CPU names also enable `lahfsahf`,
// which stable Rust does not accept).
#[multiversion(targets(
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2+avx512f+avx512bw+avx512cd+avx512dq+avx512vl",
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2"
))]
pub(crate) fn closest_hit(
    cwbvh: &CwBvh,
    triangles: &[TriangleVertices],
    state: &mut Traversal,
    ray: &Ray,
    sheared: &ShearedRay,
) -> Option<(usize, TriangleHit)> {
    let mut t_max = ray.tmax;
    let negative = negative_axes(ray);
    let mut closest = None;
    let mut node;
    obvhs::traverse!(cwbvh, node, *state, child_hit_mask(node, ray, negative, t_max, state.oct_inv4), {
        let slot = state.primitive_id as usize;
        if let Some(hit) = triangles[slot].intersect(sheared, t_max) {
            t_max = hit.t;
            closest = Some((slot, hit));
        }
    });
    closest
}

/// True when any of `triangles` is hit in (0, `ray.tmax`); traversal stops at the first hit.
/// `state` must have been reset for the ray's direction.
// The x86-64-v4 and -v3 levels spelled as features (the CPU names also enable `lahfsahf`,
// which stable Rust does not accept).
#[multiversion(targets(
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2+avx512f+avx512bw+avx512cd+avx512dq+avx512vl",
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2"
))]
pub(crate) fn occluded(
    cwbvh: &CwBvh,
    triangles: &[TriangleVertices],
    state: &mut Traversal,
    ray: &Ray,
    sheared: &ShearedRay,
) -> bool {
    let negative = negative_axes(ray);
    let mut node;
    // The macro's primitive block sits in an inner loop: leave the whole traversal.
    'traversal: {
        obvhs::traverse!(cwbvh, node, *state, child_hit_mask(node, ray, negative, ray.tmax, state.oct_inv4), {
            if triangles[state.primitive_id as usize].intersect(sheared, ray.tmax).is_some() {
                break 'traversal true;
            }
        });
        false
    }
}

/// Which axes the ray travels down, as obvhs's octant takes them (`d < 0`).
#[inline(always)]
fn negative_axes(ray: &Ray) -> [bool; 3] {
    [ray.direction.x < 0.0, ray.direction.y < 0.0, ray.direction.z < 0.0]
}

/// The node's hit mask in the encoding `traverse!` expects: for each child box the ray meets in
/// (0, `t_max`), an inner child sets its bit in the high byte (in the ray octant's order) and a
/// leaf sets its triangles' bits in the low 24.
#[inline(always)]
fn child_hit_mask(node: &CwBvhNode, ray: &Ray, negative: [bool; 3], t_max: f32, oct_inv4: u32) -> u32 {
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
        hit_lanes |= u32::from(t_near <= t_far) << lane;
    }
    spread_hits(node, hit_lanes, oct_inv4)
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

/// Turns the mask of children hit (bit i for child slot i) into `traverse!`'s hit mask, with
/// obvhs's per-child bits and positions (`CwBvhNode::get_child_and_index_bits`).
#[inline(always)]
fn spread_hits(node: &CwBvhNode, hit_lanes: u32, oct_inv4: u32) -> u32 {
    let (child_bits8, bit_index8) = node.get_child_and_index_bits(oct_inv4);
    // Over the children hit only (a ray meets two or three of eight on average): a loop over all
    // eight lanes cost more than the slab test itself.
    let mut remaining = hit_lanes;
    let mut hit_mask = 0;
    while remaining != 0 {
        let lane = remaining.trailing_zeros();
        remaining &= remaining - 1;
        let child_bits = (child_bits8 >> (8 * lane)) as u32 & 0xff;
        let bit_index = (bit_index8 >> (8 * lane)) as u32 & 0x1f;
        hit_mask |= child_bits << bit_index;
    }
    hit_mask
}
