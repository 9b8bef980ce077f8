//! Watertight ray-triangle intersection (Woop, Benthin and Wald 2013).
//!
//! obvhs's own `RtTriangle::intersect` lets rays slip through shared edges, which makes a closed
//! scene leak light. This test shears the ray to +z once per ray, so that two triangles sharing an
//! edge compute the edge function from the very same floating-point inputs: a ray through the
//! edge hits at least one of them. Ties (an edge function exactly 0) are redone in f64, as the
//! paper prescribes.

use glam::{Vec3, Vec3A};

/// A ray prepared for the watertight test: the dominant axis and the shear.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearedRay {
    origin: Vec3A,
    /// The axis of the direction's largest component, which the shear maps to +z.
    axis_z: u8,
    shear_x: f32,
    shear_y: f32,
    shear_z: f32,
}

/// The axes that the shear maps to x, y and z, for each dominant axis z.
const CYCLIC_SHIFT: [[usize; 3]; 3] = [[1, 2, 0], [2, 0, 1], [0, 1, 2]];

impl ShearedRay {
    /// Prepares a ray; `direction` need not be normalised, and t is measured in its length.
    #[inline]
    #[must_use]
    pub fn new(origin: Vec3, direction: Vec3) -> Self {
        let axis_z = dominant_axis(direction.to_array());
        // The paper also swaps x and y when looking down -z, to keep the winding; intersection
        // here is two-sided, and the swap only flips the sign of every edge function at once,
        // which changes neither t nor the barycentrics. Without it the axes are a cyclic shift,
        // known at compile time in `intersect_along`. The components are picked by indexing,
        // not by `if` or `match`, which LLVM compiles to branches here.
        let components = direction.to_array();
        let [shear_x, shear_y, shear_z] = shear(CYCLIC_SHIFT[usize::from(axis_z)].map(|axis| components[axis]));
        Self { origin: origin.into(), axis_z, shear_x, shear_y, shear_z }
    }
}

/// The axis of `direction`'s largest magnitude, ties to the later axis, computed from the
/// compares without branching: on incoherent rays an if-chain here costs about three mispredicted
/// branches in four rays (cachegrind's branch simulation, diffuse rays on a large mesh).
#[inline(always)]
#[must_use]
pub(crate) fn dominant_axis(direction: [f32; 3]) -> u8 {
    let [x, y, z] = direction.map(f32::abs);
    let x_beats_y = x > y;
    let x_largest = x_beats_y & (x > z);
    let y_largest = !x_beats_y & (y > z);
    2 - 2 * u8::from(x_largest) - u8::from(y_largest)
}

/// The shear factors of a direction given along its ray's axes x, y, z (z the dominant one): x
/// and y lose `x / z` and `y / z` times z, and z is scaled by `1 / z`.
#[inline(always)]
#[must_use]
pub(crate) fn shear([along_x, along_y, along_z]: [f32; 3]) -> [f32; 3] {
    [along_x / along_z, along_y / along_z, 1.0 / along_z]
}

impl ShearedRay {
    /// The ray that [`Self::new`] prepares from `origin` and a direction of dominant axis
    /// `axis_z` and shear factors `shear`, computed elsewhere (by a packet's lanes).
    #[inline]
    #[must_use]
    pub(crate) fn from_parts(origin: Vec3, axis_z: u8, [shear_x, shear_y, shear_z]: [f32; 3]) -> Self {
        Self { origin: origin.into(), axis_z, shear_x, shear_y, shear_z }
    }

    /// The axes that the shear maps to x, y and z (z the direction's dominant one), in the
    /// order the scalar test uses them.
    #[inline]
    #[must_use]
    pub fn axes(&self) -> [usize; 3] {
        CYCLIC_SHIFT[usize::from(self.axis_z)]
    }
}

/// A triangle's three vertices, packed (36 bytes, not 48 as three `Vec3A`): the BVH stores one
/// per slot, and on large meshes loading them is the traversal's largest single cost.
#[derive(Clone, Copy, Debug)]
pub struct TriangleVertices(pub [Vec3; 3]);

/// Where a ray meets a triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    /// Distance along the ray in units of its direction's length.
    pub t: f32,
    /// Barycentric weights of the three vertices, summing to one.
    pub barycentric: Vec3,
}

