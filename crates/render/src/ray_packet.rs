//! Packets of rays tested together against the triangles of a small scene, SIMD across rays,
//! as Embree's packet kernels test sixteen rays at once.
//!
//! One ray's traversal of a small tree spends most of its time choosing where to go next; a
//! packet's lanes instead run the watertight test (edge functions, their signs, the determinant
//! and the distance) for sixteen rays at once against each triangle in turn, and every hit is
//! the one the scalar test, [`TriangleVertices::intersect`], would report:
//! - First the packet tests the box of every leaf of the tree in its lanes, with the tree's own
//!   conservative slab test and each ray's t_max, and then tests only the triangles of leaves
//!   that some ray meets, and only in the lanes of those rays. A ray misses most leaves of a
//!   room: it starts on one wall and leaves the others behind it. The triangles the box of their
//!   leaf excludes are ones the tree would not test either, so a lane's answer is the tree's.
//!   All boxes are tested before any triangle, and the triangles left gathered without a
//!   branch: the boxes then wait for no triangle's result, and no mispredicted branch per leaf
//!   costs what skipping it saves.
//! - The lanes compute the scalar test's operations in the scalar test's order, so their edge
//!   functions and distance are bit for bit the scalar ones.
//! - Most lanes the lanes decide alone: where no edge function is zero and the distance is clear
//!   of the scalar test's rounding bound near zero, the scalar test accepts exactly when the
//!   signs agree, the determinant is non-zero and the distance lies in range. Such a lane keeps
//!   its hit by selects, with no branch. The others (an edge function of exactly zero, which the
//!   scalar test redoes in f64, or a distance that f64 must tell from zero) run the scalar test.
//!   So the scalar test, which costs more than the lanes' whole filter and sits behind a
//!   branch taken at random, runs only for the rare lanes the filter cannot decide.
//! - A ray's triangles are visited in slot order (the tree's leaf order) with a shrinking bound.
//!   The scalar test accepts a hit exactly when its reported distance is below the bound (it
//!   reports the f32 distance even where f64 proves the hit in front), so the closest hit is
//!   the one of least distance and, of two at exactly that distance, the lower slot: the tree's
//!   rule, whatever order either meets them in.
//! - The hit's barycentrics are the scalar test's: its edge functions times the inverse of
//!   their sum, computed once for the closest.
//! - Occlusion needs any hit at all, which no order changes.
//!
//! The lanes are plain loops over arrays, which the compiler turns into vector code for the
//! CPU's features (`multiversion`, as the traversal); no `unsafe` and no intrinsics.

use multiversion::multiversion;

use crate::bvh_traversal::{RayQuery, SlabRay, SLAB_WIDENING};
use crate::triangle::{dominant_axis, larger, shear, smaller, ShearedRay, TriangleHit, TriangleVertices};
use crate::wide_node::WideNode;

/// Rays per packet: one AVX-512 register of floats, two of AVX.
pub(crate) const PACKET_LANES: usize = 16;

/// True when this CPU runs a packet's lanes in one register (AVX-512, the features of the
/// kernels' first version below). With AVX2 each lane step takes two registers and the packets
/// need more instructions than the tree (148 M against 117 M on the Cornell box, counted under
/// Valgrind, which runs the AVX2 versions): the tree is kept there.
pub(crate) fn packets_pay() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512bw")
            && std::arch::is_x86_feature_detected!("avx512cd")
            && std::arch::is_x86_feature_detected!("avx512dq")
            && std::arch::is_x86_feature_detected!("avx512vl")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Scenes of at most this many triangles are tested by packets rather than by the tree. A
/// packet's cost grows with the triangles and the tree's with their logarithm: on a Zen 5 with
/// AVX-512, packets rendered the 36-triangle Cornell box 1.41 times as fast as the tree, a
/// 120-triangle mesh 1.03 times, and a 204-triangle one 0.61 to 0.74 times
/// (`docs/performance.md`).
pub(crate) const PACKET_SCENE_TRIANGLES: usize = 128;

/// What a packet's closest-hit query found for one ray: the slot of the closest triangle and
/// where it is hit, or `None`.
pub(crate) type PacketHit = Option<(usize, TriangleHit)>;

/// Sixteen rays coordinate by coordinate, as the wavefront's lane stages compute them: a packet's
/// queries without a copy into records and back into lanes.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct RayLanes {
    /// The rays' origins.
    pub(crate) origin: [[f32; PACKET_LANES]; 3],
    /// Their unit directions.
    pub(crate) direction: [[f32; PACKET_LANES]; 3],
    /// How far each is tested.
    pub(crate) t_max: [f32; PACKET_LANES],
}

impl RayLanes {
    /// The rays of `queries` (at most [`PACKET_LANES`]) in their lanes, the lanes after them
    /// left at zero.
    #[cfg(test)]
    #[must_use]
    pub(crate) fn of(queries: &[RayQuery]) -> Self {
        let mut rays = Self::default();
        for (lane, query) in queries.iter().enumerate() {
            rays.set(lane, query.origin, query.direction, query.t_max);
        }
        rays
    }

    /// Puts the ray from `origin` along `direction` up to `t_max` in lane `lane`.
    #[inline(always)]
    pub(crate) fn set(&mut self, lane: usize, origin: glam::Vec3, direction: glam::Vec3, t_max: f32) {
        for axis in 0..3 {
            self.origin[axis][lane] = origin[axis];
            self.direction[axis][lane] = direction[axis];
        }
        self.t_max[lane] = t_max;
    }

