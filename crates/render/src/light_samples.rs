//! The light samples of a bounce, sixteen at a time in lanes: what
//! [`Lights::sample`] draws at each shading point, computed for many points at once.
//!
//! One light sample is a chain of dependent operations: the pick's binary search over the
//! emitters, then the point on the triangle (a square root), the distance (a second one), the
//! direction (a division) and the density (two more). Drawn one vertex at a time inside the
//! shading loop, that chain waited on itself vertex after vertex, and on scenes whose lights are
//! thousands of triangles (the Veach scene's spheres) on the search's loads as well. Here the
//! wavefront's shading stage first queues the shading points of its bounce in [`LightSamples`],
//! which picks and samples them in lanes, written as plain loops over arrays that LLVM compiles
//! to AVX-512 (or AVX2) passes with selects for the branches; the shading loop then reads each
//! sample back (`docs/performance.md` has the gain). The paths in lanes (`lane_paths.rs`) run
//! the same kernel, [`draw_light_samples`], on the lanes their paths already sit in.
//!
//! Each lane runs [`Lights::sample`]'s operations in its order: the pick is
//! [`Distribution1d::sample`]'s ([`Distribution1d::sample_lanes`]), the point is
//! [`interpolate_with_error`] of [`sample_uniform_triangle`], and the density is
//! [`solid_angle_from_area_pdf`]. IEEE arithmetic, square root and division give the same bits in
//! a vector lane as in a scalar register, and Rust never fuses a multiply and an add, so a sample
//! drawn here is bit for bit the one the reference integrator draws. A lane that picks the
//! environment gets the scalar sample of the sky, written over its lane after the pass.
//!
//! [`Distribution1d::sample`]: crate::distribution::Distribution1d::sample
//! [`Distribution1d::sample_lanes`]: crate::distribution::Distribution1d::sample_lanes

use glam::{Vec2, Vec3};
use multiversion::multiversion;

use crate::distribution::Distribution1d;
use crate::lane_groups::{set_vector, vector_in, LaneGroups};
use crate::light::{Emitter, LightSample, Lights};
use crate::offset::interpolate_with_error;
use crate::sampling::{sample_uniform_triangle, solid_angle_from_area_pdf};
use crate::strategy::LightPick;

/// Light samples computed together.
const LIGHT_LANES: usize = 16;

/// The most emitting triangles for which each emitter is written into the lanes that picked
/// it, rather than each lane's emitter copied into its lane.
const FEW_EMITTERS: usize = 8;

/// The light samples of one bounce, sixteen to a group of lanes.
#[derive(Clone, Debug, Default)]
pub(crate) struct LightSamples {
    /// The shading points and their numbers, coordinate by coordinate, and the samples drawn.
    groups: LaneGroups<PointLanes, SampleLanes, LIGHT_LANES>,
}

impl LightSamples {
    /// Storage for `capacity` samples.
    pub(crate) fn with_capacity(capacity: usize) -> Self {
        Self { groups: LaneGroups::with_capacity(capacity) }
    }

    /// Forgets every queued point.
    pub(crate) fn clear(&mut self) {
        self.groups.clear();
    }

    /// Queues a light sample for shading point `reference` with the vertex's numbers `pick_u`
    /// and `point_u`, as the one of index the number of samples queued before it.
    #[inline]
    pub(crate) fn push(&mut self, reference: Vec3, pick_u: f32, point_u: Vec2) {
        self.groups.push(|lanes, lane| {
            set_vector(&mut lanes.reference, lane, reference);
            lanes.pick_u[lane] = pick_u;
            lanes.point_u[0][lane] = point_u.x;
            lanes.point_u[1][lane] = point_u.y;
        });
    }

    /// Draws every queued sample: `lights.sample(pick, reference, pick_u, point_u)` for each.
    pub(crate) fn draw(&mut self, lights: &Lights, pick: LightPick) {
        let Some(distribution) = lights.distribution(pick) else {
            self.groups.compute(|_, samples| samples.pdf = [0.0; LIGHT_LANES]);
            return;
        };
        let emitters = lights.emitters();
        if emitters.is_empty() {
            // Only a sky: every lane picks it.
            self.groups.compute(|points, samples| {
                samples.pick_probability = distribution.sample_lanes(&points.pick_u).1;
                samples.environment = [true; LIGHT_LANES];
            });
        } else {
            self.groups.compute(|points, samples| draw_light_samples(distribution, emitters, points, samples));
        }
        if lights.environment().is_some() {
            self.sample_environment(lights);
        }
    }