impl TriangleVertices {
    /// The hit of `ray` with this triangle in (0, `t_max`), from either side.
    #[inline]
    #[must_use]
    pub fn intersect(&self, ray: &ShearedRay, t_max: f32) -> Option<TriangleHit> {
        // One branch per test, the same for every triangle a ray meets, so it predicts well;
        // inside, every axis is a constant and no component is indexed at run time.
        match ray.axis_z {
            0 => self.intersect_along::<1, 2, 0>(ray, t_max),
            1 => self.intersect_along::<2, 0, 1>(ray, t_max),
            _ => self.intersect_along::<0, 1, 2>(ray, t_max),
        }
    }

    /// [`Self::intersect`] for a ray whose dominant axis is `Z`, with `X` and `Y` the other two
    /// as [`ShearedRay::axes`] gives them.
    #[inline(always)]
    pub(crate) fn intersect_along<const X: usize, const Y: usize, const Z: usize>(
        &self,
        ray: &ShearedRay,
        t_max: f32,
    ) -> Option<TriangleHit> {
        let [a, b, c] = self.0.map(|vertex| (Vec3A::from(vertex) - ray.origin).to_array());
        let (ax, ay) = (a[X] - ray.shear_x * a[Z], a[Y] - ray.shear_y * a[Z]);
        let (bx, by) = (b[X] - ray.shear_x * b[Z], b[Y] - ray.shear_y * b[Z]);
        let (cx, cy) = (c[X] - ray.shear_x * c[Z], c[Y] - ray.shear_y * c[Z]);
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        // The tests below combine their compares with `|` and `&`, not `||` and `&&`: one branch
        // each instead of a chain, whose outcome on incoherent rays the predictor cannot learn.
        if (u == 0.0) | (v == 0.0) | (w == 0.0) {
            let (ax, ay, bx, by, cx, cy) =
                (f64::from(ax), f64::from(ay), f64::from(bx), f64::from(by), f64::from(cx), f64::from(cy));
            u = (cx * by - cy * bx) as f32;
            v = (ax * cy - ay * cx) as f32;
            w = (bx * ay - by * ax) as f32;
        }
        // Outside where some edge function is negative and another positive, asked of the
        // smallest and the largest: two `min`s, two `max`es and two compares, fewer instructions
        // than six compares and their `or`s (LLVM branches on each half either way).
        let smallest = smaller(smaller(u, v), w);
        let largest = larger(larger(u, v), w);
        if (smallest < 0.0) & (largest > 0.0) {
            return None;
        }
        let determinant = u + v + w;
        if determinant == 0.0 {
            return None;
        }
        let az = ray.shear_z * a[Z];
        let bz = ray.shear_z * b[Z];
        let cz = ray.shear_z * c[Z];
        let scaled_t = u * az + v * bz + w * cz;
        let t = scaled_t / determinant;
        if !((t > 0.0) & (t < t_max)) {
            return None;
        }
        // Reject t within its own rounding error of zero (pbrt 4th ed., section 6.8.7): from an
        // origin on the triangle's plane, rounding alone can put a hit at a tiny positive t.
        let magnitude = |values: [f32; 3]| f64::from(values.map(f32::abs).into_iter().fold(0.0, larger));
        let delta_t = t_error_bound(
            [magnitude([ax, bx, cx]), magnitude([ay, by, cy]), magnitude([az, bz, cz]), magnitude([u, v, w])],
            f64::from(determinant),
            f64::from(f32::EPSILON) * 0.5,
        );
        if f64::from(t) <= delta_t && !self.in_front_in_f64::<X, Y, Z>(ray) {
            // The f32 bound cannot tell this t from zero. It is loose on large triangles: a ray
            // leaving a wall 0.007 above a 1024-wide floor meets the floor at t = 0.015 with a
            // bound of 0.028, and rejecting it let the ray through the floor (found against
            // Embree on 500 000 rays). In f64 the same bound is 2^29 times tighter, so only t
            // within rounding of zero (an origin on the plane) is still rejected.
            return None;
        }
        // The f32 t is the one reported, also where f64 decided: whether a hit is accepted then
        // depends on `t_max` only through that t, so that a closest-hit query keeps the same hit
        // whatever order it tests the triangles in (an f64 distance, which for a grazing ray can
        // differ from the f32 one by 1e-4 of it, would let a triangle lying between the two win
        // or lose by the order).
        let inverse = 1.0 / determinant;
        Some(TriangleHit { t, barycentric: Vec3::new(u * inverse, v * inverse, w * inverse) })
    }

