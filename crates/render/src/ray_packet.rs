//! Packets of rays tested together against every triangle of a small scene, SIMD across rays,
//! as Embree's packet kernels test sixteen rays at once.
//!
//! One ray's traversal of a small tree spends most of its time choosing where to go next; a
//! packet's lanes instead run the watertight test's cheap part (edge functions, their signs, the
//! determinant and the distance) for sixteen rays at once against each triangle in turn. Only the
//! lanes that pass that filter run the full scalar test, [`TriangleVertices::intersect`], so every
//! hit is the scalar test's own:
//! - The filter computes the scalar test's operations in the scalar test's order, so its edge
//!   functions and distance are bit for bit the scalar ones. It passes a lane whenever the scalar
//!   test could accept: when an edge function is exactly zero (redone in f64 by the scalar test),
//!   or when the signs agree, the determinant is non-zero and the distance lies in range.
//! - A ray's triangles are visited in slot order (the tree's leaf order) with a shrinking bound.
//!   The scalar test accepts a hit exactly when its reported distance is below the bound (it
//!   reports the f32 distance even where f64 proves the hit in front), so the closest hit is
//!   the one of least distance and, of two at exactly that distance, the lower slot: the tree's
//!   rule, whatever order either meets them in. Where no edge function is zero that distance is
//!   the filter's, bit for bit, so the filter drops no triangle the scalar test would keep.
//! - Occlusion needs any hit at all, which no order changes.
//!
//! The lanes are plain loops over arrays, which the compiler turns into vector code for the
//! CPU's features (`multiversion`, as the traversal); no `unsafe` and no intrinsics.

use multiversion::multiversion;

use crate::bvh_traversal::RayQuery;
use crate::triangle::{dominant_axis, larger, shear, smaller, ShearedRay, TriangleHit, TriangleVertices};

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
/// AVX-512, packets rendered a 120-triangle mesh 3 to 7 % faster than the tree, and a
/// 984-triangle one three times slower (`docs/performance.md`).
pub(crate) const PACKET_SCENE_TRIANGLES: usize = 128;

/// What a packet's closest-hit query found for one ray: the slot of the closest triangle and
/// where it is hit, or `None`.
pub(crate) type PacketHit = Option<(usize, TriangleHit)>;

/// The rays of one packet as lanes: origin, axes and shear of each ray's watertight test.
struct Lanes {
    /// The origin along the axes that each ray's shear maps to x, y and z.
    origin: [[f32; PACKET_LANES]; 3],
    /// The shear factors of each ray (`ShearedRay::shear`).
    shear: [[f32; PACKET_LANES]; 3],
    /// Each ray's dominant axis (`ShearedRay::axes`'s last).
    axis_z: [u8; PACKET_LANES],
}

impl Lanes {
    /// The lanes of `queries` (at most [`PACKET_LANES`]); unused lanes copy the last ray. Each
    /// lane computes what [`ShearedRay::new`] computes, with its functions, so that
    /// [`Self::sheared_ray`] is that ray bit for bit; in lanes, its three divisions per ray are
    /// one pass for the packet.
    #[inline(always)]
    fn new(queries: &[RayQuery]) -> Self {
        let mut origin = [[0.0; PACKET_LANES]; 3];
        let mut direction = [[0.0; PACKET_LANES]; 3];
        for lane in 0..PACKET_LANES {
            let query = &queries[lane.min(queries.len() - 1)];
            for axis in 0..3 {
                origin[axis][lane] = query.origin[axis];
                direction[axis][lane] = query.direction[axis];
            }
        }
        let mut lanes =
            Self { origin: [[0.0; PACKET_LANES]; 3], shear: [[0.0; PACKET_LANES]; 3], axis_z: [2; PACKET_LANES] };
        for lane in 0..PACKET_LANES {
            let components =
                |vectors: &[[f32; PACKET_LANES]; 3]| [vectors[0][lane], vectors[1][lane], vectors[2][lane]];
            let axis_z = dominant_axis(components(&direction));
            let along = along_axes(axis_z);
            let origin = along(components(&origin));
            for (coordinates, value) in lanes.origin.iter_mut().zip(origin) {
                coordinates[lane] = value;
            }
            for (factors, value) in lanes.shear.iter_mut().zip(shear(along(components(&direction)))) {
                factors[lane] = value;
            }
            lanes.axis_z[lane] = axis_z;
        }
        lanes
    }

