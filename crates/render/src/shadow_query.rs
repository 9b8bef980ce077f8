//! The occlusion query of a light sample: the shadow ray from a surface point to a point on a
//! light, both ends offset off their surfaces, or the ray toward the environment.
//!
//! [`shadow_query`] answers for one light sample; [`ShadowQueries`] answers for many, sixteen
//! segments at a time in lanes (the wavefront's shadow stage), each written into its lanes as
//! it is queued and handed on in those lanes to the occlusion packets. The lanes compute the
//! scalar query's own f32 operations in its order (IEEE arithmetic, square root and division
//! give the same bits in a vector lane as in a scalar register, and Rust never fuses a multiply
//! and an add), so both give the same queries bit for bit and the two integrators stay
//! identical. The per-ray work here is long and free of
//! branches (two offsets, a square root and three divisions), the kind that pays in lanes:
//! measured in `docs/performance.md`. The paths in lanes (`lane_paths.rs`) run the same kernel,
//! [`segment_queries`], on the lanes their paths already sit in.

use std::ops::Range;

use glam::Vec3;
use multiversion::multiversion;

use crate::bvh_traversal::RayQuery;
use crate::lane_groups::LaneGroups;
use crate::light::LightSample;
use crate::offset::{offset_ray_origin, offset_ray_origin_lane};
use crate::ray_packet::{lane_bits, RayLanes, PACKET_LANES};
use crate::scene::SurfaceHit;

/// The occlusion query of light sample `light` seen from surface point `from`, or `None` when
/// there is nothing to test (an empty segment, which nothing blocks).
#[must_use]
pub(crate) fn shadow_query(from: &SurfaceHit, light: &LightSample) -> Option<RayQuery> {
    if light.is_distant() {
        let origin = offset_ray_origin(from.point, from.point_error, from.normal, light.wi);
        Some(RayQuery { origin, direction: light.wi, t_max: f32::INFINITY })
    } else {
        segment_query(from, light.point, light.point_error, light.normal)
    }
}

/// The occlusion query of the segment from surface point `from` to the point `to` (with rounding
/// error `to_error`, on a surface of normal `to_normal`): both ends are offset by their own
/// rounding-error bounds, and the ray stops just short of the far end, as pbrt-v4's `SpawnRayTo`.
/// `None` when the offset segment is empty.
#[must_use]
pub(crate) fn segment_query(from: &SurfaceHit, to: Vec3, to_error: Vec3, to_normal: Vec3) -> Option<RayQuery> {
    let toward = to - from.point;
    let origin = offset_ray_origin(from.point, from.point_error, from.normal, toward);
    let end = offset_ray_origin(to, to_error, to_normal, origin - to);
    let segment = end - origin;
    let length = segment.length();
    (length > 0.0).then(|| RayQuery { origin, direction: segment / length, t_max: length * SEGMENT_END })
}

/// The fraction of an offset segment that its shadow ray tests: it stops just short of the far
/// end, so that the light's own triangle never blocks it.
const SEGMENT_END: f32 = 1.0 - 1e-4;

/// Segments computed together: a packet's rays, so that a group's queries go to the packets as
/// they are.
const SEGMENT_LANES: usize = PACKET_LANES;

/// The occlusion queries of many light samples: what [`shadow_query`] returns for each, segments
/// to points on lights computed sixteen at a time. Each sample is written into its lanes as it
/// is queued (a record of it, copied into the lanes later, cost a second copy of every sample).
#[derive(Clone, Debug, Default)]
pub(crate) struct ShadowQueries {
    /// The segments' ends, coordinate by coordinate, and their queries.
    groups: LaneGroups<SegmentLanes, SegmentQueries, SEGMENT_LANES>,
    /// The queries toward the environment, computed alone when queued, with their indices.
    distant: Vec<(usize, Option<RayQuery>)>,
}

impl ShadowQueries {
    /// Storage for `capacity` samples.
    pub(crate) fn with_capacity(capacity: usize) -> Self {
        Self { groups: LaneGroups::with_capacity(capacity), distant: Vec::with_capacity(capacity) }
    }

    /// Forgets every sample.
    pub(crate) fn clear(&mut self) {
        self.groups.clear();
        self.distant.clear();
    }

    /// Queues the light sample `light` seen from surface point `from`, as the one of index the
    /// number of samples queued before it.
    #[inline]
    pub(crate) fn push(&mut self, from: &SurfaceHit, light: &LightSample) {
        if light.is_distant() {
            self.distant.push((self.groups.len(), shadow_query(from, light)));
        }
        self.groups.push(|segments, lane| segments.set(lane, from, light));
    }

