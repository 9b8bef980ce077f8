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
    let mut offset = normal * distance;
    if direction.dot(normal) < 0.0 {
        offset = -offset;
    }
    let moved = point + offset;
    // Round away from the surface so that the addition itself cannot land back on it.
    Vec3::from_array(std::array::from_fn(|axis| {
        if offset[axis] > 0.0 {
            next_float_up(moved[axis])
        } else if offset[axis] < 0.0 {
            next_float_down(moved[axis])
        } else {
            moved[axis]
        }
    }))
}

/// The smallest float greater than `value`.
#[must_use]
pub fn next_float_up(value: f32) -> f32 {
    if value.is_infinite() && value > 0.0 {
        return value;
    }
    let value = if value == -0.0 { 0.0 } else { value };
    let bits = value.to_bits();
    let next = if value >= 0.0 { bits + 1 } else { bits - 1 };
    f32::from_bits(next)
}

/// The largest float less than `value`.
#[must_use]
pub fn next_float_down(value: f32) -> f32 {
    -next_float_up(-value)
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn next_float_steps_one_ulp() {
        assert_eq!(next_float_up(1.0), 1.0 + f32::EPSILON);
        assert_eq!(next_float_down(1.0), 1.0 - f32::EPSILON / 2.0);
        assert!(next_float_up(-0.0) > 0.0);
    }
}
