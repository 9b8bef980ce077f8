//! Warps from the unit square to directions and points, each beside its density
//! (pbrt-v4's `util/sampling.h` pairs: `sample_*` and `*_pdf`).
//!
//! Local directions use the shading frame's convention: +z is the normal or the lobe axis.

use std::f32::consts::{FRAC_1_PI, FRAC_PI_4, PI};

use glam::{Vec2, Vec3};

/// 1 / (2 pi).
pub const INV_TWO_PI: f32 = 0.5 * FRAC_1_PI;

/// Shirley and Chiu's concentric map of the square onto the unit disk, area-preserving.
///
/// Each point's angle is pi/4 times the ratio of its smaller coordinate to its larger, turned by
/// a quarter where y is the larger: its sine and cosine then come from
/// [`sin_cos_in_octant`] on [-pi/4, pi/4], swapped for the turn, instead of a call to the
/// library's `sincosf` and its reduction of arbitrary angles.
#[must_use]
pub fn sample_concentric_disk(u: Vec2) -> Vec2 {
    let offset = 2.0 * u - Vec2::ONE;
    if offset == Vec2::ZERO {
        return Vec2::ZERO;
    }
    let x_larger = offset.x.abs() > offset.y.abs();
    let (larger, smaller) = if x_larger { (offset.x, offset.y) } else { (offset.y, offset.x) };
    let (sin, cos) = sin_cos_in_octant(FRAC_PI_4 * (smaller / larger));
    // Where y is the larger the angle is pi/2 - theta: its cosine is sin theta.
    if x_larger {
        Vec2::new(larger * cos, larger * sin)
    } else {
        Vec2::new(larger * sin, larger * cos)
    }
}

/// sin and cos of an angle in [-pi/4, pi/4], within 2^-23 of the library's: Cephes's minimax
/// polynomials for that range (`sinf.c`, `cosf.c`), with no reduction of the argument.
#[inline]
fn sin_cos_in_octant(angle: f32) -> (f32, f32) {
    let square = angle * angle;
    let sin = ((-1.951_529_6e-4 * square + 8.332_161e-3) * square - 1.666_665_5e-1) * square * angle + angle;
    let cos =
        ((2.443_315_7e-5 * square - 1.388_731_6e-3) * square + 4.166_664_6e-2) * square * square - 0.5 * square + 1.0;
    (sin, cos)
}

/// A direction on the +z hemisphere with density cos(theta) / pi (Malley's method): uniform in
/// projected solid angle.
#[must_use]
pub fn sample_cosine_hemisphere(u: Vec2) -> Vec3 {
    let disk = sample_concentric_disk(u);
    let z = (1.0 - disk.length_squared()).max(0.0).sqrt();
    Vec3::new(disk.x, disk.y, z)
}

/// Density of [`sample_cosine_hemisphere`] in solid angle.
#[inline]
#[must_use]
pub fn cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    cos_theta.max(0.0) * FRAC_1_PI
}

/// A direction on the +z hemisphere with uniform density 1 / (2 pi) in solid angle.
#[must_use]
pub fn sample_uniform_hemisphere(u: Vec2) -> Vec3 {
    let z = u.x;
    let radius = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    let (sin, cos) = phi.sin_cos();
    Vec3::new(radius * cos, radius * sin, z)
}

/// Density of [`sample_uniform_hemisphere`] in solid angle, for a direction with this cosine.
#[inline]
#[must_use]
pub fn uniform_hemisphere_pdf(cos_theta: f32) -> f32 {
    if cos_theta > 0.0 {
        INV_TWO_PI
    } else {
        0.0
    }
}

/// A direction around the +z axis with density (n + 1) / (2 pi) cos^n(alpha) (the Phong lobe,
/// inversion method: cos alpha = u^(1 / (n + 1))).
///
/// Computed in f64 with `expm1`, because for n = 10^6 the cosine differs from 1 by less than
/// f32's spacing near 1 and `sqrt(1 - cos^2)` would lose every digit of the sine.
#[must_use]
pub fn sample_phong_lobe(u: Vec2, exponent: f32) -> Vec3 {
    // 1 - u keeps the argument of ln in (0, 1]; ln(1) = 0 gives the axis itself.
    let log_u = (1.0 - f64::from(u.x)).ln();
    let one_minus_cos = -(log_u / (f64::from(exponent) + 1.0)).exp_m1();
    let sin_squared = one_minus_cos * (2.0 - one_minus_cos);
    let sin_alpha = sin_squared.max(0.0).sqrt() as f32;
    let cos_alpha = (1.0 - one_minus_cos) as f32;
    let phi = 2.0 * PI * u.y;
    let (sin_phi, cos_phi) = phi.sin_cos();
    Vec3::new(sin_alpha * cos_phi, sin_alpha * sin_phi, cos_alpha)
}