    /// The query of lane `lane`.
    #[inline(always)]
    pub(crate) fn query(&self, lane: usize) -> RayQuery {
        let vector = |lanes: &[[f32; PACKET_LANES]; 3]| glam::Vec3::new(lanes[0][lane], lanes[1][lane], lanes[2][lane]);
        RayQuery { origin: vector(&self.origin), direction: vector(&self.direction), t_max: self.t_max[lane] }
    }
}

/// The tree's leaves as the packets read them: the box of each leaf, and which leaf holds each
/// slot. A packet tests a triangle only in the lanes whose rays meet its leaf's box, and skips it
/// where none does.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct PacketLeaves {
    /// Each leaf's box: `[0]` the smallest coordinates of its triangles, `[1]` the largest.
    boxes: Vec<[[f32; 3]; 2]>,
    /// The index in `boxes` of the leaf of each slot (a scene of packets has at most
    /// [`PACKET_SCENE_TRIANGLES`] triangles, so as many leaves).
    leaf_of_slot: Vec<u8>,
}

impl PacketLeaves {
    /// The leaves of the tree `nodes` (the root first) over `slots` triangles, in slot order; at
    /// most [`PACKET_SCENE_TRIANGLES`] slots.
    pub(crate) fn new(nodes: &[WideNode], slots: usize) -> Self {
        debug_assert!(slots <= PACKET_SCENE_TRIANGLES);
        let mut leaves = Vec::new();
        let mut unvisited = if nodes.is_empty() { Vec::new() } else { vec![0] };
        while let Some(index) = unvisited.pop() {
            let node: &WideNode = &nodes[index];
            for lane in (0..8).filter(|lane| node.occupied & (1 << lane) != 0) {
                if node.inner & (1 << lane) != 0 {
                    unvisited.push(node.child[lane] as usize);
                } else {
                    let corner = |side: usize| [0, 1, 2].map(|axis| node.bounds[side][axis][lane]);
                    let first = node.child[lane] as usize;
                    leaves.push(([corner(0), corner(1)], first..first + usize::from(node.triangles[lane])));
                }
            }
        }
        leaves.sort_unstable_by_key(|(_, slots)| slots.start);
        let mut leaf_of_slot = vec![0; slots];
        for (leaf, (_, leaf_slots)) in leaves.iter().enumerate() {
            leaf_of_slot[leaf_slots.clone()].fill(leaf as u8);
        }
        Self { boxes: leaves.into_iter().map(|(bounds, _)| bounds).collect(), leaf_of_slot }
    }

    /// True when these are the leaves of a tree over `slots` triangles.
    pub(crate) fn covers(&self, slots: usize) -> bool {
        self.leaf_of_slot.len() == slots
    }

    /// Bytes held by the boxes and the slots' leaves.
    pub(crate) fn memory_bytes(&self) -> usize {
        self.boxes.len() * std::mem::size_of::<[[f32; 3]; 2]>() + self.leaf_of_slot.len()
    }
}

/// The rays of one packet as lanes: origin, axes and shear of each ray's watertight test, and
/// each ray's slab test (the tree's, [`SlabRay`]).
struct Lanes {
    /// The origin along the axes that each ray's shear maps to x, y and z.
    origin: [[f32; PACKET_LANES]; 3],
    /// The shear factors of each ray (`ShearedRay::shear`).
    shear: [[f32; PACKET_LANES]; 3],
    /// Each ray's dominant axis (`ShearedRay::axes`'s last).
    axis_z: [u8; PACKET_LANES],
    /// Each ray's origin, along the scene's axes, for the slab test.
    slab_origin: [[f32; PACKET_LANES]; 3],
    /// Each ray's inverse direction (`SlabRay::inverse`).
    inverse: [[f32; PACKET_LANES]; 3],
    /// The same widened for exits (`SlabRay::inverse_far`).
    inverse_far: [[f32; PACKET_LANES]; 3],
    /// Where each inverse is negative (`SlabRay::negative`).
    negative: [[bool; PACKET_LANES]; 3],
}

impl Lanes {
    /// The lanes of `queries` (at most [`PACKET_LANES`]); unused lanes copy the last ray.
    #[cfg(test)]
    #[inline(always)]
    fn new(queries: &[RayQuery]) -> Self {
        let padded: Vec<RayQuery> = (0..PACKET_LANES).map(|lane| queries[lane.min(queries.len() - 1)]).collect();
        Self::of(&RayLanes::of(&padded))
    }

    /// The lanes of the rays `rays`, every lane. Each lane computes what [`ShearedRay::new`]
    /// computes, with its functions, so that [`Self::sheared_ray`] is that ray bit for bit; in
    /// lanes, its three divisions per ray are one pass for the packet.
    #[inline(always)]
    fn of(rays: &RayLanes) -> Self {
        let (origin, direction) = (&rays.origin, &rays.direction);
        let mut lanes = Self {
            origin: [[0.0; PACKET_LANES]; 3],
            shear: [[0.0; PACKET_LANES]; 3],
            axis_z: [2; PACKET_LANES],
            slab_origin: *origin,
            inverse: [[0.0; PACKET_LANES]; 3],
            inverse_far: [[0.0; PACKET_LANES]; 3],
            negative: [[false; PACKET_LANES]; 3],
        };
        for lane in 0..PACKET_LANES {
            let slab = SlabRay::from(&rays.query(lane));
            for axis in 0..3 {
                lanes.inverse[axis][lane] = slab.inverse[axis];
                lanes.inverse_far[axis][lane] = slab.inverse_far[axis];
                lanes.negative[axis][lane] = slab.negative[axis];
            }
        }
        for lane in 0..PACKET_LANES {
            let components =
                |vectors: &[[f32; PACKET_LANES]; 3]| [vectors[0][lane], vectors[1][lane], vectors[2][lane]];
            let axis_z = dominant_axis(components(direction));
            let along = along_axes(axis_z);
            let origin = along(components(origin));
            for (coordinates, value) in lanes.origin.iter_mut().zip(origin) {
                coordinates[lane] = value;
            }
            for (factors, value) in lanes.shear.iter_mut().zip(shear(along(components(direction)))) {
                factors[lane] = value;
            }
            lanes.axis_z[lane] = axis_z;
        }
        lanes
    }

