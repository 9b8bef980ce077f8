//! Small scenes without a tree: blocks of eight triangles, each behind its box, tested eight at a
//! time in vector registers.
//!
//! A scene of a few dozen triangles (the Cornell box has 36) gains little from a BVH: a ray
//! still tests about four triangles and visits a node or two, and the bookkeeping of the
//! traversal (stack, ordering, the node test) costs more than the tests themselves. Here the
//! triangles sit structure-of-arrays in blocks of eight, and one pass over a block computes the
//! watertight test's edge functions and distance for all eight lanes at once (Embree's
//! "SIMD across primitives"; Wald et al. 2014). Lanes that pass are confirmed, in order, by the
//! scalar test of `triangle.rs`, so the hits are that test's, bit for bit: the lane pass does
//! the same rounded operations in the same order and only keeps candidates, and every lane
//! where an edge function is exactly zero (which the scalar test redoes in f64) is a candidate.
//!
//! The blocks are filled in the CWBVH's leaf order, so that a block's triangles lie together, and
//! each block's bounding box is tested first (one eight-lane slab test for all the boxes): a
//! closest-hit query visits the blocks it enters nearest first and stops at the first entered
//! beyond its closest hit. `multiversion` compiles both passes for AVX-512, AVX2 and the
//! baseline, as the traversal of `bvh_traversal.rs`.

use glam::Vec3;
use multiversion::multiversion;

use crate::bvh::BvhHit;
use crate::offset::gamma;
use crate::triangle::{ShearedRay, TriangleVertices};

/// Triangles per block: one AVX2 register of f32.
const LANES: usize = 8;

/// The largest scene tested without a tree: above it the CWBVH is faster (docs/performance.md,
/// section "Fast path, steps 3 and 4"). Its eight blocks' boxes fill one eight-lane slab test.
pub const MAX_TRIANGLES: usize = LANES * LANES;

/// Eight triangles, structure of arrays: `coordinates[3 * vertex + axis][lane]`.
#[derive(Clone, Copy, Debug)]
struct Block {
    coordinates: [[f32; LANES]; 9],
    /// Lanes that hold a triangle (the last block may be partly empty).
    occupied: u32,
}

/// The bounding boxes of up to eight blocks, structure of arrays: `min[axis][block]`.
#[derive(Clone, Copy, Debug)]
struct BlockBounds {
    min: [[f32; LANES]; 3],
    max: [[f32; LANES]; 3],
    /// Blocks that exist.
    occupied: u32,
}

/// The triangles of a small scene, in blocks of eight that lie close together.
#[derive(Clone, Debug)]
pub struct TriangleBlocks {
    blocks: Vec<Block>,
    bounds: BlockBounds,
    /// The triangles in block order, for the scalar test that confirms a candidate lane.
    triangles: Vec<TriangleVertices>,
    /// The scene's index of each triangle in block order.
    triangle_ids: Vec<u32>,
}

impl TriangleBlocks {
    /// The blocks of `triangles` (at most [`MAX_TRIANGLES`]), filled in the order `order` (a
    /// permutation of their indices, such as a BVH's leaf order, so that a block's triangles lie
    /// close together and its box is small).
    #[must_use]
    pub fn new(triangles: &[[Vec3; 3]], order: &[u32]) -> Self {
        assert!(triangles.len() <= MAX_TRIANGLES && order.len() == triangles.len(), "at most 64 triangles, each once");
        let ordered: Vec<[Vec3; 3]> = order.iter().map(|&id| triangles[id as usize]).collect();
        let mut bounds =
            BlockBounds { min: [[f32::INFINITY; LANES]; 3], max: [[f32::NEG_INFINITY; LANES]; 3], occupied: 0 };
        let blocks = ordered
            .chunks(LANES)
            .enumerate()
            .map(|(index, chunk)| {
                let mut coordinates = [[0.0; LANES]; 9];
                for (lane, triangle) in chunk.iter().enumerate() {
                    for (vertex, position) in triangle.iter().enumerate() {
                        for axis in 0..3 {
                            coordinates[3 * vertex + axis][lane] = position[axis];
                            bounds.min[axis][index] = bounds.min[axis][index].min(position[axis]);
                            bounds.max[axis][index] = bounds.max[axis][index].max(position[axis]);
                        }
                    }
                }
                bounds.occupied |= 1 << index;
                Block { coordinates, occupied: (1 << chunk.len()) - 1 }
            })
            .collect();
        Self {
            blocks,
            bounds,
            triangles: ordered.into_iter().map(TriangleVertices).collect(),
            triangle_ids: order.to_vec(),
        }
    }

