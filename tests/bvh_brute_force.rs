//! The BVH against brute force: on random rays through random triangle soups, large and tiny,
//! `Bvh::closest_hit` must return the triangle and distance that testing every triangle with the
//! same watertight test returns, and `Bvh::occluded` must agree with "some triangle is hit before
//! t_max". Deterministic (exact comparison of the same floating-point computation); the rays,
//! triangles and distances come from the counter-based sampler with fixed seeds.
//!
//! The soups live at scene-space size (about 1024, as `Scene` normalises every scene), and also
//! scaled by 2^-24 and 2^24: the traversal clips at the ray's own interval, not at a fixed
//! distance (obvhs's own node test starts at 1e-4 and would miss every hit of the small copy).

use glam::Vec3;
use pathlab_render::bvh::Bvh;
use pathlab_render::sampler::SampleStream;
use pathlab_render::triangle::{ShearedRay, TriangleVertices};

const EXTENT: f32 = 1024.0;

fn point(stream: &mut SampleStream) -> Vec3 {
    Vec3::new(stream.next_1d(), stream.next_1d(), stream.next_1d()) * EXTENT
}

/// `count` triangles, each a random vertex plus two edges of random direction and a length from
/// 1e-3 to 300 (log-uniform), so that slivers, specks and large triangles overlap.
fn triangle_soup(count: u64, seed: u64) -> Vec<[Vec3; 3]> {
    (0..count)
        .map(|index| {
            let mut stream = SampleStream::new(seed, index, 0);
            let first = point(&mut stream);
            let mut edge = || {
                let direction = (Vec3::new(stream.next_1d(), stream.next_1d(), stream.next_1d()) - 0.5).normalize();
                let length = 10f32.powf(-3.0 + 5.5 * stream.next_1d());
                direction * length
            };
            let (second, third) = (first + edge(), first + edge());
            [first, second, third]
        })
        .filter(|[a, b, c]| (*b - *a).cross(*c - *a).length() > 0.0)
        .collect()
}

/// A ray: random origin in the box, random direction; six of every sixteen along an axis or in a
/// coordinate plane (with +0 and -0), where the slab test divides by zero.
fn ray(index: u64, seed: u64) -> (Vec3, Vec3) {
    let mut stream = SampleStream::new(seed, index, 1);
    let origin = point(&mut stream);
    let mut direction = Vec3::new(stream.next_1d(), stream.next_1d(), stream.next_1d()) - 0.5;
    match index % 16 {
        0 => direction = Vec3::X * direction.x.signum(),
        1 => direction = Vec3::NEG_Y,
        2 => direction.z = 0.0,
        3 => direction.x = 0.0,
        // Negative zero: obvhs takes the octant from `d < 0` but the inverse from the sign bit.
        4 => direction.y = -0.0,
        5 => direction = Vec3::new(-0.0, 1.0, -0.0),
        _ => {}
    }
    (origin, direction.normalize())
}

/// The closest hit over all triangles: (triangle index, t).
fn brute_force_closest(triangles: &[TriangleVertices], ray: &ShearedRay, t_max: f32) -> Option<(u32, f32)> {
    let mut closest: Option<(u32, f32)> = None;
    for (index, triangle) in triangles.iter().enumerate() {
        let bound = closest.map_or(t_max, |(_, t)| t);
        if let Some(hit) = triangle.intersect(ray, bound) {
            closest = Some((index as u32, hit.t));
        }
    }
    closest
}

fn assert_bvh_matches_brute_force(triangles: &[[Vec3; 3]], rays: u64, seed: u64) {
    assert_scaled_bvh_matches_brute_force(triangles, rays, seed, 1.0);
}