    /// The lanes whose rays meet `leaf`'s box before their `bound`: the tree's node test
    /// (`PortableNodeTest` of `bvh_traversal.rs`), its operations in its order, so that a lane
    /// keeps the leaf exactly where the tree would keep it with the same bound.
    #[inline(always)]
    fn in_box(&self, leaf_box: &[[f32; 3]; 2], bound: &[f32; PACKET_LANES]) -> [bool; PACKET_LANES] {
        let mut in_box = [false; PACKET_LANES];
        for (lane, inside) in in_box.iter_mut().enumerate() {
            let distance = |axis: usize, exit: bool| {
                // A ray enters through the largest coordinate along an axis it travels down. A
                // select, where indexing the bounds by the sign would compile to a gather.
                let (low, high) = (leaf_box[0][axis], leaf_box[1][axis]);
                let plane = if self.negative[axis][lane] != exit { high } else { low };
                let inverse = if exit { self.inverse_far[axis][lane] } else { self.inverse[axis][lane] };
                (plane - self.slab_origin[axis][lane]) * inverse
            };
            let t_near = larger(larger(distance(0, false), distance(1, false)), larger(distance(2, false), 0.0));
            let t_far = smaller(
                smaller(distance(0, true), distance(1, true)),
                smaller(distance(2, true), bound[lane] * SLAB_WIDENING),
            );
            *inside = t_near <= t_far;
        }
        in_box
    }

    /// The slots whose leaf's box some used lane meets before its `bound` ([`Self::in_box`]),
    /// in slot order, each with the bits of those lanes. Computed for every box before any
    /// triangle is tested, so that the boxes depend on nothing the triangle tests write, and
    /// gathered without a branch: a leaf skipped by a branch of its own mispredicted about as
    /// often as it saved a test.
    #[inline(always)]
    fn triangles_to_test(&self, leaves: &PacketLeaves, bound: &[f32; PACKET_LANES], used: u32) -> TrianglesToTest {
        let mut boxes_met = [0u16; PACKET_SCENE_TRIANGLES];
        for (bits, leaf_box) in boxes_met.iter_mut().zip(&leaves.boxes) {
            *bits = (lane_bits_without_branch(&self.in_box(leaf_box, bound)) & used) as u16;
        }
        let mut to_test =
            TrianglesToTest { slots: [0; PACKET_SCENE_TRIANGLES], lanes: [0; PACKET_SCENE_TRIANGLES], count: 0 };
        for (slot, &leaf) in leaves.leaf_of_slot.iter().enumerate() {
            let lanes = boxes_met[usize::from(leaf)];
            // Written in any case, kept only where some lane meets the box.
            to_test.slots[to_test.count] = slot as u8;
            to_test.lanes[to_test.count] = lanes;
            to_test.count += usize::from(lanes != 0);
        }
        to_test
    }

    /// Lane `lane`'s ray for the scalar test; `query` is the lane's own.
    #[inline(always)]
    fn sheared_ray(&self, lane: usize, query: &RayQuery) -> ShearedRay {
        let shear = [self.shear[0][lane], self.shear[1][lane], self.shear[2][lane]];
        ShearedRay::from_parts(query.origin, self.axis_z[lane], shear)
    }

    /// Lane `lane`'s sheared vertices (x, y and the scaled z of each) and its edge functions
    /// u, v, w for `triangle`: the scalar test's own operations, in its order, so bit for bit
    /// its values.
    #[inline(always)]
    fn edge_functions(&self, lane: usize, triangle: &TriangleVertices) -> ([[f32; 3]; 3], [f32; 3]) {
        let along = |vertex: glam::Vec3| along_axes(self.axis_z[lane])(vertex.to_array());
        let relative = |vertex: glam::Vec3| {
            let [x, y, z] = along(vertex);
            [x - self.origin[0][lane], y - self.origin[1][lane], z - self.origin[2][lane]]
        };
        let (shear_x, shear_y, shear_z) = (self.shear[0][lane], self.shear[1][lane], self.shear[2][lane]);
        let sheared = |vertex: glam::Vec3| {
            let [x, y, z] = relative(vertex);
            [x - shear_x * z, y - shear_y * z, shear_z * z]
        };
        let [a, b, c] = triangle.0.map(sheared);
        let u = c[0] * b[1] - c[1] * b[0];
        let v = a[0] * c[1] - a[1] * c[0];
        let w = b[0] * a[1] - b[1] * a[0];
        ([a, b, c], [u, v, w])
    }