    /// The closest hit along `origin + t direction` for t in (0, `t_max`).
    #[must_use]
    pub fn closest_hit(&self, origin: Vec3, direction: Vec3, t_max: f32) -> Option<BvhHit> {
        let ray = ShearedRay::new(origin, direction);
        let (slot, hit) = closest_hit(self, &ray, origin, direction, t_max)?;
        Some(BvhHit { triangle: self.triangle_ids[slot], hit })
    }

    /// True when something lies on `origin + t direction` for t in (0, `t_max`).
    #[must_use]
    pub fn occluded(&self, origin: Vec3, direction: Vec3, t_max: f32) -> bool {
        let ray = ShearedRay::new(origin, direction);
        occluded(self, &ray, origin, direction, t_max)
    }

    /// Bytes held by the blocks, their boxes and the triangles.
    #[must_use]
    pub fn memory_bytes(&self) -> usize {
        self.blocks.len() * std::mem::size_of::<Block>()
            + std::mem::size_of::<BlockBounds>()
            + self.triangles.len() * (std::mem::size_of::<TriangleVertices>() + 4)
    }
}

/// The closest hit, as a slot in block order: the blocks whose boxes the ray enters, nearest
/// entry first, each block's candidates confirmed by the scalar test; a block entered beyond the
/// closest hit so far is skipped.
#[multiversion(targets(
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2+avx512f+avx512bw+avx512cd+avx512dq+avx512vl",
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2"
))]
fn closest_hit(
    blocks: &TriangleBlocks,
    ray: &ShearedRay,
    origin: Vec3,
    direction: Vec3,
    t_max: f32,
) -> Option<(usize, crate::triangle::TriangleHit)> {
    let (mut entered, t_entry) = blocks_entered(&blocks.bounds, origin, direction, t_max);
    let mut t_max = t_max;
    let mut closest = None;
    while entered != 0 {
        // The nearest remaining entry (at most eight blocks: a scan is enough).
        let mut nearest = entered.trailing_zeros() as usize;
        let mut rest = entered & (entered - 1);
        while rest != 0 {
            let block = rest.trailing_zeros() as usize;
            if t_entry[block] < t_entry[nearest] {
                nearest = block;
            }
            rest &= rest - 1;
        }
        entered &= !(1 << nearest);
        // The entry distance may be high by its rounding error (as the far one is low).
        if t_entry[nearest] > t_max * SLAB_WIDENING {
            break;
        }
        let mut candidates = candidate_lanes(&blocks.blocks[nearest], ray, t_max);
        while candidates != 0 {
            let slot = nearest * LANES + candidates.trailing_zeros() as usize;
            candidates &= candidates - 1;
            if let Some(hit) = blocks.triangles[slot].intersect(ray, t_max) {
                t_max = hit.t;
                closest = Some((slot, hit));
            }
        }
    }
    closest
}

/// True when a block the ray enters holds a confirmed hit in (0, `t_max`).
#[multiversion(targets(
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2+avx512f+avx512bw+avx512cd+avx512dq+avx512vl",
    "x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt+f16c+movbe+sse3+ssse3+sse4.1+sse4.2"
))]
fn occluded(blocks: &TriangleBlocks, ray: &ShearedRay, origin: Vec3, direction: Vec3, t_max: f32) -> bool {
    let (mut entered, _) = blocks_entered(&blocks.bounds, origin, direction, t_max);
    while entered != 0 {
        let block = entered.trailing_zeros() as usize;
        entered &= entered - 1;
        let mut candidates = candidate_lanes(&blocks.blocks[block], ray, t_max);
        while candidates != 0 {
            let slot = block * LANES + candidates.trailing_zeros() as usize;
            candidates &= candidates - 1;
            if blocks.triangles[slot].intersect(ray, t_max).is_some() {
                return true;
            }
        }
    }
    false
}

/// 1 + 2 gamma(3): a slab distance (b - o) / d computed as (b - o) * (1 / d) is within gamma(3)
/// of the exact one, so the far distance widened by this factor is never below the true one
/// (pbrt-v4, section 6.8.2: the box's planes are exact floats here, the vertices' own extremes).
const SLAB_WIDENING: f32 = 1.0 + 2.0 * gamma(3);

