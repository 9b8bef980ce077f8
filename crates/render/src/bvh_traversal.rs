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
//! The node test is plain Rust over the eight children, laid out so that the compiler turns it
//! into eight-lane vector code (compares collected into a mask). `multiversion` compiles each
//! traversal for x86-64-v4 (AVX-512), x86-64-v3 (AVX2, FMA) and the baseline, and picks the best
//! the CPU has at run time, so one binary runs on every x86-64 and on other architectures (where
//! only the baseline is built). Every version visits a superset of the boxes a ray truly meets
//! and then runs the same watertight triangle test in the same order, so every version returns
//! the same hit.

use glam::Vec3;
use multiversion::multiversion;

use crate::offset::gamma;
use crate::triangle::{ShearedRay, TriangleHit, TriangleVertices};
use crate::wide_node::WideNode;

/// The factor that widens far slab distances, and the closest hit where it culls boxes, against
/// rounding. A distance (b - o) * (1 / d) takes three rounded operations, so the computed value
/// lies within gamma(3) of the true one, relative (pbrt-v4's bound, section 6.8.2): an entry is
/// at most (1 + g) times the true one, an exit at least (1 - g) times. With the factor
/// 1 + 4 g, (1 - g)(1 + 4 g)(1 - g) >= 1 + g covers the exit, the product by the factor itself,
/// and a box that the ray truly enters at or before its exit (or the closest hit) is never culled.
const SLAB_WIDENING: f32 = 1.0 + 4.0 * gamma(3);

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
struct SlabRay {
    origin: [f32; 3],
    /// 1 / d per axis; where that overflows (d is 0 or below about 3e-39), the largest float of
    /// d's sign, so that no slab distance is 0 * inf = NaN. Such an axis's distances then shrink
    /// toward 0, which can only drop a box whose plane lies within 1e-35 of the origin.
    inverse: [f32; 3],
    /// Where the inverse is negative, so that a box is entered through its largest coordinate
    /// (taken from the inverse, not from d < 0, so that a component -0 counts as negative on both
    /// sides: obvhs's ray disagreed there and missed every box).
    negative: [bool; 3],
    /// The end of the ray's interval (0, t_max).
    t_max: f32,
}

impl From<&RayQuery> for SlabRay {
    #[inline(always)]
    fn from(&RayQuery { origin, direction, t_max }: &RayQuery) -> Self {
        let inverse = direction.to_array().map(|component| {
            let inverse = 1.0 / component;
            if inverse.is_finite() {
                inverse
            } else {
                f32::MAX.copysign(inverse)
            }
        });
        Self { origin: origin.to_array(), inverse, negative: inverse.map(|inverse| inverse < 0.0), t_max }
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
    let (ray, sheared) = (&SlabRay::from(query), &ShearedRay::new(query.origin, query.direction));
    let mut t_max = ray.t_max;
    let mut closest = None;
    let mut pending = 0;
    let mut current = PendingChild::ROOT;
    loop {
        if current.triangles > 0 {
            let first = current.index as usize;
            for (slot, triangle) in triangles[first..first + current.triangles as usize].iter().enumerate() {
                if let Some(hit) = triangle.intersect(sheared, t_max) {
                    t_max = hit.t;
                    closest = Some((first + slot, hit));
                }
            }
        } else {
            let node = &nodes[current.index as usize];
            let (hit_lanes, t_entry) = child_hits(node, ray, t_max);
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
    let (ray, sheared) = (&SlabRay::from(query), &ShearedRay::new(query.origin, query.direction));
    let mut pending = 0;
    let mut current = 0;
    loop {
        let node = &nodes[current];
        let (hit_lanes, t_entry) = child_hits(node, ray, ray.t_max);
        let mut blocked = false;
        for_each_lane(hit_lanes & !u32::from(node.inner), |lane| {
            let first = node.child[lane] as usize;
            let slots = first..first + usize::from(node.triangles[lane]);
            blocked =
                blocked || triangles[slots].iter().any(|triangle| triangle.intersect(sheared, ray.t_max).is_some());
        });
        if blocked {
            return true;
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

/// Which children of `node` the ray meets in (0, `t_max`), as a mask of child slots, and where it
/// enters each child's box (both conservative: `SLAB_WIDENING`).
#[inline(always)]
fn child_hits(node: &WideNode, ray: &SlabRay, t_max: f32) -> (u32, [f32; 8]) {
    let near_far = |min: &'_ [f32; 8], max: &'_ [f32; 8], negative: bool| {
        if negative {
            (*max, *min)
        } else {
            (*min, *max)
        }
    };
    let (near_x, far_x) = near_far(&node.min_x, &node.max_x, ray.negative[0]);
    let (near_y, far_y) = near_far(&node.min_y, &node.max_y, ray.negative[1]);
    let (near_z, far_z) = near_far(&node.min_z, &node.max_z, ray.negative[2]);
    let [origin_x, origin_y, origin_z] = ray.origin;
    let [inverse_x, inverse_y, inverse_z] = ray.inverse;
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
            smaller((far_x[lane] - origin_x) * inverse_x, (far_y[lane] - origin_y) * inverse_y),
            smaller((far_z[lane] - origin_z) * inverse_z, t_max),
        ) * SLAB_WIDENING;
        entries[lane] = t_near;
        hit_lanes |= u32::from(t_near <= t_far) << lane;
    }
    // Empty slots have empty boxes, but no box is worth testing there.
    (hit_lanes & u32::from(node.occupied), entries)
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