    /// What the filter knows of `triangle` in every lane, for distances below `bound` (the
    /// scalar test's `t_max` is `limit`, the next float above it where ties are sought).
    ///
    /// A lane is decided when no edge function is zero (the scalar test would redo them in
    /// f64) and its distance is clear of the scalar test's rounding bound on t, where f64
    /// decides. Its u, v, w and t are then the scalar test's, bit for bit, and the scalar test
    /// would accept exactly where the filter does. The bound used here is coarser than the
    /// scalar test's and never below it: with M the largest sheared coordinate, the edge
    /// functions are at most 2 M^2, and the terms of pbrt's bound (4th ed., section 6.8.7) sum to
    /// at most 168 eps M^3 / |determinant|; the filter takes 256 eps, which also covers its own
    /// rounding. For M below 2^-30 the cube could lose that margin to underflow, so such lanes
    /// are left to the scalar test.
    #[inline(always)]
    fn test(
        &self,
        triangle: &TriangleVertices,
        in_box: &[bool; PACKET_LANES],
        bound: &[f32; PACKET_LANES],
        limit: &[f32; PACKET_LANES],
    ) -> TriangleVerdict {
        let mut verdict = TriangleVerdict {
            accepted: [false; PACKET_LANES],
            undecided: [false; PACKET_LANES],
            edge_functions: [[0.0; PACKET_LANES]; 3],
            determinant: [0.0; PACKET_LANES],
            distance: [0.0; PACKET_LANES],
        };
        for lane in 0..PACKET_LANES {
            let test = self.lane_test(lane, triangle);
            let decided = !test.any_zero & test.clear_of_zero;
            verdict.accepted[lane] = in_box[lane] & decided & test.hits & (test.distance < bound[lane]);
            verdict.undecided[lane] =
                in_box[lane] & (test.any_zero | (!decided & test.hits & (test.distance < limit[lane])));
            for (functions, value) in verdict.edge_functions.iter_mut().zip(test.edge_functions) {
                functions[lane] = value;
            }
            verdict.determinant[lane] = test.determinant;
            verdict.distance[lane] = test.distance;
        }
        verdict
    }

    /// The lanes (bits) where the scalar test could accept a distance below `limit`: the part
    /// of [`Self::test`] that needs no bound on the rounding, cheaper for queries that mostly
    /// meet nothing (occlusion), where the rest is asked only when some lane passes.
    #[inline(always)]
    fn may_hit(&self, triangle: &TriangleVertices, in_box: &[bool; PACKET_LANES], limit: &[f32; PACKET_LANES]) -> u32 {
        // A plain loop: `array::from_fn` is not inlined, and stays compiled for the baseline.
        let mut may_hit = [false; PACKET_LANES];
        for (lane, passes) in may_hit.iter_mut().enumerate() {
            let test = self.lane_test(lane, triangle);
            *passes = in_box[lane] & (test.any_zero | (test.hits & (test.distance < limit[lane])));
        }
        lane_bits(&may_hit)
    }

    /// One lane's part of [`Self::test`]; what a caller does not use, the compiler leaves out.
    #[inline(always)]
    fn lane_test(&self, lane: usize, triangle: &TriangleVertices) -> LaneTest {
        const BOUND_FACTOR: f32 = 256.0 * (f32::EPSILON * 0.5);
        const SMALLEST_SCALE: f32 = 1.0 / (1u64 << 30) as f32;
        let ([a, b, c], [u, v, w]) = self.edge_functions(lane, triangle);
        let outside = (smaller(smaller(u, v), w) < 0.0) & (larger(larger(u, v), w) > 0.0);
        let determinant = u + v + w;
        let distance = (u * a[2] + v * b[2] + w * c[2]) / determinant;
        let scale = [a, b, c].iter().flatten().fold(0.0, |largest: f32, coordinate| larger(largest, coordinate.abs()));
        LaneTest {
            any_zero: (u == 0.0) | (v == 0.0) | (w == 0.0),
            hits: !outside & (determinant != 0.0) & (distance > 0.0),
            clear_of_zero: (scale >= SMALLEST_SCALE)
                & (distance * determinant.abs() > BOUND_FACTOR * scale * scale * scale),
            edge_functions: [u, v, w],
            determinant,
            distance,
        }
    }

    /// Each lane's distance to `triangle` in f32, as the scalar test divides it.
    #[cfg(test)]
    fn distances(&self, triangle: &TriangleVertices) -> [f32; PACKET_LANES] {
        std::array::from_fn(|lane| self.lane_test(lane, triangle).distance)
    }
}

/// The triangles a packet tests ([`Lanes::triangles_to_test`]).
struct TrianglesToTest {
    /// Their slots, in slot order.
    slots: [u8; PACKET_SCENE_TRIANGLES],
    /// The bits of the lanes that test each.
    lanes: [u16; PACKET_SCENE_TRIANGLES],
    /// How many there are.
    count: usize,
}

/// One lane's watertight test of one triangle, in f32 ([`Lanes::lane_test`]).
struct LaneTest {
    /// Some edge function is exactly zero: the scalar test redoes them in f64.
    any_zero: bool,
    /// The signs agree, the determinant is non-zero and the distance positive.
    hits: bool,
    /// The distance is clear of the scalar test's bound on its rounding ([`Lanes::test`]).
    clear_of_zero: bool,
    /// u, v and w.
    edge_functions: [f32; 3],
    /// Their sum.
    determinant: f32,
    /// The scaled distance over the determinant.
    distance: f32,
}

/// The filter's answer for one triangle, lane by lane ([`Lanes::test`]).
struct TriangleVerdict {
    /// Lanes where the scalar test would accept a distance below the bound, and that
    /// distance is the scalar test's.
    accepted: [bool; PACKET_LANES],
    /// Lanes where only the scalar test can tell whether it accepts.
    undecided: [bool; PACKET_LANES],
    /// The edge functions u, v, w of each lane.
    edge_functions: [[f32; PACKET_LANES]; 3],
    /// Their sum in each lane.
    determinant: [f32; PACKET_LANES],
    /// Each lane's distance, the scaled one over the determinant.
    distance: [f32; PACKET_LANES],
}