/// The blocks whose boxes the ray meets in [0, `t_max`], as a mask, and where it enters each.
#[inline(always)]
fn blocks_entered(bounds: &BlockBounds, origin: Vec3, direction: Vec3, t_max: f32) -> (u32, [f32; LANES]) {
    // A zero component gets a huge but finite inverse, so that (b - o) * inverse is never
    // 0 * infinity: the slab then holds the ray if the origin lies within it, and no t otherwise.
    let inverse =
        direction.to_array().map(|d| if d.abs() > f32::MIN_POSITIVE { 1.0 / d } else { 1.0 / f32::MIN_POSITIVE });
    let origin = origin.to_array();
    let mut entries = [0.0; LANES];
    let mut entered = 0u32;
    for (block, entry) in entries.iter_mut().enumerate() {
        let mut t_near = 0.0f32;
        let mut t_far = t_max;
        for axis in 0..3 {
            let t0 = (bounds.min[axis][block] - origin[axis]) * inverse[axis];
            let t1 = (bounds.max[axis][block] - origin[axis]) * inverse[axis];
            t_near = t_near.max(t0.min(t1));
            t_far = t_far.min(t0.max(t1) * SLAB_WIDENING);
        }
        *entry = t_near;
        entered |= u32::from(t_near <= t_far) << block;
    }
    (entered & bounds.occupied, entries)
}

