//! A queue of work laid out for lanes: items are written one by one into groups of `LANES`
//! (structure of arrays), each group is computed in one pass, and results are read back by the
//! item's index. The wavefront's lane stages (`diffuse_continuation.rs`, `shadow_query.rs`)
//! queue this way, so that an item is copied into its lanes once, where it is made, rather than
//! kept as a record and copied into the lanes later. [`vector_in`] and [`set_vector`] read and
//! write one lane of three coordinates' lanes, for every lane stage.

use glam::Vec3;

/// Items queued in groups of `LANES`: each group's inputs of type `Input`, its results of type
/// `Output`. The storage is kept after [`Self::clear`], so queueing allocates nothing once it has
/// held as many items as it is asked to hold again.
#[derive(Clone, Debug, Default)]
pub(crate) struct LaneGroups<Input, Output, const LANES: usize> {
    /// The groups' inputs, written by [`Self::push`].
    inputs: Vec<Input>,
    /// The groups' results, written by [`Self::compute`].
    outputs: Vec<Output>,
    /// Items queued since the last [`Self::clear`].
    len: usize,
}

impl<Input: Clone + Default, Output: Clone + Default, const LANES: usize> LaneGroups<Input, Output, LANES> {
    /// Storage for `capacity` items.
    pub(crate) fn with_capacity(capacity: usize) -> Self {
        let groups = capacity.div_ceil(LANES);
        Self { inputs: vec![Input::default(); groups], outputs: vec![Output::default(); groups], len: 0 }
    }

    /// Forgets every item.
    pub(crate) fn clear(&mut self) {
        self.len = 0;
    }

    /// Items queued.
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    /// Queues one item, as the one of index [`Self::len`] before the push: `write(inputs, lane)`
    /// puts it in lane `lane` of its group's inputs.
    #[inline]
    pub(crate) fn push(&mut self, write: impl FnOnce(&mut Input, usize)) {
        let (group, lane) = (self.len / LANES, self.len % LANES);
        if group == self.inputs.len() {
            self.inputs.push(Input::default());
            self.outputs.push(Output::default());
        }
        write(&mut self.inputs[group], lane);
        self.len += 1;
    }

    /// Runs `kernel(inputs, outputs)` on every group that holds an item (lanes past the last
    /// item hold stale inputs, whose results are never read).
    pub(crate) fn compute(&mut self, mut kernel: impl FnMut(&Input, &mut Output)) {
        let groups = self.len.div_ceil(LANES);
        for (inputs, outputs) in self.inputs[..groups].iter().zip(&mut self.outputs[..groups]) {
            kernel(inputs, outputs);
        }
    }

    /// The results of the `index`-th item's group, and its lane there.
    #[inline]
    pub(crate) fn output(&self, index: usize) -> (&Output, usize) {
        (&self.outputs[index / LANES], index % LANES)
    }

    /// The inputs of the `index`-th item's group, and its lane there.
    #[inline]
    pub(crate) fn input(&self, index: usize) -> (&Input, usize) {
        (&self.inputs[index / LANES], index % LANES)
    }

    /// [`Self::output`], to be changed.
    #[inline]
    pub(crate) fn output_mut(&mut self, index: usize) -> (&mut Output, usize) {
        (&mut self.outputs[index / LANES], index % LANES)
    }
}

/// Lane `lane` of three coordinates' lanes, as a vector.
#[inline(always)]
pub(crate) fn vector_in<const LANES: usize>(lanes: &[[f32; LANES]; 3], lane: usize) -> Vec3 {
    Vec3::new(lanes[0][lane], lanes[1][lane], lanes[2][lane])
}

/// Writes `vector` into lane `lane` of three coordinates' lanes.
#[inline(always)]
pub(crate) fn set_vector<const LANES: usize>(lanes: &mut [[f32; LANES]; 3], lane: usize, vector: Vec3) {
    for (coordinate, value) in lanes.iter_mut().zip(vector.to_array()) {
        coordinate[lane] = value;
    }
}
