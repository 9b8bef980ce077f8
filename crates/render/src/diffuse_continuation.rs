//! The continuation of paths at diffuse vertices, sixteen at a time in lanes: the
//! cosine-weighted direction that [`Lambertian::sample`](crate::material::Lambertian::sample)
//! draws, its density, and the offset origin of the ray that follows it.
//!
//! On the Cornell box nearly every vertex is a flat-shaded Lambertian one, and drawing its
//! continuation one path at a time (the concentric disk, a square root, the frame's division and
//! the origin's offset, behind a branch on the disk's octant taken at random) was the largest
//! part of the shading stage after light sampling. Here the wavefront's shading stage queues
//! those vertices in [`DiffuseContinuations`], which computes them in lanes, written as plain loops
//! over arrays that LLVM compiles to AVX-512 (or AVX2) passes with selects in place of the
//! branches. The paths in lanes (`lane_paths.rs`) run the same kernel, [`draw_continuations`], on
//! the lanes their paths already sit in.
//!
//! Each lane runs the scalar functions themselves ([`sample_cosine_hemisphere`],
//! [`cosine_hemisphere_pdf`], [`Frame::from_normal`] and [`offset_ray_origin_lane`], which is
//! [`offset_ray_origin`](crate::offset::offset_ray_origin) on arrays): IEEE arithmetic, square
//! root and division give the same bits in a vector lane as in a scalar register, and Rust
//! never fuses a multiply and an add, so a continuation drawn here is bit for bit the one the
//! reference integrator draws.

use glam::{Vec2, Vec3};
use multiversion::multiversion;

use crate::frame::Frame;
use crate::lane_groups::LaneGroups;
use crate::offset::offset_ray_origin_lane;
use crate::sampling::{cosine_hemisphere_pdf, sample_cosine_hemisphere};

/// Continuations computed together.
const CONTINUATION_LANES: usize = 16;

/// What the continuation at a flat-shaded diffuse vertex is drawn from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct DiffuseVertex {
    /// The normal the BRDF is sampled about: the geometric normal on the side of `wo`.
    pub(crate) normal: Vec3,
    /// The vertex's numbers for the direction (`VertexSample::bsdf_direction`).
    pub(crate) u: Vec2,
    /// The hit point.
    pub(crate) point: Vec3,
    /// Bound on the rounding error of `point`, per axis.
    pub(crate) point_error: Vec3,
    /// The triangle's own geometric normal, which the origin is offset along.
    pub(crate) surface_normal: Vec3,
}

/// A drawn continuation: the ray that leaves the vertex and its density.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Continuation {
    /// The sampled unit direction, world space.
    pub(crate) wi: Vec3,
    /// Density of `wi` in solid angle, cos theta / pi.
    pub(crate) pdf: f32,
    /// The offset start of the ray toward `wi`.
    pub(crate) origin: Vec3,
}

/// The diffuse vertices of one bounce, sixteen to a group of lanes, and their continuations
/// once drawn.
#[derive(Clone, Debug, Default)]
pub(crate) struct DiffuseContinuations {
    /// The vertices, coordinate by coordinate, and the continuations drawn there.
    groups: LaneGroups<VertexLanes, ContinuationLanes, CONTINUATION_LANES>,
}

impl DiffuseContinuations {
    /// Storage for `capacity` vertices.
    pub(crate) fn with_capacity(capacity: usize) -> Self {
        Self { groups: LaneGroups::with_capacity(capacity) }
    }

    /// Forgets every vertex.
    pub(crate) fn clear(&mut self) {
        self.groups.clear();
    }

    /// Queues `vertex`, as the one of index the number of vertices queued before it.
    #[inline]
    pub(crate) fn push(&mut self, vertex: &DiffuseVertex) {
        self.groups.push(|lanes, lane| lanes.set(lane, vertex));
    }

