//! The BVH's node as the traversal reads it: the topology of obvhs's compressed wide BVH (eight
//! children a node), with each child's box stored as exact `f32` bounds, eight lanes per plane.
//!
//! obvhs stores child boxes as bytes on a per-node grid (80 bytes a node, Ylitie, Karras and
//! Laine 2017). Decoding them costs the node test three products and a conversion per plane, and
//! the grid's planes are not exact floats, so that test had to widen every slab by a bound on
//! the rounding of the whole decoding; callgrind counted 109 instructions per node visit on the
//! 1M-triangle mesh. With exact bounds the test is Embree's and pbrt-v4's: a difference and a
//! product per plane and one relative widening of the far distance (pbrt-v4, section 6.8.2 of
//! the 4th edition). The boxes are the exact boxes of the children's triangles, tighter than the
//! byte grid's, so rays also visit fewer nodes. The price is memory: 256 bytes a node instead of
//! 80 (`docs/performance.md` has both figures).

use obvhs::cwbvh::CwBvh;

use crate::triangle::TriangleVertices;

/// One node: the boxes of its (up to) eight children, lane i for child slot i, and what each
/// child is. An empty slot has an empty box (min +inf, max -inf) and is not in `occupied`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub(crate) struct WideNode {
    /// The children's boxes: `bounds[0][axis]` their smallest coordinates along `axis`,
    /// `bounds[1][axis]` their largest, lane i for child slot i. Indexed rather than named, so
    /// that a ray picks the planes it enters and leaves by its direction's signs, without a
    /// branch or a select.
    pub(crate) bounds: [[[f32; 8]; 3]; 2],
    /// An inner child's index in the node array, or a leaf child's first triangle slot.
    pub(crate) child: [u32; 8],
    /// A leaf child's number of triangles (1 to 3 in obvhs's CWBVH), 0 for an inner child.
    pub(crate) triangles: [u8; 8],
    /// Bit i set where slot i holds a child.
    pub(crate) occupied: u8,
    /// Bit i set where slot i holds an inner node.
    pub(crate) inner: u8,
}

impl WideNode {
    /// A node without children.
    pub(crate) const EMPTY: Self = Self {
        bounds: [[[f32::INFINITY; 8]; 3], [[f32::NEG_INFINITY; 8]; 3]],
        child: [0; 8],
        triangles: [0; 8],
        occupied: 0,
        inner: 0,
    };

    /// Stores `bounds` (min, max) as slot `lane`'s box.
    fn set_box(&mut self, lane: usize, bounds: [[f32; 3]; 2]) {
        for (planes, corner) in self.bounds.iter_mut().zip(bounds) {
            for (plane, coordinate) in planes.iter_mut().zip(corner) {
                plane[lane] = coordinate;
            }
        }
    }

    /// The box around every child of this node.
    fn bounds(&self) -> [[f32; 3]; 2] {
        let lowest = |lanes: &[f32; 8]| lanes.iter().copied().fold(f32::INFINITY, f32::min);
        let highest = |lanes: &[f32; 8]| lanes.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        [self.bounds[0].each_ref().map(lowest), self.bounds[1].each_ref().map(highest)]
    }
}

/// The nodes of `cwbvh` with exact child boxes, in the same order (node 0 the root), over
/// `triangles` in the order of `cwbvh.primitive_indices`, and the number of inner nodes on the
/// longest path from the root (1 for a root with only leaves).
pub(crate) fn wide_nodes(cwbvh: &CwBvh, triangles: &[TriangleVertices]) -> (Vec<WideNode>, usize) {
    // Every node after its parent (a depth-first preorder, with an explicit stack: a tree of
    // unusual depth must not overflow the thread's), so that the reverse order fills children
    // before their parents.
    let mut preorder = Vec::with_capacity(cwbvh.nodes.len());
    let mut depth = 0;
    let mut unvisited = if cwbvh.nodes.is_empty() { Vec::new() } else { vec![(0u32, 1usize)] };
    while let Some((index, level)) = unvisited.pop() {
        depth = depth.max(level);
        preorder.push(index);
        let source = &cwbvh.nodes[index as usize];
        for lane in 0..8 {
            if source.child_meta[lane] != 0 && source.imask & (1 << lane) != 0 {
                unvisited.push((source.child_node_index(lane), level + 1));
            }
        }
    }
    let mut nodes = vec![WideNode::EMPTY; cwbvh.nodes.len()];
    for &index in preorder.iter().rev() {
        let source = &cwbvh.nodes[index as usize];
        let mut node = WideNode::EMPTY;
        for lane in 0..8 {
            if source.child_meta[lane] == 0 {
                continue;
            }
            node.occupied |= 1 << lane;
            let child_box = if source.imask & (1 << lane) != 0 {
                let child = source.child_node_index(lane);
                node.inner |= 1 << lane;
                node.child[lane] = child;
                nodes[child as usize].bounds()
            } else {
                let (first, count) = source.child_primitives(lane);
                node.child[lane] = first;
                node.triangles[lane] = count as u8;
                triangles_box(&triangles[first as usize..(first + count) as usize])
            };
            node.set_box(lane, child_box);
        }
        nodes[index as usize] = node;
    }
    (nodes, depth)
}

/// The box around `triangles`' vertices.
fn triangles_box(triangles: &[TriangleVertices]) -> [[f32; 3]; 2] {
    let mut bounds = [[f32::INFINITY; 3], [f32::NEG_INFINITY; 3]];
    for vertex in triangles.iter().flat_map(|triangle| triangle.0) {
        for axis in 0..3 {
            bounds[0][axis] = bounds[0][axis].min(vertex[axis]);
            bounds[1][axis] = bounds[1][axis].max(vertex[axis]);
        }
    }
    bounds
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_node_is_four_cache_lines() {
        assert_eq!(std::mem::size_of::<WideNode>(), 256);
    }
}