    /// Lane `lane`'s ray for the scalar test; `query` is the lane's own.
    #[inline(always)]
    fn sheared_ray(&self, lane: usize, query: &RayQuery) -> ShearedRay {
        let shear = [self.shear[0][lane], self.shear[1][lane], self.shear[2][lane]];
        ShearedRay::from_parts(query.origin, self.axis_z[lane], shear)
    }

    /// The lanes (bit `lane`) where the scalar test of `triangle` could accept a distance in
    /// (0, `t_max[lane]`), and each lane's distance in f32: the test's own operations, in its
    /// order.
    #[inline(always)]
    fn may_hit(&self, triangle: &TriangleVertices, t_max: &[f32; PACKET_LANES]) -> (u32, [f32; PACKET_LANES]) {
        let [a, b, c] = triangle.0;
        let mut may_hit = [false; PACKET_LANES];
        let mut distance = [0.0; PACKET_LANES];
        for lane in 0..PACKET_LANES {
            let along = |vertex: glam::Vec3| along_axes(self.axis_z[lane])(vertex.to_array());
            let relative = |vertex: glam::Vec3| {
                let [x, y, z] = along(vertex);
                [x - self.origin[0][lane], y - self.origin[1][lane], z - self.origin[2][lane]]
            };
            let (a, b, c) = (relative(a), relative(b), relative(c));
            let (shear_x, shear_y, shear_z) = (self.shear[0][lane], self.shear[1][lane], self.shear[2][lane]);
            let (ax, ay) = (a[0] - shear_x * a[2], a[1] - shear_y * a[2]);
            let (bx, by) = (b[0] - shear_x * b[2], b[1] - shear_y * b[2]);
            let (cx, cy) = (c[0] - shear_x * c[2], c[1] - shear_y * c[2]);
            let u = cx * by - cy * bx;
            let v = ax * cy - ay * cx;
            let w = bx * ay - by * ax;
            let any_zero = (u == 0.0) | (v == 0.0) | (w == 0.0);
            let outside = (smaller(smaller(u, v), w) < 0.0) & (larger(larger(u, v), w) > 0.0);
            let determinant = u + v + w;
            let scaled_t = u * (shear_z * a[2]) + v * (shear_z * b[2]) + w * (shear_z * c[2]);
            let t = scaled_t / determinant;
            let in_range = (t > 0.0) & (t < t_max[lane]);
            may_hit[lane] = any_zero | (!outside & (determinant != 0.0) & in_range);
            distance[lane] = t;
        }
        // The lane mask from the lanes' bytes: LLVM builds it from the compares' own mask with
        // some thirty instructions, or tests the lanes one by one; as two 64-bit words it is one
        // test, and a multiplication gathers each word's eight low bits into its top byte.
        let bytes = may_hit.map(u8::from);
        let [low, high] = [0, 8].map(|start| {
            let mut word = [0; 8];
            word.copy_from_slice(&bytes[start..start + 8]);
            u64::from_le_bytes(word)
        });
        if low | high == 0 {
            return (0, distance);
        }
        let gather = |word: u64| (word.wrapping_mul(0x0102_0408_1020_4080) >> 56) as u32;
        let lanes = gather(low) | gather(high) << 8;
        (lanes, distance)
    }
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

/// The closest hit in (0, `t_max`) of each of `queries` (at most [`PACKET_LANES`]) among
/// `triangles`, into `hits[i]`.
#[multiversion(targets(
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2+avx512f+avx512bw+avx512cd+avx512dq+avx512vl",
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2"
))]
pub(crate) fn closest_hits(triangles: &[TriangleVertices], queries: &[RayQuery], hits: &mut [PacketHit]) {
    let count = queries.len();
    debug_assert!(count <= PACKET_LANES && hits.len() == count);
    let lanes = Lanes::new(queries);
    // Unused lanes copy a ray, and an edge function of exactly zero passes the filter anyway.
    let used = (1u32 << count) - 1;
    // Each lane's bound: its closest distance so far, or its t_max. The filter and the scalar
    // test are asked for distances up to and including it, so that a tie is seen.
    let mut bound = [0.0f32; PACKET_LANES];
    let mut limit = [-1.0f32; PACKET_LANES];
    for (lane, query) in queries.iter().enumerate() {
        bound[lane] = query.t_max;
        limit[lane] = bound[lane].next_up();
        hits[lane] = None;
    }
    for (slot, triangle) in triangles.iter().enumerate() {
        let (mut may_hit, _) = lanes.may_hit(triangle, &limit);
        may_hit &= used;
        while may_hit != 0 {
            let lane = may_hit.trailing_zeros() as usize;
            may_hit &= may_hit - 1;
            let Some(hit) = triangle.intersect(&lanes.sheared_ray(lane, &queries[lane]), limit[lane]) else { continue };
            // As close as the closest so far: the lower slot, met first here, keeps it.
            if hit.t < bound[lane] {
                hits[lane] = Some((slot, hit));
                bound[lane] = hit.t;
                limit[lane] = hit.t.next_up();
            }
        }
    }
}