/// cos^n of the angle between two unit vectors, accurate for huge n: 1 - cos is taken from the
/// chord length, |a - b|^2 / 2, and the power as exp(n ln(1 - that)).
#[must_use]
pub fn cos_power_between(direction: Vec3, axis: Vec3, exponent: f32) -> f32 {
    let cos = direction.dot(axis);
    if cos <= 0.0 {
        return 0.0;
    }
    let chord = (direction - axis).as_dvec3().length_squared();
    let one_minus_cos = (0.5 * chord).min(1.0);
    (f64::from(exponent) * (-one_minus_cos).ln_1p()).exp() as f32
}

/// Density of [`sample_phong_lobe`] in solid angle, given cos^n(alpha).
#[inline]
#[must_use]
pub fn phong_lobe_pdf(cos_power: f32, exponent: f32) -> f32 {
    (exponent + 1.0) * INV_TWO_PI * cos_power
}

/// Barycentric coordinates (b0, b1, b2) of a point uniform in area on a triangle
/// (the square-root parameterisation, Turk 1990).
#[must_use]
pub fn sample_uniform_triangle(u: Vec2) -> Vec3 {
    let root = u.x.sqrt();
    let b0 = 1.0 - root;
    let b1 = u.y * root;
    Vec3::new(b0, b1, (1.0 - b0 - b1).max(0.0))
}