    /// True when the hit distance, recomputed in f64 from the same inputs and the same sheared
    /// frame, is provably positive by the f64 version of the bound above; the inside test stays
    /// the f32 one (the watertight decision).
    #[cold]
    fn in_front_in_f64<const X: usize, const Y: usize, const Z: usize>(&self, ray: &ShearedRay) -> bool {
        let origin = ray.origin.to_array().map(f64::from);
        let [a, b, c] =
            self.0.map(|vertex| std::array::from_fn::<f64, 3, _>(|axis| f64::from(vertex[axis]) - origin[axis]));
        let (shear_x, shear_y, shear_z) = (f64::from(ray.shear_x), f64::from(ray.shear_y), f64::from(ray.shear_z));
        let (ax, ay) = (a[X] - shear_x * a[Z], a[Y] - shear_y * a[Z]);
        let (bx, by) = (b[X] - shear_x * b[Z], b[Y] - shear_y * b[Z]);
        let (cx, cy) = (c[X] - shear_x * c[Z], c[Y] - shear_y * c[Z]);
        let u = cx * by - cy * bx;
        let v = ax * cy - ay * cx;
        let w = bx * ay - by * ax;
        let determinant = u + v + w;
        if determinant == 0.0 {
            return false;
        }
        let (az, bz, cz) = (shear_z * a[Z], shear_z * b[Z], shear_z * c[Z]);
        let t = (u * az + v * bz + w * cz) / determinant;
        let magnitude = |values: [f64; 3]| values.map(f64::abs).into_iter().fold(0.0, f64::max);
        let delta_t = t_error_bound(
            [magnitude([ax, bx, cx]), magnitude([ay, by, cy]), magnitude([az, bz, cz]), magnitude([u, v, w])],
            determinant,
            f64::EPSILON * 0.5,
        );
        t > delta_t && (t as f32) > 0.0
    }
}

/// `a` if it is larger, else `b`: one `max` instruction (`f32::max` also orders NaN, which costs
/// a compare and a blend; the slab distances, edge functions and magnitudes compared with it are
/// only NaN for a NaN ray, which the renderer never traces).
#[inline(always)]
pub(crate) fn larger(a: f32, b: f32) -> f32 {
    if a > b {
        a
    } else {
        b
    }
}

/// `a` if it is smaller, else `b`: one `min` instruction.
#[inline(always)]
pub(crate) fn smaller(a: f32, b: f32) -> f32 {
    if a < b {
        a
    } else {
        b
    }
}