/// Whether anything among `triangles` lies in (0, `t_max`) along each of `queries` (at most
/// [`PACKET_LANES`]), into `occluded[i]`.
#[multiversion(targets(
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2+avx512f+avx512bw+avx512cd+avx512dq+avx512vl",
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2"
))]
pub(crate) fn occluded(triangles: &[TriangleVertices], queries: &[RayQuery], occluded: &mut [bool]) {
    let count = queries.len();
    debug_assert!(count <= PACKET_LANES && occluded.len() == count);
    let lanes = Lanes::new(queries);
    // Unused lanes copy a ray, and an edge function of exactly zero passes the filter anyway.
    let used = (1u32 << count) - 1;
    // A lane that is answered (or unused) gets a negative bound, which no distance passes.
    let mut limit = [-1.0f32; PACKET_LANES];
    for (lane, query) in queries.iter().enumerate() {
        limit[lane] = query.t_max;
    }
    occluded.fill(false);
    let mut open = count;
    for triangle in triangles {
        let (mut may_hit, _) = lanes.may_hit(triangle, &limit);
        may_hit &= used;
        while may_hit != 0 {
            let lane = may_hit.trailing_zeros() as usize;
            may_hit &= may_hit - 1;
            if triangle.intersect(&lanes.sheared_ray(lane, &queries[lane]), limit[lane]).is_some() {
                occluded[lane] = true;
                limit[lane] = -1.0;
                open -= 1;
            }
        }
        if open == 0 {
            return;
        }
    }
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
                let mut found = Vec::new();
                bvh.closest_hits_by_packets(packet, |hit| found.push(hit));
                let mut blocked = Vec::new();
                bvh.occluded_rays_by_packets(packet, |index, occluded| {
                    assert_eq!(index, blocked.len());
                    blocked.push(occluded);
                });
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
                        let (_, distance) = single.may_hit(triangle, &[f32::INFINITY; PACKET_LANES]);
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
            let (_, distance) = Lanes::new(std::slice::from_ref(&query))
                .may_hit(&TriangleVertices(floor), &[f32::INFINITY; PACKET_LANES]);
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
                bvh.closest_hits_by_packets(std::slice::from_ref(&query), |hit| found.push(hit));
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