    /// Computes the query of every queued sample.
    pub(crate) fn compute(&mut self) {
        self.groups.compute(segment_queries);
        // A distant sample's query is not its lane's segment: the one computed when it was
        // queued replaces it.
        for &(index, query) in &self.distant {
            let (queries, lane) = self.groups.output_mut(index);
            queries.set(lane, query);
        }
    }

    /// The queries [`Self::compute`] computed, sixteen to a group in queue order: the indices
    /// of each group's samples, its rays in lanes (the sample of index `first + lane` in lane
    /// `lane`), and the bits of the lanes that hold a query (a queued sample whose segment is not
    /// empty).
    pub(crate) fn ray_lanes(&self) -> impl Iterator<Item = (Range<usize>, &RayLanes, u32)> {
        let len = self.groups.len();
        (0..len).step_by(SEGMENT_LANES).map(move |first| {
            let (queries, _) = self.groups.output(first);
            let indices = first..len.min(first + SEGMENT_LANES);
            let queued = (1u32 << indices.len()) - 1;
            (indices, &queries.rays, lane_bits(&queries.nonempty) & queued)
        })
    }
}

/// The inputs of sixteen segments, coordinate by coordinate (structure of arrays).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct SegmentLanes {
    /// The shading points, their rounding-error bounds and their geometric normals.
    pub(crate) from: [[[f32; SEGMENT_LANES]; 3]; 3],
    /// The points on the lights, their rounding-error bounds and the lights' normals.
    pub(crate) to: [[[f32; SEGMENT_LANES]; 3]; 3],
}

impl SegmentLanes {
    /// Puts the segment from `from` to the point of `light` in lane `lane`.
    #[inline]
    fn set(&mut self, lane: usize, from: &SurfaceHit, light: &LightSample) {
        let ends = [
            (&mut self.from, [from.point, from.point_error, from.normal]),
            (&mut self.to, [light.point, light.point_error, light.normal]),
        ];
        for (lanes, vectors) in ends {
            for (coordinates, vector) in lanes.iter_mut().zip(vectors) {
                for (axis, value) in vector.to_array().into_iter().enumerate() {
                    coordinates[axis][lane] = value;
                }
            }
        }
    }
}

/// The queries of sixteen segments, coordinate by coordinate: rays in the packets' layout.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct SegmentQueries {
    /// The shadow rays: each segment's offset start, its unit direction toward its offset end,
    /// and how far it is tested.
    pub(crate) rays: RayLanes,
    /// False where the offset segment is empty.
    pub(crate) nonempty: [bool; SEGMENT_LANES],
}

impl SegmentQueries {
    /// Puts `query` in lane `lane`.
    fn set(&mut self, lane: usize, query: Option<RayQuery>) {
        self.nonempty[lane] = query.is_some();
        let query = query.unwrap_or(RayQuery { origin: Vec3::ZERO, direction: Vec3::ZERO, t_max: 0.0 });
        self.rays.set(lane, query.origin, query.direction, query.t_max);
    }
}