/// The bits of the lanes set in `lanes`. LLVM builds the mask from the compares' own mask with
/// some thirty instructions, or tests the lanes one by one; as two 64-bit words it is one
/// test, and a multiplication gathers each word's eight low bits into its top byte.
#[inline(always)]
pub(crate) fn lane_bits(lanes: &[bool; PACKET_LANES]) -> u32 {
    let [low, high] = lane_words(lanes);
    if low | high == 0 {
        return 0;
    }
    gather_bits(low, high)
}

/// [`lane_bits`] without its early answer for no lane, for loops where that branch would
/// mispredict.
#[inline(always)]
fn lane_bits_without_branch(lanes: &[bool; PACKET_LANES]) -> u32 {
    let [low, high] = lane_words(lanes);
    gather_bits(low, high)
}

/// The lanes as bytes (0 or 1) in two words, lanes 0 to 7 in the first.
#[inline(always)]
fn lane_words(lanes: &[bool; PACKET_LANES]) -> [u64; 2] {
    let bytes = lanes.map(u8::from);
    [0, 8].map(|start| {
        let mut word = [0; 8];
        word.copy_from_slice(&bytes[start..start + 8]);
        u64::from_le_bytes(word)
    })
}

/// The lane bits of the words of [`lane_words`]: a multiplication gathers each word's eight low
/// bits into its top byte.
#[inline(always)]
fn gather_bits(low: u64, high: u64) -> u32 {
    let gather = |word: u64| (word.wrapping_mul(0x0102_0408_1020_4080) >> 56) as u32;
    gather(low) | gather(high) << 8
}

/// The lanes whose bits are set in `bits`.
#[inline(always)]
fn lanes_of(bits: u16) -> [bool; PACKET_LANES] {
    let mut lanes = [false; PACKET_LANES];
    for (lane, set) in lanes.iter_mut().enumerate() {
        *set = (bits >> lane) & 1 != 0;
    }
    lanes
}

/// The next float above a positive finite `value`: [`f32::next_up`] without its checks for
/// the cases that cannot occur here, so that it stays one integer addition in the lanes.
#[inline(always)]
fn next_up_positive(value: f32) -> f32 {
    f32::from_bits(value.to_bits() + 1)
}

/// The components of a vector along a ray's axes x, y and z for dominant axis `axis_z`
/// (`CYCLIC_SHIFT` of `triangle.rs`), as selects that vectorise: 0 maps (y, z, x), 1 maps
/// (z, x, y), 2 keeps (x, y, z).
#[inline(always)]
fn along_axes(axis_z: u8) -> impl Fn([f32; 3]) -> [f32; 3] {
    move |[x, y, z]| match axis_z {
        0 => [y, z, x],
        1 => [z, x, y],
        _ => [x, y, z],
    }
}

/// The closest hit in (0, `t_max`) of the rays in the first `hits.len()` lanes of `rays` among
/// `triangles`, whose tree has the leaves `leaves`, into `hits[lane]`.
#[multiversion(targets(
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2+avx512f+avx512bw+avx512cd+avx512dq+avx512vl",
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2"
))]
pub(crate) fn closest_hits(
    triangles: &[TriangleVertices],
    leaves: &PacketLeaves,
    rays: &RayLanes,
    hits: &mut [PacketHit],
) {
    let count = hits.len();
    debug_assert!(count <= PACKET_LANES);
    let lanes = Lanes::of(rays);
    // The lanes after the first `count` may hold anything: they are masked out of every test
    // and never answered.
    let used = (1u32 << count) - 1;
    // Each lane's bound: its closest distance so far, or its t_max. The scalar test is asked
    // for distances up to and including it (`limit`), so that a tie is seen.
    let mut bound = [0.0f32; PACKET_LANES];
    let mut limit = [-1.0f32; PACKET_LANES];
    for lane in 0..count {
        bound[lane] = rays.t_max[lane];
        limit[lane] = bound[lane].next_up();
    }
    // Each lane's closest hit so far: its slot, and edge functions and determinant whose
    // quotients are its barycentrics (a hit of the scalar test keeps its barycentrics over 1).
    let mut closest_slot = [u32::MAX; PACKET_LANES];
    let mut closest_edge_functions = [[0.0f32; PACKET_LANES]; 3];
    let mut closest_determinant = [1.0f32; PACKET_LANES];
    let to_test = lanes.triangles_to_test(leaves, &bound, used);
    for (&slot, &lanes_in_box) in to_test.slots[..to_test.count].iter().zip(&to_test.lanes) {
        let (slot, in_box) = (usize::from(slot), lanes_of(lanes_in_box));
        let triangle = &triangles[slot];
        let verdict = lanes.test(triangle, &in_box, &bound, &limit);
        for lane in 0..PACKET_LANES {
            if verdict.accepted[lane] {
                bound[lane] = verdict.distance[lane];
                limit[lane] = next_up_positive(bound[lane]);
                closest_slot[lane] = slot as u32;
                for (closest, functions) in closest_edge_functions.iter_mut().zip(&verdict.edge_functions) {
                    closest[lane] = functions[lane];
                }
                closest_determinant[lane] = verdict.determinant[lane];
            }
        }
        let mut undecided = lane_bits(&verdict.undecided) & used;
        while undecided != 0 {
            let lane = undecided.trailing_zeros() as usize;
            undecided &= undecided - 1;
            let Some(hit) = triangle.intersect(&lanes.sheared_ray(lane, &rays.query(lane)), limit[lane]) else {
                continue;
            };
            // As close as the closest so far: the lower slot, met first here, keeps it.
            if hit.t < bound[lane] {
                bound[lane] = hit.t;
                limit[lane] = hit.t.next_up();
                closest_slot[lane] = slot as u32;
                for (closest, barycentric) in closest_edge_functions.iter_mut().zip(hit.barycentric.to_array()) {
                    closest[lane] = barycentric;
                }
                closest_determinant[lane] = 1.0;
            }
        }
    }
    // The scalar test's record: the barycentrics, the edge functions times the determinant's
    // inverse, for every lane before any hit is written out. LLVM still divides lane by lane,
    // but no longer behind each lane's test below, which cost some 3 % of a Cornell render
    // (`docs/performance.md`).
    let mut barycentrics = [[0.0f32; PACKET_LANES]; 3];
    for lane in 0..PACKET_LANES {
        let inverse = 1.0 / closest_determinant[lane];
        for (barycentric, functions) in barycentrics.iter_mut().zip(&closest_edge_functions) {
            barycentric[lane] = functions[lane] * inverse;
        }
    }
    for (lane, hit) in hits.iter_mut().enumerate() {
        *hit = (closest_slot[lane] != u32::MAX).then(|| {
            let barycentric = glam::Vec3::new(barycentrics[0][lane], barycentrics[1][lane], barycentrics[2][lane]);
            (closest_slot[lane] as usize, TriangleHit { t: bound[lane], barycentric })
        });
    }
}