/// The bound on the rounding error of the watertight test's t (pbrt 4th ed., section 6.8.7),
/// for a test computed with unit roundoff `unit_roundoff` (2^-24 in f32, 2^-53 in f64), from
/// the largest magnitudes of the sheared x, y and z of the three vertices and of the three edge
/// functions. The bound itself is evaluated in f64, which only makes it more accurate.
fn t_error_bound(maxima: [f64; 4], determinant: f64, unit_roundoff: f64) -> f64 {
    let [max_x, max_y, max_z, max_edge] = maxima;
    let gamma = |operations: f64| operations * unit_roundoff / (1.0 - operations * unit_roundoff);
    let delta_z = gamma(3.0) * max_z;
    let delta_x = gamma(5.0) * (max_x + max_z);
    let delta_y = gamma(5.0) * (max_y + max_z);
    let delta_edge = 2.0 * (gamma(2.0) * max_x * max_y + delta_y * max_x + delta_x * max_y);
    3.0 * (gamma(3.0) * max_edge * max_z + delta_edge * max_z + delta_z * max_edge) / determinant.abs()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> [TriangleVertices; 2] {
        let corners = [
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(-1.0, 1.0, 0.0),
        ];
        [TriangleVertices([corners[0], corners[1], corners[2]]), TriangleVertices([corners[0], corners[2], corners[3]])]
    }

    #[test]
    fn hits_report_distance_and_barycentrics_that_rebuild_the_point() {
        let [first, _] = square();
        let origin = Vec3::new(0.5, -0.25, 2.0);
        let direction = Vec3::new(0.0, 0.0, -1.0);
        let hit = first.intersect(&ShearedRay::new(origin, direction), f32::INFINITY).expect("hit");
        assert!((hit.t - 2.0).abs() < 1e-6);
        let point = first.0[0] * hit.barycentric.x + first.0[1] * hit.barycentric.y + first.0[2] * hit.barycentric.z;
        assert!((point - (origin + direction * hit.t)).length() < 1e-6);
        // From behind, too: triangles are two-sided for intersection.
        let behind = first.intersect(&ShearedRay::new(Vec3::new(0.5, -0.25, -2.0), Vec3::Z), 10.0);
        assert!(behind.is_some());
        // Beyond t_max there is no hit.
        assert!(first.intersect(&ShearedRay::new(origin, direction), 1.5).is_none());
    }

    #[test]
    fn a_hit_close_to_the_origin_on_a_large_triangle_is_kept() {
        // Ray 84351 of `pathlab bench-rays` on the 1M-triangle mesh (diffuse rays): it leaves
        // the back wall 0.0069 above the floor; Embree hits the floor at t = 0.0150863, the
        // f32 bound on t alone (0.028) would reject it.
        let floor = TriangleVertices([
            Vec3::new(-512.0, 0.0, -512.0),
            Vec3::new(512.0, 0.0, 512.0),
            Vec3::new(512.0, 0.0, -512.0),
        ]);
        let origin = Vec3::new(-455.696_23, 0.006_896_973, -511.999_63);
        let direction = Vec3::new(-0.582_961_86, -0.457_166_58, 0.671_680_1);
        let hit = floor.intersect(&ShearedRay::new(origin, direction), f32::INFINITY).expect("the floor is hit");
        assert!((hit.t - 0.015_086_345).abs() < 1e-6, "t = {}", hit.t);
        // From exactly on the plane there is still no hit at t ~ 0.
        let on_plane = Vec3::new(-455.696_23, 0.0, -511.5);
        assert!(floor.intersect(&ShearedRay::new(on_plane, direction), f32::INFINITY).is_none());
    }

    #[test]
    fn triangles_without_area_are_never_hit() {
        // Collinear vertices, and all three at one point: rays through them, along them and
        // past them, bounded or not, find nothing.
        let line = TriangleVertices([Vec3::new(-1.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(3.0, 0.0, 0.0)]);
        let point = TriangleVertices([Vec3::new(0.5, 0.0, 0.0); 3]);
        for (origin, direction) in [
            (Vec3::new(0.5, 0.0, 2.0), Vec3::new(0.0, 0.0, -1.0)),
            (Vec3::new(0.5, 1.0, 1.0), Vec3::new(0.0, -1.0, -1.0)),
            (Vec3::new(-3.0, 0.0, 0.0), Vec3::X),
            (Vec3::new(0.25, 0.5, 2.0), Vec3::new(0.0, 0.0, -1.0)),
        ] {
            let ray = ShearedRay::new(origin, direction);
            for t_max in [f32::INFINITY, f32::MAX, 10.0] {
                assert!(line.intersect(&ray, t_max).is_none(), "the line from {origin} along {direction}");
                assert!(point.intersect(&ray, t_max).is_none(), "the point from {origin} along {direction}");
            }
        }
    }

    #[test]
    fn rays_through_the_shared_diagonal_never_slip_through() {
        let triangles = square();
        let mut misses = 0;
        for i in 0..20_000 {
            // Points exactly on the diagonal x = y, from many origins and slants.
            let s = -0.999 + 1.998 * (i as f32 / 20_000.0);
            let target = Vec3::new(s, s, 0.0);
            let origin = Vec3::new(0.37 * (i as f32).sin(), 0.61 * (i as f32 * 1.3).cos(), 1.0 + (i % 7) as f32);
            let ray = ShearedRay::new(origin, target - origin);
            if triangles.iter().all(|triangle| triangle.intersect(&ray, f32::INFINITY).is_none()) {
                misses += 1;
            }
        }
        assert_eq!(misses, 0);
    }
}