/// The lanes of `block` that the scalar watertight test may accept for t in (0, `t_max`).
#[inline(always)]
fn candidate_lanes(block: &Block, ray: &ShearedRay, t_max: f32) -> u32 {
    let [x, y, z] = ray.axes();
    let (shear_x, shear_y, shear_z) = ray.shear();
    let origin = ray.origin();
    let (origin_x, origin_y, origin_z) = (origin[x], origin[y], origin[z]);
    // Each vertex's coordinates in the ray's axis order, chosen once per block.
    let c = &block.coordinates;
    let (a_x, a_y, a_z) = (&c[x], &c[y], &c[z]);
    let (b_x, b_y, b_z) = (&c[3 + x], &c[3 + y], &c[3 + z]);
    let (c_x, c_y, c_z) = (&c[6 + x], &c[6 + y], &c[6 + z]);
    let mut lanes = 0u32;
    // The scalar test's operations, lane by lane in one loop of plain arithmetic that the
    // compiler vectorises: vertices relative to the origin, sheared, the three edge functions,
    // the sign test, the determinant and the distance (no closures: they were not inlined).
    for lane in 0..LANES {
        let (az, bz, cz) = (a_z[lane] - origin_z, b_z[lane] - origin_z, c_z[lane] - origin_z);
        let ax = (a_x[lane] - origin_x) - shear_x * az;
        let ay = (a_y[lane] - origin_y) - shear_y * az;
        let bx = (b_x[lane] - origin_x) - shear_x * bz;
        let by = (b_y[lane] - origin_y) - shear_y * bz;
        let cx = (c_x[lane] - origin_x) - shear_x * cz;
        let cy = (c_y[lane] - origin_y) - shear_y * cz;
        let u = cx * by - cy * bx;
        let v = ax * cy - ay * cx;
        let w = bx * ay - by * ax;
        let redone_in_f64 = (u == 0.0) | (v == 0.0) | (w == 0.0);
        let mixed_signs = ((u < 0.0) | (v < 0.0) | (w < 0.0)) & ((u > 0.0) | (v > 0.0) | (w > 0.0));
        let determinant = u + v + w;
        let t = (u * (shear_z * az) + v * (shear_z * bz) + w * (shear_z * cz)) / determinant;
        let inside = !mixed_signs & (determinant != 0.0) & (t > 0.0) & (t < t_max);
        lanes |= u32::from(redone_in_f64 | inside) << lane;
    }
    lanes & block.occupied
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::triangle::TriangleHit;

    /// Triangles of a unit box's six faces, and a few loose ones.
    fn scene() -> Vec<[Vec3; 3]> {
        let mut triangles = Vec::new();
        for axis in 0..3 {
            for side in [-1.0f32, 1.0] {
                let corner = |a: f32, b: f32| {
                    let mut point = [0.0; 3];
                    point[axis] = side;
                    point[(axis + 1) % 3] = a;
                    point[(axis + 2) % 3] = b;
                    Vec3::from(point)
                };
                triangles.push([corner(-1.0, -1.0), corner(1.0, -1.0), corner(1.0, 1.0)]);
                triangles.push([corner(-1.0, -1.0), corner(1.0, 1.0), corner(-1.0, 1.0)]);
            }
        }
        triangles.push([Vec3::new(-0.5, -0.5, 0.0), Vec3::new(0.5, -0.5, 0.1), Vec3::new(0.0, 0.5, -0.1)]);
        triangles.push([Vec3::new(0.2, 0.1, 0.3), Vec3::new(0.6, 0.1, 0.3), Vec3::new(0.2, 0.7, 0.3)]);
        triangles.push([Vec3::ZERO, Vec3::X, Vec3::X * 2.0]);
        // Small triangles scattered inside, so that most blocks' boxes are small.
        for k in 0..45 {
            let f = k as f32;
            let center = Vec3::new((f * 2.3).sin(), (f * 1.7).cos(), (f * 0.9).sin()) * 0.8;
            let size = 0.05 + 0.1 * (f * 3.1).sin().abs();
            triangles.push([center, center + Vec3::new(size, 0.0, 0.3 * size), center + Vec3::new(0.0, size, -size)]);
        }
        triangles
    }

    /// The scene's indices, shuffled (the order a tree's leaves would give is another
    /// permutation).
    fn shuffled_order(count: usize) -> Vec<u32> {
        let mut order: Vec<u32> = (0..count as u32).collect();
        for index in (1..count).rev() {
            order.swap(index, (index * 7 + 3) % (index + 1));
        }
        order
    }

    #[test]
    fn blocks_find_what_the_scalar_test_of_every_triangle_finds() {
        let triangles = scene();
        assert!(triangles.len() > 56 && triangles.len() <= MAX_TRIANGLES, "eight blocks");
        let blocks = TriangleBlocks::new(&triangles, &shuffled_order(triangles.len()));
        let mut hits = 0;
        for i in 0..20_000u32 {
            let f = i as f32;
            let origin = Vec3::new(0.9 * (f * 0.37).sin(), 0.9 * (f * 0.73).cos(), 0.9 * (f * 0.11).sin());
            // Directions include exact axes and diagonals, whose edge functions meet zero.
            let direction = match i % 4 {
                0 => Vec3::new((f * 1.3).cos(), (f * 0.7).sin(), (f * 2.1).cos()),
                1 => Vec3::AXES[(i as usize / 4) % 3] * if i % 8 < 4 { 1.0 } else { -1.0 },
                2 => Vec3::new(1.0, 1.0, (i % 3) as f32 - 1.0),
                _ => Vec3::new(-(f * 0.3).sin(), 0.25, (f * 0.9).cos()),
            };
            let t_max = if i % 5 == 0 { 0.5 } else { f32::INFINITY };
            let ray = ShearedRay::new(origin, direction);
            let mut expected: Option<(u32, TriangleHit)> = None;
            for (index, triangle) in triangles.iter().enumerate() {
                let limit = expected.map_or(t_max, |(_, hit)| hit.t);
                if let Some(hit) = TriangleVertices(*triangle).intersect(&ray, limit) {
                    expected = Some((index as u32, hit));
                }
            }
            // The same distance, and a triangle that the scalar test hits there (of two hit at
            // exactly the same distance, either may be reported).
            let found = blocks.closest_hit(origin, direction, t_max);
            assert_eq!(found.map(|hit| hit.hit.t.to_bits()), expected.map(|(_, hit)| hit.t.to_bits()), "ray {i}");
            if let Some(found) = found {
                let again = TriangleVertices(triangles[found.triangle as usize]).intersect(&ray, t_max);
                assert_eq!(again, Some(found.hit), "ray {i}: triangle {}", found.triangle);
            }
            assert_eq!(blocks.occluded(origin, direction, t_max), expected.is_some(), "ray {i}");
            hits += u32::from(expected.is_some());
        }
        // Rays from inside the closed box always hit it unless t_max stops them.
        assert!(hits > 16_000, "{hits} of 20 000 rays hit");
    }

    #[test]
    fn rays_through_a_shared_edge_never_slip_through_the_blocks() {
        let corners = [
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(-1.0, 1.0, 0.0),
        ];
        let blocks =
            TriangleBlocks::new(&[[corners[0], corners[1], corners[2]], [corners[0], corners[2], corners[3]]], &[1, 0]);
        for i in 0..20_000 {
            let s = -0.999 + 1.998 * (i as f32 / 20_000.0);
            let target = Vec3::new(s, s, 0.0);
            let origin = Vec3::new(0.37 * (i as f32).sin(), 0.61 * (i as f32 * 1.3).cos(), 1.0 + (i % 7) as f32);
            assert!(blocks.closest_hit(origin, target - origin, f32::INFINITY).is_some(), "ray {i} slipped through");
            assert!(blocks.occluded(origin, target - origin, f32::INFINITY), "ray {i} slipped through");
        }
    }

    /// Walls of eight triangles across the x axis, each a block, in every order of the blocks:
    /// a ray along the axis must get the nearest wall whatever block holds it. A closest-hit query
    /// that stops at the first block entered beyond its hit is only right if it visits the blocks
    /// nearest first; one group lies off the axis, so that the blocks entered are not contiguous.
    #[test]
    fn the_nearest_wall_is_found_in_every_order_of_the_blocks() {
        let walls = [3.0f32, 1.0, 4.0, 2.0];
        let mut groups: Vec<Vec<[Vec3; 3]>> = walls
            .iter()
            .map(|&x| {
                (0..LANES)
                    .map(|k| {
                        let z = k as f32 * 0.1 - 0.4;
                        [Vec3::new(x, -1.0, z - 1.0), Vec3::new(x, 1.0, z - 1.0), Vec3::new(x, 0.0, z + 1.0)]
                    })
                    .collect()
            })
            .collect();
        let off_axis = (0..LANES)
            .map(|k| [Vec3::new(k as f32, 5.0, 0.0), Vec3::new(k as f32, 6.0, 0.0), Vec3::new(k as f32, 5.0, 1.0)]);
        groups.push(off_axis.collect());
        let triangles: Vec<[Vec3; 3]> = groups.concat();
        let mut permutations = vec![vec![]];
        for group in 0..groups.len() {
            permutations = permutations
                .into_iter()
                .flat_map(|permutation: Vec<usize>| {
                    (0..=permutation.len()).map(move |at| {
                        let mut longer = permutation.clone();
                        longer.insert(at, group);
                        longer
                    })
                })
                .collect();
        }
        assert_eq!(permutations.len(), 120);
        for permutation in permutations {
            let order: Vec<u32> = permutation
                .iter()
                .flat_map(|&group| (0..LANES as u32).map(move |k| group as u32 * LANES as u32 + k))
                .collect();
            let blocks = TriangleBlocks::new(&triangles, &order);
            let found = blocks.closest_hit(Vec3::new(0.0, 0.0, 0.0), Vec3::X, f32::INFINITY);
            let hit = found.unwrap_or_else(|| panic!("blocks in group order {permutation:?}: no hit"));
            assert_eq!(hit.hit.t, 1.0, "blocks in group order {permutation:?}");
            assert_eq!(hit.triangle as usize / LANES, 1, "blocks in group order {permutation:?}");
        }
    }

    #[test]
    fn memory_bytes_counts_the_blocks_their_boxes_the_triangles_and_their_ids() {
        let triangles = scene();
        let blocks = TriangleBlocks::new(&triangles, &shuffled_order(triangles.len()));
        let held = std::mem::size_of_val(blocks.blocks.as_slice())
            + std::mem::size_of_val(&blocks.bounds)
            + std::mem::size_of_val(blocks.triangles.as_slice())
            + std::mem::size_of_val(blocks.triangle_ids.as_slice());
        assert_eq!(blocks.memory_bytes(), held);
    }

    #[test]
    fn empty_lanes_of_the_last_block_are_never_candidates() {
        let blocks = TriangleBlocks::new(&scene()[..3], &[0, 1, 2]);
        assert_eq!(blocks.blocks[0].occupied, 0b111);
        // An all-zero lane has edge functions exactly 0, which would make it a candidate.
        let ray = ShearedRay::new(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z);
        assert_eq!(candidate_lanes(&blocks.blocks[0], &ray, f32::INFINITY) & !0b111, 0);
    }
}