/// Whether anything among `triangles`, whose tree has the leaves `leaves`, lies in (0, `t_max`)
/// along each ray of `rays` in the lanes of the bits of `used`: the bits of the lanes whose rays
/// are blocked. A lane outside `used` may hold anything; it is neither tested nor answered.
#[multiversion(targets(
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2+avx512f+avx512bw+avx512cd+avx512dq+avx512vl",
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2"
))]
pub(crate) fn occluded(triangles: &[TriangleVertices], leaves: &PacketLeaves, rays: &RayLanes, used: u32) -> u32 {
    let lanes = Lanes::of(rays);
    // A lane that is answered (or unused) gets a negative bound, which no distance passes.
    let mut limit = [-1.0f32; PACKET_LANES];
    for (lane, limit) in limit.iter_mut().enumerate() {
        if (used >> lane) & 1 != 0 {
            *limit = rays.t_max[lane];
        }
    }
    let mut blocked = [false; PACKET_LANES];
    let to_test = lanes.triangles_to_test(leaves, &limit, used);
    for (&slot, &lanes_in_box) in to_test.slots[..to_test.count].iter().zip(&to_test.lanes) {
        let (triangle, in_box) = (&triangles[usize::from(slot)], lanes_of(lanes_in_box));
        if lanes.may_hit(triangle, &in_box, &limit) & used == 0 {
            continue;
        }
        let verdict = lanes.test(triangle, &in_box, &limit, &limit);
        for lane in 0..PACKET_LANES {
            // A blocked lane's limit becomes -1 (a limit is at least -1), which no distance
            // passes. LLVM compiles this minimum to a masked store, as it would an `if`; a load
            // waits for a masked store to reach the cache rather than take its value, but this
            // one runs only for triangles that pass the cheap filter above, so the next
            // triangle's load of the limit seldom waits for it (`docs/performance.md`).
            blocked[lane] |= verdict.accepted[lane];
            limit[lane] = smaller(limit[lane], if verdict.accepted[lane] { -1.0 } else { f32::INFINITY });
        }
        let mut undecided = lane_bits(&verdict.undecided) & used;
        while undecided != 0 {
            let lane = undecided.trailing_zeros() as usize;
            undecided &= undecided - 1;
            if triangle.intersect(&lanes.sheared_ray(lane, &rays.query(lane)), limit[lane]).is_some() {
                blocked[lane] = true;
                limit[lane] = -1.0;
            }
        }
        if lane_bits(&blocked) & used == used {
            break;
        }
    }
    lane_bits(&blocked) & used
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::bvh::Bvh;
    use crate::sampler::SampleStream;

    /// A coordinate in [-3, 3) on a grid of quarters.
    fn grid_coordinate(stream: &mut SampleStream) -> f32 {
        (stream.next_1d() * 24.0).floor() * 0.25 - 3.0
    }

    fn grid_point(stream: &mut SampleStream) -> Vec3 {
        Vec3::new(grid_coordinate(stream), grid_coordinate(stream), grid_coordinate(stream))
    }

    /// A closed cube of twelve triangles (each face two triangles sharing a diagonal) and
    /// `loose` triangles with grid vertices: coplanar triangles, shared edges and ray origins on
    /// their planes are common, which is where ties and the f64 paths of the scalar test live.
    fn grid_scene(stream: &mut SampleStream, loose: usize) -> Vec<[Vec3; 3]> {
        let corner = |index: usize| {
            Vec3::new(
                if index & 1 == 0 { -2.0 } else { 2.0 },
                if index & 2 == 0 { -2.0 } else { 2.0 },
                if index & 4 == 0 { -2.0 } else { 2.0 },
            )
        };
        let faces = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]];
        let mut triangles: Vec<[Vec3; 3]> = faces
            .iter()
            .flat_map(|&[a, b, c, d]| [[corner(a), corner(b), corner(c)], [corner(a), corner(c), corner(d)]])
            .collect();
        triangles.extend((0..loose).map(|_| [grid_point(stream), grid_point(stream), grid_point(stream)]));
        triangles
    }

    /// Rays from grid points: toward other grid points (through vertices and along edges, and
    /// often parallel to an axis and in a plane of the cube or of a box of the tree), in random
    /// directions, and along the axes; with t_max infinite or finite.
    fn grid_ray(stream: &mut SampleStream, index: u64) -> RayQuery {
        let origin = grid_point(stream);
        let direction = match index % 4 {
            0 | 1 => grid_point(stream) - origin,
            2 => Vec3::new(stream.next_1d(), stream.next_1d(), stream.next_1d()) - 0.5,
            _ => [Vec3::X, Vec3::NEG_Y, Vec3::Z, Vec3::new(-0.0, 0.0, -1.0)][(index / 4 % 4) as usize],
        };
        let direction = if direction == Vec3::ZERO { Vec3::Y } else { direction };
        let t_max = if index.is_multiple_of(3) { f32::INFINITY } else { 6.0 * stream.next_1d() };
        RayQuery { origin, direction, t_max }
    }

    #[test]
    fn packets_answer_what_the_tree_answers() {
        let mut stream = SampleStream::new(41, 0, 0);
        let (mut hits, mut ties, mut redone, mut occluded_count, mut queries_tested) = (0, 0, 0, 0, 0);
        for scene_index in 0..40 {
            let triangles = grid_scene(&mut stream, 4 + scene_index % 40);
            let bvh = Bvh::build(&triangles);
            let queries: Vec<RayQuery> = (0..2_000).map(|index| grid_ray(&mut stream, index)).collect();
            // Packets of every size from 1 to 16.
            let mut start = 0;
            for size in (1..=PACKET_LANES).cycle() {
                if start >= queries.len() {
                    break;
                }
                let packet = &queries[start..(start + size).min(queries.len())];
                start += packet.len();
                // The packet's rays in its first lanes, and after them rays of other packets with
                // no bound (and one a NaN direction), which must not change an answer.
                let mut rays = RayLanes::of(packet);
                for lane in packet.len()..PACKET_LANES {
                    let stray = &queries[(start + lane * 7) % queries.len()];
                    let direction = if lane == PACKET_LANES - 1 { Vec3::NAN } else { stray.direction };
                    rays.set(lane, stray.origin, direction, f32::INFINITY);
                }
                let mut found = Vec::new();
                bvh.closest_hits_by_packet(&rays, packet.len(), |hit| found.push(hit));
                // The packet's rays in lanes, every other lane left out; lanes left out hold the
                // rays of other packets with no bound (and one a NaN direction), which must
                // neither be answered nor change an answer.
                let mut rays = RayLanes::default();
                let set = |rays: &mut RayLanes, lane: usize, query: &RayQuery, t_max: f32| {
                    for axis in 0..3 {
                        rays.origin[axis][lane] = query.origin[axis];
                        rays.direction[axis][lane] = query.direction[axis];
                    }
                    rays.t_max[lane] = t_max;
                };
                for lane in 0..PACKET_LANES {
                    set(&mut rays, lane, &queries[(start + lane * 7) % queries.len()], f32::INFINITY);
                }
                rays.direction[0][PACKET_LANES - 1] = f32::NAN;
                let mut used = 0;
                for (index, query) in packet.iter().enumerate() {
                    let lane = (2 * index) % PACKET_LANES + (2 * index) / PACKET_LANES;
                    set(&mut rays, lane, query, query.t_max);
                    used |= 1 << lane;
                }
                let blocked_lanes = bvh.occluded_by_packet(&rays, used);
                assert_eq!(blocked_lanes & !used, 0, "lanes left out are not answered");
                let blocked: Vec<bool> = (0..packet.len())
                    .map(|index| (blocked_lanes >> ((2 * index) % PACKET_LANES + (2 * index) / PACKET_LANES)) & 1 != 0)
                    .collect();
                let lanes = Lanes::new(packet);
                for (lane, query) in packet.iter().enumerate() {
                    let sheared = ShearedRay::new(query.origin, query.direction);
                    assert_eq!(lanes.sheared_ray(lane, query), sheared, "lane {lane} of {query:?}");
                }
                assert_eq!((found.len(), blocked.len()), (packet.len(), packet.len()));
                for (lane, query) in packet.iter().enumerate() {
                    let expected = bvh.closest_hit(query.origin, query.direction, query.t_max);
                    assert_eq!(found[lane], expected, "scene {scene_index}, ray {query:?}");
                    let expected_occluded = bvh.occluded(query.origin, query.direction, query.t_max);
                    assert_eq!(blocked[lane], expected_occluded, "scene {scene_index}, ray {query:?}");
                    hits += usize::from(expected.is_some());
                    // Two triangles at exactly the least distance: the lower slot must win in both.
                    let sheared = ShearedRay::new(query.origin, query.direction);
                    let distances: Vec<f32> = bvh
                        .ordered_triangles()
                        .iter()
                        .filter_map(|triangle| triangle.intersect(&sheared, query.t_max).map(|hit| hit.t))
                        .collect();
                    let least = distances.iter().copied().fold(f32::INFINITY, f32::min);
                    ties += usize::from(distances.iter().filter(|&&t| t == least).count() > 1);
                    // A hit whose distance is not the filter's (an edge function redone in f64).
                    let single = Lanes::new(std::slice::from_ref(query));
                    redone += usize::from(bvh.ordered_triangles().iter().any(|triangle| {
                        let distance = single.distances(triangle);
                        triangle.intersect(&sheared, query.t_max).is_some_and(|hit| hit.t != distance[0])
                    }));
                    occluded_count += usize::from(expected_occluded);
                    queries_tested += 1;
                }
            }
        }
        // The rays must meet the cases: hits and misses, ties, and hits whose distance is not
        // the filter's.
        assert!(hits > queries_tested / 4 && hits < queries_tested, "{hits} of {queries_tested} hit");
        assert!(occluded_count > queries_tested / 4 && occluded_count < queries_tested);
        assert!(ties > 100, "{ties} rays met two triangles at their least distance");
        assert!(redone > 10, "{redone} rays met a triangle whose edge functions were redone");
        println!("{queries_tested} rays: {hits} hit, {ties} ties, {occluded_count} occluded, {redone} redone");
    }

    #[test]
    fn every_slot_lies_in_the_box_of_its_leaf_and_leaves_follow_slot_order() {
        let mut stream = SampleStream::new(47, 0, 0);
        for loose in [0, 1, 20, PACKET_SCENE_TRIANGLES - 12] {
            let bvh = Bvh::build(&grid_scene(&mut stream, loose));
            let leaves = bvh.packet_leaves();
            let triangles = bvh.ordered_triangles();
            assert_eq!(leaves.leaf_of_slot.len(), triangles.len());
            // Each leaf is one window of slots, the windows in order from slot 0.
            assert_eq!(leaves.leaf_of_slot.first(), Some(&0));
            assert!(leaves.leaf_of_slot.windows(2).all(|pair| pair[1] == pair[0] || pair[1] == pair[0] + 1));
            assert_eq!(leaves.leaf_of_slot.last().map(|&leaf| usize::from(leaf) + 1), Some(leaves.boxes.len()));
            for (triangle, &leaf) in triangles.iter().zip(&leaves.leaf_of_slot) {
                let [low, high] = leaves.boxes[usize::from(leaf)];
                for vertex in triangle.0 {
                    assert!((0..3).all(|axis| low[axis] <= vertex[axis] && vertex[axis] <= high[axis]));
                }
            }
        }
    }

    #[test]
    fn grazing_rays_get_the_trees_hit_whatever_the_order() {
        // A grazing ray just above a floor 2048 wide: the f32 bound on the floor's distance
        // cannot tell it from zero, so f64 decides that the hit is in front, and the f64
        // distance differs from the f32 one by up to 1e-4 of it. A small triangle across the ray
        // between the two distances must then lose or win the same way in every order of tests:
        // in the packets' slot order as in the tree's nearest-first order, and in both orders of
        // two triangles.
        let floor = [Vec3::new(-1024.0, 0.0, -1024.0), Vec3::new(1024.0, 0.0, -1024.0), Vec3::new(0.0, 0.0, 1024.0)];
        let mut stream = SampleStream::new(43, 0, 0);
        let mut between = 0;
        for _ in 0..20_000 {
            let height = 1e-3 + stream.next_1d() * 1e-2;
            let origin = Vec3::new(stream.next_1d() - 0.5, height, stream.next_1d() - 0.5);
            let direction =
                Vec3::new(stream.next_1d() - 0.5, -height * (0.2 + stream.next_1d()), stream.next_1d() - 0.5);
            let query = RayQuery { origin, direction, t_max: f32::INFINITY };
            let ray = ShearedRay::new(origin, direction);
            if TriangleVertices(floor).intersect(&ray, f32::INFINITY).is_none() {
                continue;
            }
            // The filter's distance is the scalar test's f32 one.
            let distance = Lanes::new(std::slice::from_ref(&query)).distances(&TriangleVertices(floor));
            let f32_distance = distance[0];
            let Some(f64_distance) = distance_in_f64(&floor, origin, direction) else { continue };
            if !(f64_distance < f32_distance) {
                continue;
            }
            let middle = ((f64::from(f64_distance) + f64::from(f32_distance)) / 2.0) as f32;
            let centre = origin + direction * middle;
            let (across, up) = direction.any_orthonormal_pair();
            let size = 1e-4 * direction.length();
            let small = [centre + across * size, centre - across * size + up * size, centre - up * size];
            let Some(small_hit) = TriangleVertices(small).intersect(&ray, f32::INFINITY) else { continue };
            if !(small_hit.t > f64_distance && small_hit.t < f32_distance) {
                continue;
            }
            between += 1;
            for triangles in [[floor, small], [small, floor]] {
                let bvh = Bvh::build(&triangles);
                let expected = bvh.closest_hit(origin, direction, f32::INFINITY);
                // The hit of least reported distance, in any order.
                let least = triangles
                    .iter()
                    .filter_map(|&vertices| TriangleVertices(vertices).intersect(&ray, f32::INFINITY))
                    .map(|hit| hit.t)
                    .fold(f32::INFINITY, f32::min);
                assert_eq!(expected.map(|found| found.hit.t), Some(least), "ray {query:?}");
                let mut found = Vec::new();
                bvh.closest_hits_by_packet(&RayLanes::of(std::slice::from_ref(&query)), 1, |hit| found.push(hit));
                assert_eq!(found, [expected], "ray {query:?}");
            }
        }
        assert!(between > 1_000, "{between} rays met a triangle between the floor's two distances");
    }

    /// The distance to `triangle` along the ray, computed in f64 (a plane intersection).
    fn distance_in_f64(triangle: &[Vec3; 3], origin: Vec3, direction: Vec3) -> Option<f32> {
        let [a, b, c] = triangle.map(|vertex| vertex.as_dvec3());
        let normal = (b - a).cross(c - a);
        let (origin, direction) = (origin.as_dvec3(), direction.as_dvec3());
        let t = normal.dot(a - origin) / normal.dot(direction);
        (t > 0.0).then_some(t as f32)
    }
}