    /// Writes the scalar sample of the sky over each lane that picked it.
    fn sample_environment(&mut self, lights: &Lights) {
        for index in 0..self.groups.len() {
            let (points, lane) = self.groups.input(index);
            let reference = vector_in(&points.reference, lane);
            let point_u = Vec2::new(points.point_u[0][lane], points.point_u[1][lane]);
            let (samples, lane) = self.groups.output_mut(index);
            if samples.environment[lane] {
                let sample = lights.sample_environment(reference, samples.pick_probability[lane], point_u);
                samples.set(lane, sample.as_ref());
            }
        }
    }

    /// The sample [`Self::draw`] drew for the `index`-th queued point, or `None` where
    /// [`Lights::sample`] gives none.
    #[inline]
    pub(crate) fn sample(&self, index: usize) -> Option<LightSample> {
        let (samples, lane) = self.groups.output(index);
        samples.sample(lane)
    }
}

/// The inputs of sixteen light samples, coordinate by coordinate (structure of arrays).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct PointLanes {
    /// The shading points.
    pub(crate) reference: [[f32; LIGHT_LANES]; 3],
    /// The numbers that pick the light.
    pub(crate) pick_u: [f32; LIGHT_LANES],
    /// The numbers that place the point on it.
    pub(crate) point_u: [[f32; LIGHT_LANES]; 2],
}

/// Sixteen light samples, coordinate by coordinate: the fields of [`LightSample`].
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct SampleLanes {
    /// The points on the lights.
    pub(crate) point: [[f32; LIGHT_LANES]; 3],
    /// Their rounding-error bounds.
    pub(crate) point_error: [[f32; LIGHT_LANES]; 3],
    /// The lights' normals there.
    pub(crate) normal: [[f32; LIGHT_LANES]; 3],
    /// The radiance arriving from each.
    pub(crate) radiance: [[f32; LIGHT_LANES]; 3],
    /// The unit directions toward them.
    pub(crate) wi: [[f32; LIGHT_LANES]; 3],
    /// The distances to them.
    pub(crate) distance: [f32; LIGHT_LANES],
    /// The densities in solid angle; 0 where there is no sample.
    pub(crate) pdf: [f32; LIGHT_LANES],
    /// Lanes that picked the environment, sampled after the pass.
    pub(crate) environment: [bool; LIGHT_LANES],
    /// The pick's probability in each lane.
    pub(crate) pick_probability: [f32; LIGHT_LANES],
}

impl SampleLanes {
    /// Lane `lane`'s sample, or `None` where its density is zero.
    #[inline]
    fn sample(&self, lane: usize) -> Option<LightSample> {
        let vector = |lanes| vector_in(lanes, lane);
        let pdf = self.pdf[lane];
        (pdf > 0.0).then(|| LightSample {
            point: vector(&self.point),
            point_error: vector(&self.point_error),
            normal: vector(&self.normal),
            radiance: vector(&self.radiance),
            wi: vector(&self.wi),
            distance: self.distance[lane],
            pdf,
        })
    }

    /// Writes `sample` (or its absence) over lane `lane`.
    fn set(&mut self, lane: usize, sample: Option<&LightSample>) {
        let Some(sample) = sample else {
            self.pdf[lane] = 0.0;
            return;
        };
        set_vector(&mut self.point, lane, sample.point);
        set_vector(&mut self.point_error, lane, sample.point_error);
        set_vector(&mut self.normal, lane, sample.normal);
        set_vector(&mut self.radiance, lane, sample.radiance);
        set_vector(&mut self.wi, lane, sample.wi);
        self.distance[lane] = sample.distance;
        self.pdf[lane] = sample.pdf;
    }
}

