//! Robust spawning of rays from surfaces (Pharr, Jakob and Humphreys, pbrt 4th ed., section 6.8).
//!
//! A hit point computed from barycentrics carries a rounding error that is bounded per axis by
//! gamma(7) (|b0 p0| + |b1 p1| + |b2 p2|). Moving the origin along the geometric normal by just
//! more than that bound puts it provably on the correct side of the surface, at every scale of
//! the scene, with no fixed epsilon.

use glam::Vec3;

/// gamma(n) = n eps / (1 - n eps) with eps = 2^-24, the bound on the relative error of n
/// floating-point operations (Higham 2002).
#[must_use]
pub const fn gamma(operations: i32) -> f32 {
    let epsilon = f32::EPSILON * 0.5;
    (operations as f32 * epsilon) / (1.0 - operations as f32 * epsilon)
}

/// The point at barycentrics `barycentric` on a triangle, and its absolute error bound per axis.
#[must_use]
pub fn interpolate_with_error(vertices: &[Vec3; 3], barycentric: Vec3) -> (Vec3, Vec3) {
    let [first, second, third] =
        [vertices[0] * barycentric.x, vertices[1] * barycentric.y, vertices[2] * barycentric.z];
    let point = first + second + third;
    let error = (first.abs() + second.abs() + third.abs()) * gamma(7);
    (point, error)
}

/// A ray origin just off the surface at `point`, on the side that `direction` leaves toward.
#[must_use]
pub fn offset_ray_origin(point: Vec3, point_error: Vec3, normal: Vec3, direction: Vec3) -> Vec3 {
    let distance = normal.abs().dot(point_error);
    // -(n d) and n (-d) are the same float (rounding is symmetric), so the side is chosen on the
    // scalar, where it compiles to a select.
    let signed_distance = if direction.dot(normal) < 0.0 { -distance } else { distance };
    let offset = normal * signed_distance;
    let moved = point + offset;
    // Round away from the surface so that the addition itself cannot land back on it.
    Vec3::from_array(std::array::from_fn(|axis| next_float_toward(moved[axis], offset[axis])))
}

/// [`offset_ray_origin`] on one lane's coordinates, for code that offsets many origins at once:
/// its operations in its order (`Vec3::dot` adds x, y, z from the left), so the same bits.
#[inline(always)]
#[must_use]
pub(crate) fn offset_ray_origin_lane(
    point: [f32; 3],
    point_error: [f32; 3],
    normal: [f32; 3],
    direction: [f32; 3],
) -> [f32; 3] {
    let distance =
        normal[0].abs() * point_error[0] + normal[1].abs() * point_error[1] + normal[2].abs() * point_error[2];
    let side = direction[0] * normal[0] + direction[1] * normal[1] + direction[2] * normal[2];
    let signed_distance = if side < 0.0 { -distance } else { distance };
    std::array::from_fn(|axis| {
        let offset = normal[axis] * signed_distance;
        next_float_toward(point[axis] + offset, offset)
    })
}

/// `value` moved to the next float in the direction of `toward`'s sign: [`f32::next_up`] when
/// `toward` is positive, [`f32::next_down`] when it is negative, `value` itself when it is zero
/// or NaN. The signs of a ray's offset are as good as random, so the step is computed on the bits
/// with masks: `if`s here compile to branches, which then mispredict.
#[must_use]
pub fn next_float_toward(value: f32, toward: f32) -> f32 {
    const SIGN: u32 = 0x8000_0000;
    const INFINITY: u32 = 0x7F80_0000;
    let mask = |condition: bool| u32::from(condition).wrapping_neg();
    let bits = value.to_bits();
    let (up, down) = (toward > 0.0, toward < 0.0);
    // A zero that moves steps as +0 upward and as -0 downward, so that either reaches the
    // smallest subnormal of the step's sign.
    let is_zero = mask(bits & !SIGN == 0) & mask(up | down);
    let start = (bits & !is_zero) | (mask(down) & SIGN & is_zero);
    // Floats of one sign are ordered as their bits: upward is +1 on a positive float's bits and
    // -1 on a negative one's, downward the opposite, and no step at all is 0. (Whether `toward`
    // is 0 is a coin toss on axis-aligned walls, so it only ever enters through the step.)
    let step = u32::from(up).wrapping_sub(u32::from(down));
    let negative = mask(start & SIGN != 0);
    let stepped = start.wrapping_add((step ^ negative).wrapping_sub(negative));
    // A NaN stays, and so does an infinity stepped outward (its next bits are a NaN's).
    let keep = mask((bits & !SIGN > INFINITY) | (stepped & !SIGN > INFINITY));
    f32::from_bits((bits & keep) | (stepped & !keep))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::mix64;

    #[test]
    fn offset_origins_lie_strictly_on_the_chosen_side_at_every_scale() {
        for scale in [1e-6f32, 1.0, 1e6] {
            let vertices =
                [Vec3::new(1.0, 2.0, 3.0) * scale, Vec3::new(4.0, 2.5, 3.0) * scale, Vec3::new(1.5, 6.0, 3.0) * scale];
            let normal = Vec3::Z;
            for i in 1..100 {
                let b1 = i as f32 / 101.0;
                let barycentric = Vec3::new(1.0 - b1 * 0.5 - b1 * 0.3, b1 * 0.5, b1 * 0.3);
                let (point, error) = interpolate_with_error(&vertices, barycentric);
                let above = offset_ray_origin(point, error, normal, Vec3::new(0.1, 0.0, 1.0));
                let below = offset_ray_origin(point, error, normal, Vec3::new(0.1, 0.0, -1.0));
                assert!(above.z > 3.0 * scale && below.z < 3.0 * scale, "scale {scale}");
            }
        }
    }

    #[test]
    fn next_float_toward_is_next_up_or_next_down() {
        let mut values = vec![
            0.0f32,
            -0.0,
            1.0,
            -1.0,
            f32::MIN_POSITIVE,
            -f32::MIN_POSITIVE,
            f32::from_bits(1),
            f32::from_bits(0x8000_0001),
            f32::MAX,
            f32::MIN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            f32::from_bits(0x7FFF_FFFF),
            f32::from_bits(0xFF80_0001),
        ];
        // Every exponent, both signs: random bit patterns from the samplers' own mixer.
        values.extend((0..20_000).map(|index| f32::from_bits(mix64(index) as u32)));
        for value in values {
            let bits = |toward: f32| next_float_toward(value, toward).to_bits();
            assert_eq!(bits(0.5), value.next_up().to_bits(), "{value:e} up");
            assert_eq!(bits(-2.0), value.next_down().to_bits(), "{value:e} down");
            assert_eq!(bits(f32::MIN_POSITIVE), value.next_up().to_bits(), "{value:e} up");
            for still in [0.0, -0.0, f32::NAN] {
                assert_eq!(bits(still), value.to_bits(), "{value:e} still");
            }
        }
    }
}