    /// Draws the continuation of every queued vertex, sixteen at a time.
    pub(crate) fn draw(&mut self) {
        self.groups.compute(draw_continuations);
    }

    /// The continuation [`Self::draw`] drew at the `index`-th vertex, or `None` where the draw
    /// has zero density (the direction is grazing, as where
    /// [`Lambertian::sample`](crate::material::Lambertian::sample) returns `None`).
    #[inline]
    pub(crate) fn continuation(&self, index: usize) -> Option<Continuation> {
        let (drawn, lane) = self.groups.output(index);
        drawn.continuation(lane)
    }
}

/// The inputs of sixteen continuations, coordinate by coordinate (structure of arrays).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct VertexLanes {
    /// The normals sampled about.
    pub(crate) normal: [[f32; CONTINUATION_LANES]; 3],
    /// The two numbers of each draw.
    pub(crate) u: [[f32; CONTINUATION_LANES]; 2],
    /// The hit points, their rounding-error bounds and the triangles' normals.
    pub(crate) surface: [[[f32; CONTINUATION_LANES]; 3]; 3],
}

impl VertexLanes {
    /// Puts `vertex` in lane `lane`.
    #[inline]
    fn set(&mut self, lane: usize, vertex: &DiffuseVertex) {
        let vectors = [vertex.point, vertex.point_error, vertex.surface_normal];
        for (lanes, vector) in self.surface.iter_mut().zip(vectors) {
            for (axis, value) in vector.to_array().into_iter().enumerate() {
                lanes[axis][lane] = value;
            }
        }
        for (axis, value) in vertex.normal.to_array().into_iter().enumerate() {
            self.normal[axis][lane] = value;
        }
        self.u[0][lane] = vertex.u.x;
        self.u[1][lane] = vertex.u.y;
    }
}

/// The continuations of sixteen vertices, coordinate by coordinate.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct ContinuationLanes {
    /// The sampled directions.
    pub(crate) wi: [[f32; CONTINUATION_LANES]; 3],
    /// Their densities.
    pub(crate) pdf: [f32; CONTINUATION_LANES],
    /// The offset origins.
    pub(crate) origin: [[f32; CONTINUATION_LANES]; 3],
}

impl ContinuationLanes {
    /// The continuation of lane `lane`, or `None` where its density is zero.
    #[inline]
    fn continuation(&self, lane: usize) -> Option<Continuation> {
        let vector = |lanes: &[[f32; CONTINUATION_LANES]; 3]| Vec3::new(lanes[0][lane], lanes[1][lane], lanes[2][lane]);
        let pdf = self.pdf[lane];
        (pdf > 0.0).then(|| Continuation { wi: vector(&self.wi), pdf, origin: vector(&self.origin) })
    }
}