/// [`Lights::sample`] on emitting triangles in each lane, as plain loops over the lanes; a lane
/// that picks the environment is only marked (its density set to zero until it is sampled).
#[multiversion(targets(
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2+avx512f+avx512bw+avx512cd+avx512dq+avx512vl",
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2"
))]
pub(crate) fn draw_light_samples(
    distribution: &Distribution1d,
    emitters: &[Emitter],
    points: &PointLanes,
    samples: &mut SampleLanes,
) {
    let (picked, pick_probability) = distribution.sample_lanes(&points.pick_u);
    samples.pick_probability = pick_probability;
    // The environment, when there is one, is the entry after the emitters; a lane that picked
    // it reads the last emitter, and its result is dropped. The emitters' fields are copied into
    // lanes first: a loop that reads them through each lane's index is not vectorised (so with
    // many emitters each lane's is copied in a scalar loop).
    let last_emitter = emitters.len() - 1;
    let mut vertices = [[[0.0f32; LIGHT_LANES]; 3]; 3];
    let mut area = [0.0f32; LIGHT_LANES];
    if emitters.len() <= FEW_EMITTERS {
        // Each emitter written into the lanes that picked it, as selects in every lane: with a
        // few emitters (the Cornell box has two triangles) cheaper than copying each lane's.
        let select = |lanes: &mut [f32; LIGHT_LANES], chosen: &[bool; LIGHT_LANES], value: f32| {
            for (lane, chosen) in lanes.iter_mut().zip(chosen) {
                *lane = if *chosen { value } else { *lane };
            }
        };
        for (index, emitter) in emitters.iter().enumerate() {
            let chosen: [bool; LIGHT_LANES] =
                std::array::from_fn(|lane| (picked[lane] as usize).min(last_emitter) == index);
            let [first, second, third] = &mut vertices;
            let fields = [
                (first, emitter.vertices[0]),
                (second, emitter.vertices[1]),
                (third, emitter.vertices[2]),
                (&mut samples.normal, emitter.normal),
                (&mut samples.radiance, emitter.radiance),
            ];
            for (lanes, vector) in fields {
                for (coordinate, value) in lanes.iter_mut().zip(vector.to_array()) {
                    select(coordinate, &chosen, value);
                }
            }
            select(&mut area, &chosen, emitter.area);
        }
    } else {
        for lane in 0..LIGHT_LANES {
            let emitter = &emitters[(picked[lane] as usize).min(last_emitter)];
            for (&vertex, lanes) in emitter.vertices.iter().zip(&mut vertices) {
                set_vector(lanes, lane, vertex);
            }
            set_vector(&mut samples.normal, lane, emitter.normal);
            set_vector(&mut samples.radiance, lane, emitter.radiance);
            area[lane] = emitter.area;
        }
    }
    for (environment, &picked) in samples.environment.iter_mut().zip(&picked) {
        *environment = picked as usize > last_emitter;
    }
    for lane in 0..LIGHT_LANES {
        let at = |lanes| vector_in(lanes, lane);
        let point_u = Vec2::new(points.point_u[0][lane], points.point_u[1][lane]);
        // `Lights::sample`'s operations, in its order.
        let triangle = [at(&vertices[0]), at(&vertices[1]), at(&vertices[2])];
        let (point, point_error) = interpolate_with_error(&triangle, sample_uniform_triangle(point_u));
        let to_light = point - at(&points.reference);
        let distance_squared = to_light.length_squared();
        let distance = distance_squared.sqrt();
        let wi = to_light / distance;
        let cos_light = -wi.dot(at(&samples.normal));
        let pdf = solid_angle_from_area_pdf(pick_probability[lane] / area[lane], distance_squared, cos_light);
        let valid = !samples.environment[lane] & (distance > 0.0) & (cos_light > 0.0) & (pdf > 0.0) & pdf.is_finite();
        samples.pdf[lane] = if valid { pdf } else { 0.0 };
        samples.distance[lane] = distance;
        set_vector(&mut samples.point, lane, point);
        set_vector(&mut samples.point_error, lane, point_error);
        set_vector(&mut samples.wi, lane, wi);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::environment::Environment;
    use crate::sampler::SampleStream;
    use crate::Rgb;

    fn bits(sample: Option<LightSample>) -> Option<[u32; 17]> {
        sample.map(|sample| {
            let mut bits = [0; 17];
            let vectors = [sample.point, sample.point_error, sample.normal, sample.radiance, sample.wi];
            for (index, vector) in vectors.iter().enumerate() {
                for axis in 0..3 {
                    bits[3 * index + axis] = vector[axis].to_bits();
                }
            }
            bits[15] = sample.distance.to_bits();
            bits[16] = sample.pdf.to_bits();
            bits
        })
    }

    /// Emitting triangles of every size and orientation, one of zero area, and one whose
    /// radiance is zero in luminance.
    fn emitters(stream: &mut SampleStream) -> Vec<Emitter> {
        let mut emitters = Vec::new();
        for index in 0..9u32 {
            let point = |stream: &mut SampleStream| {
                Vec3::new(stream.next_1d(), stream.next_1d(), stream.next_1d()) * 4.0 - Vec3::splat(2.0)
            };
            let scale = 10f32.powi(index as i32 % 4 - 2);
            let corner = point(stream);
            let vertices = if index == 4 {
                [corner; 3]
            } else {
                [corner, corner + point(stream) * scale, corner + point(stream) * scale]
            };
            let cross = (vertices[1] - vertices[0]).cross(vertices[2] - vertices[0]);
            let normal = cross.normalize_or_zero();
            let radiance =
                if index == 7 { Rgb::new(0.0, 0.0, 3.0) } else { Rgb::new(1.0, 2.0, 0.5) * (index + 1) as f32 };
            emitters.push(Emitter { triangle: index, vertices, normal, area: 0.5 * cross.length(), radiance });
        }
        emitters
    }

    /// Every lane gives `Lights::sample` bit for bit, with many emitters and with few, with and
    /// without a sky (and with a sky alone, and no light at all), by area and by power: shading
    /// points near and far (on the lights' planes and their vertices too), in groups of every
    /// size the last, partial group can have, in storage reused with stale lanes.
    #[test]
    fn lanes_draw_the_scalar_light_samples_bit_for_bit() {
        let mut stream = SampleStream::new(0x11647, 5, 0);
        let emitters = emitters(&mut stream);
        let mut points = Vec::new();
        for emitter in &emitters {
            for vertex in emitter.vertices {
                points.push((vertex, stream.next_1d(), Vec2::new(stream.next_1d(), stream.next_1d())));
            }
        }
        for corner in [0.0, 1.0f32.next_down()] {
            points.push((Vec3::new(0.1, 0.2, 0.3), corner, Vec2::new(corner, corner)));
        }
        for _ in 0..3000 {
            let scale = 10f32.powi((stream.next_1d() * 8.0) as i32 - 3);
            let reference = Vec3::new(stream.next_1d() - 0.5, stream.next_1d() - 0.5, stream.next_1d() - 0.5) * scale;
            points.push((reference, stream.next_1d(), Vec2::new(stream.next_1d(), stream.next_1d())));
        }
        let sky = Environment::constant(Rgb::new(0.2, 0.3, 0.4));
        // Emitters with and without a sky (more than `FEW_EMITTERS`, as many, and two, so that
        // both ways of copying the emitters into lanes are held to it), a sky alone, and no light.
        assert!(emitters.len() > FEW_EMITTERS);
        let triangle_count = emitters.len();
        let cases = [
            (emitters.clone(), None),
            (emitters.clone(), Some(sky.clone())),
            (emitters[..FEW_EMITTERS].to_vec(), None),
            (emitters[2..4].to_vec(), Some(sky.clone())),
            (emitters[..2].to_vec(), None),
            (Vec::new(), Some(sky)),
            (Vec::new(), None),
        ];
        for (emitters, environment) in cases {
            let has_light = !emitters.is_empty() || environment.is_some();
            let lights = Lights::new(emitters.clone(), triangle_count).with_environment(environment, 3.0);
            for pick in [LightPick::Area, LightPick::Power] {
                let expected: Vec<_> = points
                    .iter()
                    .map(|&(reference, pick_u, point_u)| bits(lights.sample(pick, reference, pick_u, point_u)))
                    .collect();
                assert_eq!(expected.iter().any(Option::is_some), has_light);
                let mut samples = LightSamples::with_capacity(LIGHT_LANES + 1);
                for count in (points.len() - LIGHT_LANES)..=points.len() {
                    samples.clear();
                    points[..count]
                        .iter()
                        .for_each(|&(reference, pick_u, point_u)| samples.push(reference, pick_u, point_u));
                    samples.draw(&lights, pick);
                    for (index, point) in points[..count].iter().enumerate() {
                        assert_eq!(
                            bits(samples.sample(index)),
                            expected[index],
                            "{pick:?}, point {index} of {count}: {point:?}"
                        );
                    }
                }
            }
        }
    }
}