/// The comparison on the triangles and ray origins times `scale` (a power of two, so that the
/// scaled soup is exactly the same geometry).
fn assert_scaled_bvh_matches_brute_force(triangles: &[[Vec3; 3]], rays: u64, seed: u64, scale: f32) {
    let triangles: Vec<[Vec3; 3]> = triangles.iter().map(|triangle| triangle.map(|vertex| vertex * scale)).collect();
    let triangles = triangles.as_slice();
    let bvh = Bvh::build(triangles);
    let vertices: Vec<TriangleVertices> = triangles.iter().map(|[a, b, c]| TriangleVertices([*a, *b, *c])).collect();
    let (mut hits, mut occluded_count) = (0, 0);
    for index in 0..rays {
        let (origin, direction) = ray(index, seed);
        let origin = origin * scale;
        let sheared = ShearedRay::new(origin, direction);
        let expected = brute_force_closest(&vertices, &sheared, f32::INFINITY);
        let found = bvh.closest_hit(origin, direction, f32::INFINITY).map(|hit| (hit.triangle, hit.hit.t));
        assert_eq!(found, expected, "{} triangles, ray {index}: {origin} + t {direction}", triangles.len());
        hits += usize::from(expected.is_some());
        // A finite t_max on both queries: before, at and after the closest hit, and arbitrary.
        let mut stream = SampleStream::new(seed, index, 2);
        let closest_t = expected.map_or(EXTENT * scale, |(_, t)| t);
        for t_max in [0.5 * closest_t, closest_t, closest_t * 1.001, 2.0 * EXTENT * scale * stream.next_1d()] {
            let bounded = brute_force_closest(&vertices, &sheared, t_max);
            let found = bvh.closest_hit(origin, direction, t_max).map(|hit| (hit.triangle, hit.hit.t));
            assert_eq!(found, bounded, "ray {index} with t_max {t_max}");
            let occluded = bvh.occluded(origin, direction, t_max);
            assert_eq!(occluded, bounded.is_some(), "occlusion of ray {index} with t_max {t_max}");
            occluded_count += usize::from(occluded);
        }
    }
    // Both answers must occur, or the comparison says little.
    if triangles.len() > 100 {
        assert!(hits * 10 > rays as usize && hits < rays as usize, "{hits} of {rays} rays hit");
        assert!(occluded_count > 0 && occluded_count < 4 * rays as usize, "{occluded_count} occluded");
    }
}

#[test]
fn closest_hit_and_occlusion_match_brute_force_on_a_large_soup() {
    assert_bvh_matches_brute_force(&triangle_soup(3000, 1), 1000, 2);
}

#[test]
fn closest_hit_and_occlusion_match_brute_force_at_tiny_and_huge_scales() {
    let soup = triangle_soup(3000, 1);
    for scale in [2f32.powi(-24), 2f32.powi(24)] {
        assert_scaled_bvh_matches_brute_force(&soup, 400, 4, scale);
    }
}

#[test]
fn closest_hit_and_occlusion_match_brute_force_on_tiny_scenes() {
    for count in [1, 2, 3, 5, 9, 33] {
        // Large triangles, so that tiny scenes still get hit.
        let triangles: Vec<[Vec3; 3]> = triangle_soup(count, 100 + count)
            .into_iter()
            .map(|[a, b, c]| {
                let centre = (a + b + c) / 3.0;
                [a, b, c].map(|vertex| centre + (vertex - centre) * (600.0 / (vertex - centre).length().max(1e-3)))
            })
            .collect();
        assert_bvh_matches_brute_force(&triangles, 2000, 200 + count);
    }
}

/// Rays aimed exactly at the corners and edge midpoints of axis-aligned triangles on an integer
/// grid: the hit lies on the face of its leaf's box, where the slab distances of two axes meet
/// and rounding alone can order them the wrong way; the far distances are widened for that.
#[test]
fn rays_aimed_at_box_corners_find_the_triangle_there() {
    let mut triangles = Vec::new();
    for i in 0..16 {
        for j in 0..16 {
            let (x, z) = (i as f32 * 64.0, j as f32 * 64.0);
            let y = ((i * 7 + j * 3) % 5) as f32 * 16.0;
            triangles.push([Vec3::new(x, y, z), Vec3::new(x + 48.0, y, z), Vec3::new(x, y, z + 48.0)]);
            triangles.push([Vec3::new(x, y + 8.0, z), Vec3::new(x, y + 40.0, z), Vec3::new(x, y + 8.0, z + 40.0)]);
        }
    }
    let bvh = Bvh::build(&triangles);
    let vertices: Vec<TriangleVertices> = triangles.iter().map(|[a, b, c]| TriangleVertices([*a, *b, *c])).collect();
    let mut checked = 0;
    for (index, [a, b, c]) in triangles.iter().enumerate() {
        for target in [*a, *b, *c, (*a + *b) * 0.5, (*b + *c) * 0.5, (*a + *c) * 0.5] {
            let mut stream = SampleStream::new(9, index as u64, 0);
            let origin = target + (Vec3::new(stream.next_1d(), stream.next_1d(), stream.next_1d()) - 0.5) * 300.0;
            let direction = (target - origin).normalize();
            let sheared = ShearedRay::new(origin, direction);
            let expected = brute_force_closest(&vertices, &sheared, f32::INFINITY);
            let found = bvh.closest_hit(origin, direction, f32::INFINITY).map(|hit| (hit.triangle, hit.hit.t));
            assert_eq!(found, expected, "ray {origin} + t {direction} at {target}");
            checked += usize::from(expected.is_some());
        }
    }
    assert!(checked > triangles.len() * 3, "{checked} rays hit");
}