/// [`segment_query`] in each lane, written as plain loops over the lanes that LLVM compiles to
/// one AVX-512 (or two AVX2) passes: each operation is the scalar query's, in its order
/// (`Vec3::dot` adds x, y, z from the left; `Vec3 / f32` divides each component).
#[multiversion(targets(
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2+avx512f+avx512bw+avx512cd+avx512dq+avx512vl",
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2"
))]
pub(crate) fn segment_queries(segments: &SegmentLanes, queries: &mut SegmentQueries) {
    let [from, from_error, from_normal] = &segments.from;
    let [to, to_error, to_normal] = &segments.to;
    for lane in 0..SEGMENT_LANES {
        let at = |lanes: &[[f32; SEGMENT_LANES]; 3]| [lanes[0][lane], lanes[1][lane], lanes[2][lane]];
        let difference = |a: [f32; 3], b: [f32; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let (to_point, from_point) = (at(to), at(from));
        let origin =
            offset_ray_origin_lane(from_point, at(from_error), at(from_normal), difference(to_point, from_point));
        let end = offset_ray_origin_lane(to_point, at(to_error), at(to_normal), difference(origin, to_point));
        let segment = difference(end, origin);
        let length = (segment[0] * segment[0] + segment[1] * segment[1] + segment[2] * segment[2]).sqrt();
        for axis in 0..3 {
            queries.rays.origin[axis][lane] = origin[axis];
            queries.rays.direction[axis][lane] = segment[axis] / length;
        }
        queries.rays.t_max[lane] = length * SEGMENT_END;
        queries.nonempty[lane] = length > 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::SampleStream;

    fn surface_point(point: Vec3, point_error: Vec3, normal: Vec3) -> SurfaceHit {
        SurfaceHit { point, point_error, normal, shading_normal: None, triangle: 0, distance: 1.0 }
    }

    fn light_sample(point: Vec3, point_error: Vec3, normal: Vec3, distant: bool) -> LightSample {
        LightSample {
            point,
            point_error,
            normal,
            radiance: crate::Rgb::ONE,
            wi: Vec3::Y,
            distance: if distant { f32::INFINITY } else { 1.0 },
            pdf: 1.0,
        }
    }

    fn bits(query: Option<RayQuery>) -> Option<[u32; 7]> {
        query.map(|query| {
            let [ox, oy, oz] = query.origin.to_array().map(f32::to_bits);
            let [dx, dy, dz] = query.direction.to_array().map(f32::to_bits);
            [ox, oy, oz, dx, dy, dz, query.t_max.to_bits()]
        })
    }

    #[test]
    fn lanes_give_the_scalar_queries_bit_for_bit() {
        let mut stream = SampleStream::new(5, 0, 0);
        let unit = |stream: &mut SampleStream| {
            (Vec3::new(stream.next_1d(), stream.next_1d(), stream.next_1d()) - 0.5).normalize_or(Vec3::Z)
        };
        let mut pairs = Vec::new();
        for index in 0..4_000u32 {
            let scale = [1e-6f32, 1.0, 1024.0, 1e6][(index % 4) as usize];
            let from_point = Vec3::new(stream.next_1d(), stream.next_1d(), stream.next_1d()) * scale;
            let to_point = match index % 7 {
                // The same point, and points a few floats apart: empty or nearly empty segments.
                0 => from_point,
                1 => Vec3::from_array(from_point.to_array().map(f32::next_up)),
                _ => Vec3::new(stream.next_1d(), stream.next_1d(), stream.next_1d()) * scale,
            };
            // Exact points (no rounding error) at the same place make an empty segment.
            let exact = index % 14 == 0;
            let error = |stream: &mut SampleStream| Vec3::splat(stream.next_1d() * 1e-6 * scale * f32::from(!exact));
            let axis_normal = [Vec3::X, Vec3::NEG_Y, Vec3::Z][(index % 3) as usize];
            let from_normal = if index % 5 == 0 { axis_normal } else { unit(&mut stream) };
            let from = surface_point(from_point, error(&mut stream), from_normal);
            let to_normal = unit(&mut stream);
            let light = light_sample(to_point, error(&mut stream), to_normal, index % 11 == 0);
            pairs.push((from, light));
        }
        let scalar: Vec<_> = pairs.iter().map(|(from, light)| bits(shadow_query(from, light))).collect();
        // Coincident exact ends give empty segments, and the lanes must say so too.
        let empty = scalar.iter().filter(|query| query.is_none()).count();
        assert!(empty > 100, "{empty} empty segments");
        // Storage for fewer than all, so that queueing grows it, and reused: every count leaves
        // stale lanes (and a distant sample's lane) behind for the next.
        let mut queries = ShadowQueries::with_capacity(SEGMENT_LANES + 1);
        for count in (pairs.len() - 2 * SEGMENT_LANES)..=pairs.len() {
            queries.clear();
            pairs[..count].iter().for_each(|(from, light)| queries.push(from, light));
            queries.compute();
            let groups: Vec<_> = queries.ray_lanes().collect();
            assert_eq!(groups.len(), count.div_ceil(SEGMENT_LANES));
            assert_eq!(groups.iter().map(|(indices, _, _)| indices.len()).sum::<usize>(), count);
            for (indices, rays, nonempty) in &groups {
                for (lane, index) in indices.clone().enumerate() {
                    let (from, light) = &pairs[index];
                    let query = ((nonempty >> lane) & 1 != 0).then(|| rays.query(lane));
                    assert_eq!(bits(query), scalar[index], "sample {index} of {count}: {from:?} to {light:?}");
                }
                assert_eq!(nonempty >> indices.len(), 0, "stale lanes hold no query");
            }
        }
    }
}