/// [`Lambertian::sample`](crate::material::Lambertian::sample) and the offset of the ray's
/// origin in each lane, as plain loops over the lanes: the scalar functions, inlined, so each
/// operation is the scalar one, in its order.
#[multiversion(targets(
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2+avx512f+avx512bw+avx512cd+avx512dq+avx512vl",
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2"
))]
pub(crate) fn draw_continuations(vertices: &VertexLanes, drawn: &mut ContinuationLanes) {
    let [point, point_error, surface_normal] = &vertices.surface;
    for lane in 0..CONTINUATION_LANES {
        let at = |lanes: &[[f32; CONTINUATION_LANES]; 3]| [lanes[0][lane], lanes[1][lane], lanes[2][lane]];
        let local = sample_cosine_hemisphere(Vec2::new(vertices.u[0][lane], vertices.u[1][lane]));
        let wi = Frame::from_normal(Vec3::from_array(at(&vertices.normal))).world_from_local(local);
        let origin = offset_ray_origin_lane(at(point), at(point_error), at(surface_normal), wi.to_array());
        for axis in 0..3 {
            drawn.wi[axis][lane] = wi[axis];
            drawn.origin[axis][lane] = origin[axis];
        }
        drawn.pdf[lane] = cosine_hemisphere_pdf(local.z);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::Lambertian;
    use crate::offset::offset_ray_origin;
    use crate::sampler::SampleStream;
    use crate::Rgb;

    /// What the reference integrator computes for `vertex`, one vertex at a time.
    fn scalar(vertex: &DiffuseVertex) -> Option<Continuation> {
        let sample = Lambertian { albedo: Rgb::ONE }.sample(vertex.normal, vertex.u)?;
        let origin = offset_ray_origin(vertex.point, vertex.point_error, vertex.surface_normal, sample.wi);
        Some(Continuation { wi: sample.wi, pdf: sample.pdf, origin })
    }

    fn bits(continuation: Option<Continuation>) -> Option<[u32; 7]> {
        continuation.map(|c| {
            let [x, y, z] = c.wi.to_array().map(f32::to_bits);
            let [ox, oy, oz] = c.origin.to_array().map(f32::to_bits);
            [x, y, z, c.pdf.to_bits(), ox, oy, oz]
        })
    }

    /// Every lane gives the scalar continuation bit for bit: random vertices at every scale, and
    /// the cases where the scalar code branches (the disk's centre and rim, each octant, normals
    /// along the axes and exactly opposite +z, where the frame's sign flips), in groups of every
    /// size the last, partial group can have.
    #[test]
    fn lanes_draw_the_scalar_continuations_bit_for_bit() {
        let mut stream = SampleStream::new(0x5eed, 17, 0);
        let mut vertices = Vec::new();
        let axes = [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z];
        let corner_u =
            [(0.5, 0.5), (1.0, 0.5), (0.0, 0.5), (0.5, 1.0), (0.5, 0.0), (1.0, 1.0), (0.0, 0.0), (0.75, 0.5)];
        for normal in axes {
            for (ux, uy) in corner_u {
                let point = Vec3::new(0.25, -3.0, 7.5);
                vertices.push(DiffuseVertex {
                    normal,
                    u: Vec2::new(ux, uy),
                    point,
                    point_error: point.abs() * 1e-7,
                    surface_normal: -normal,
                });
            }
        }
        for _ in 0..4000 {
            let unit = |stream: &mut SampleStream| {
                let z = 2.0 * stream.next_1d() - 1.0;
                let phi = std::f32::consts::TAU * stream.next_1d();
                let radius = (1.0 - z * z).max(0.0).sqrt();
                Vec3::new(radius * phi.cos(), radius * phi.sin(), z).normalize()
            };
            let (normal, surface_normal) = (unit(&mut stream), unit(&mut stream));
            let scale = 10f32.powi((stream.next_1d() * 12.0) as i32 - 6);
            let point = Vec3::new(stream.next_1d() - 0.5, stream.next_1d() - 0.5, stream.next_1d() - 0.5) * scale;
            let u = Vec2::new(stream.next_1d(), stream.next_1d());
            vertices.push(DiffuseVertex { normal, u, point, point_error: point.abs() * 4e-7, surface_normal });
        }
        let expected: Vec<_> = vertices.iter().map(|vertex| bits(scalar(vertex))).collect();
        assert!(expected.iter().any(Option::is_none), "the rim's grazing draws are among the cases");
        // Storage for fewer than all, so that pushing grows it, and reused: every count leaves
        // stale lanes behind for the next.
        let mut continuations = DiffuseContinuations::with_capacity(CONTINUATION_LANES + 1);
        for count in (vertices.len() - CONTINUATION_LANES)..=vertices.len() {
            continuations.clear();
            vertices[..count].iter().for_each(|vertex| continuations.push(vertex));
            continuations.draw();
            for (index, vertex) in vertices[..count].iter().enumerate() {
                assert_eq!(
                    bits(continuations.continuation(index)),
                    expected[index],
                    "vertex {index} of {count}: {vertex:?}"
                );
            }
        }
    }
}