/// Converts a density per unit area at a point seen at `distance` with cosine `cos_at_point` into a
/// density per unit solid angle: p_omega = p_A d^2 / |cos| (Veach 1997, eq. 8.10).
#[inline]
#[must_use]
pub fn solid_angle_from_area_pdf(pdf_area: f32, distance_squared: f32, cos_at_point: f32) -> f32 {
    let cos = cos_at_point.abs();
    if cos <= 0.0 {
        0.0
    } else {
        pdf_area * distance_squared / cos
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The polynomials against the library's `sin_cos` over the whole octant, in units of 2^-24
    /// (one ulp of the cosine, which is at least 0.707 there): every 2^16th part of it and both
    /// ends.
    #[test]
    fn octant_sine_and_cosine_are_the_librarys_within_two_ulp() {
        let steps = 1 << 16;
        let mut worst = 0.0f32;
        for step in 0..=steps {
            let angle = FRAC_PI_4 * (2.0 * step as f32 / steps as f32 - 1.0);
            let (sin, cos) = sin_cos_in_octant(angle);
            let (library_sin, library_cos) = angle.sin_cos();
            let unit = f32::EPSILON * 0.5;
            worst = worst.max((sin - library_sin).abs() / unit).max((cos - library_cos).abs() / unit);
        }
        assert!(worst <= 2.0, "{worst} units of 2^-24");
        println!("worst {worst} units of 2^-24");
    }

    #[test]
    fn warps_stay_on_their_domains() {
        for i in 0..64 {
            for j in 0..64 {
                let u = Vec2::new(i as f32 / 64.0, j as f32 / 64.0);
                let cosine = sample_cosine_hemisphere(u);
                assert!(cosine.z >= 0.0 && (cosine.length() - 1.0).abs() < 1e-5);
                let uniform = sample_uniform_hemisphere(u);
                assert!(uniform.z >= 0.0 && (uniform.length() - 1.0).abs() < 1e-5);
                for exponent in [0.0, 1.0, 1e3, 1e6] {
                    let lobe = sample_phong_lobe(u, exponent);
                    assert!(lobe.z >= 0.0 && (lobe.length() - 1.0).abs() < 1e-5);
                }
                let barycentric = sample_uniform_triangle(u);
                assert!(barycentric.min_element() >= 0.0);
                assert!((barycentric.element_sum() - 1.0).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn phong_lobe_keeps_its_width_at_a_million() {
        // Half of the mass of cos^n lies within alpha where cos^(n+1) = 1/2, i.e.
        // alpha ~ sqrt(2 ln 2 / (n + 1)); f32 arithmetic would return the axis itself.
        let exponent = 1e6;
        let lobe = sample_phong_lobe(Vec2::new(0.5, 0.0), exponent);
        let alpha = lobe.x.atan2(lobe.z);
        let expected = (2.0 * std::f32::consts::LN_2 / (exponent + 1.0)).sqrt();
        assert!((alpha / expected - 1.0).abs() < 1e-3, "alpha {alpha} expected {expected}");
        let power = cos_power_between(lobe, Vec3::Z, exponent);
        assert!((power - 0.5).abs() < 1e-3, "cos^n at the median is 1/2, got {power}");
    }

    /// The mean of `f` over the midpoints of a 64 x 64 grid of the unit square: a quadrature of
    /// the warp's moments (error far below the tolerances for these smooth integrands).
    fn grid_mean<const K: usize>(f: impl Fn(Vec2) -> [f64; K]) -> [f64; K] {
        let mut total = [0.0; K];
        for i in 0..64 {
            for j in 0..64 {
                let values = f(Vec2::new((i as f32 + 0.5) / 64.0, (j as f32 + 0.5) / 64.0));
                for (sum, value) in total.iter_mut().zip(values) {
                    *sum += value;
                }
            }
        }
        total.map(|sum| sum / 4096.0)
    }

    fn assert_moments(what: &str, measured: &[f64], exact: &[f64]) {
        for (index, (measured, exact)) in measured.iter().zip(exact).enumerate() {
            assert!((measured - exact).abs() < 2e-3, "{what}, moment {index}: {measured} against {exact}");
        }
    }

    /// Moments x, y, xy, x^2, y^2, z, z^2 of a direction warp.
    fn direction_moments(warp: impl Fn(Vec2) -> Vec3) -> [f64; 7] {
        grid_mean(|u| {
            let d = warp(u).as_dvec3();
            [d.x, d.y, d.x * d.y, d.x * d.x, d.y * d.y, d.z, d.z * d.z]
        })
    }

    /// The same moments of a density of cos(theta) alone, from E[z] and E[z^2], uniform in phi.
    fn rotational_moments(mean_z: f64, mean_z2: f64) -> [f64; 7] {
        let mean_x2 = (1.0 - mean_z2) / 2.0;
        [0.0, 0.0, 0.0, mean_x2, mean_x2, mean_z, mean_z2]
    }

    #[test]
    fn the_concentric_disk_is_uniform() {
        // Over the unit disk of density 1 / pi: E[x^2] = E[y^2] = 1/4, E[x^2 y^2] = 1/24,
        // and each quadrant has a quarter of the mass.
        let moments = grid_mean(|u| {
            let p = sample_concentric_disk(u).as_dvec2();
            let quadrant = f64::from(u8::from(p.x > 0.0 && p.y > 0.0));
            [p.x, p.y, p.x * p.y, p.x * p.x, p.y * p.y, p.x * p.x * p.y * p.y, quadrant]
        });
        assert_moments("disk", &moments, &[0.0, 0.0, 0.0, 0.25, 0.25, 1.0 / 24.0, 0.25]);
        assert_eq!(sample_concentric_disk(Vec2::splat(0.5)), Vec2::ZERO);
        assert!((sample_concentric_disk(Vec2::new(1.0, 0.5)) - Vec2::X).length() < 1e-6);
        assert!((sample_concentric_disk(Vec2::new(0.5, 0.0)) - Vec2::NEG_Y).length() < 1e-6);
    }

    #[test]
    fn the_concentric_disk_is_continuous() {
        // Shirley and Chiu's map is continuous across its wedges (what keeps strata compact):
        // a step of 1e-3 in the square moves the point by at most a few times that.
        let step = 1e-3;
        for i in 1..64 {
            for j in 1..64 {
                let u = Vec2::new(i as f32 / 64.0, j as f32 / 64.0);
                let point = sample_concentric_disk(u);
                for offset in [Vec2::new(step, 0.0), Vec2::new(0.0, step), Vec2::splat(-step)] {
                    let moved = (sample_concentric_disk(u + offset) - point).length();
                    assert!(moved < 8.0 * step, "at {u}: a step of {offset} moves the point by {moved}");
                }
            }
        }
        // r = b, phi = pi/2 - pi/4 a / b where |b| > |a| (a, b = 2u - 1).
        let (sin, cos) = (3.0 * FRAC_PI_4 / 2.0).sin_cos();
        assert!((sample_concentric_disk(Vec2::new(0.75, 1.0)) - Vec2::new(cos, sin)).length() < 1e-6);
    }

    #[test]
    fn hemisphere_warps_have_their_densities_moments() {
        // Density cos / pi: E[cos^k] = 2 / (k + 2). Uniform: E[cos^k] = 1 / (k + 1).
        assert_moments("cosine", &direction_moments(sample_cosine_hemisphere), &rotational_moments(2.0 / 3.0, 0.5));
        assert_moments("uniform", &direction_moments(sample_uniform_hemisphere), &rotational_moments(0.5, 1.0 / 3.0));
        assert!((cosine_hemisphere_pdf(0.5) - 0.5 / PI).abs() < 1e-7);
        assert_eq!(cosine_hemisphere_pdf(-0.25), 0.0);
        assert!((uniform_hemisphere_pdf(0.25) * 2.0 * PI - 1.0).abs() < 1e-6);
        assert_eq!(uniform_hemisphere_pdf(-0.25), 0.0);
    }

    #[test]
    fn the_phong_lobe_has_its_densitys_moments() {
        // Density (n + 1) / (2 pi) cos^n: E[cos^k] = (n + 1) / (n + 1 + k).
        for exponent in [0.0f32, 1.0, 20.0] {
            let n = f64::from(exponent);
            assert_moments(
                &format!("Phong n = {exponent}"),
                &direction_moments(|u| sample_phong_lobe(u, exponent)),
                &rotational_moments((n + 1.0) / (n + 2.0), (n + 1.0) / (n + 3.0)),
            );
        }
        assert!((phong_lobe_pdf(0.5, 3.0) - 1.0 / PI).abs() < 1e-7);
        assert!((phong_lobe_pdf(1.0, 0.0) - 0.5 / PI).abs() < 1e-7);
    }

    #[test]
    fn cos_power_between_is_the_power_of_the_cosine() {
        let axis = Vec3::Z;
        let sixty_degrees = Vec3::new(0.75f32.sqrt(), 0.0, 0.5);
        for (exponent, expected) in [(0.0, 1.0), (1.0, 0.5), (2.0, 0.25), (10.0, 0.5f32.powi(10))] {
            let power = cos_power_between(sixty_degrees, axis, exponent);
            assert!((power / expected - 1.0).abs() < 1e-5, "n = {exponent}: {power} against {expected}");
        }
        assert_eq!(cos_power_between(Vec3::X, axis, 2.0), 0.0);
        assert_eq!(cos_power_between(-sixty_degrees, axis, 0.0), 0.0);
    }

    #[test]
    fn the_triangle_warp_is_uniform_in_area() {
        // Barycentric coordinates of a uniform point are Dirichlet(1, 1, 1): means 1/3, second
        // moments 1/6, cross moments 1/12.
        let moments = grid_mean(|u| {
            let b = sample_uniform_triangle(u).as_dvec3();
            [b.x, b.y, b.z, b.x * b.x, b.y * b.y, b.z * b.z, b.x * b.y, b.y * b.z]
        });
        let (third, sixth, twelfth) = (1.0 / 3.0, 1.0 / 6.0, 1.0 / 12.0);
        assert_moments("triangle", &moments, &[third, third, third, sixth, sixth, sixth, twelfth, twelfth]);
    }

    #[test]
    fn area_density_converts_by_distance_squared_over_the_cosine() {
        // A point of area density 2 seen at distance 3 at 60 degrees: 2 x 9 / 0.5 = 36.
        assert!((solid_angle_from_area_pdf(2.0, 9.0, 0.5) - 36.0).abs() < 1e-5);
        assert!((solid_angle_from_area_pdf(2.0, 9.0, -0.5) - 36.0).abs() < 1e-5);
        assert_eq!(solid_angle_from_area_pdf(2.0, 9.0, 0.0), 0.0);
        assert!((INV_TWO_PI * 2.0 * PI - 1.0).abs() < 1e-7);
    }
}
