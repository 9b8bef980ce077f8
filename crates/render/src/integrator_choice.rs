//! Which implementation of the path tracer renders: the readable reference, or the fast one: the
//! wavefront, which traces a batch of paths stage by stage, or in small flat-shaded Lambertian
//! scenes lit by triangles, sixteen paths in lanes from camera to end (`lane_paths.rs`). All
//! give the same samples, bit for bit (`tests/wavefront.rs`); the fast one is the default
//! because it is the faster (docs/performance.md).

/// Which implementation traces the camera paths.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// `trace_path`: one path at a time, written as the lecture's pseudo-code.
    Reference,
    /// The wavefront (a batch of paths per thread, advanced one stage at a time over the whole
    /// batch), or where it serves the scene, paths in lanes from camera to end; same samples,
    /// less time.
    #[default]
    Fast,
}

impl Integrator {
    /// Every integrator, in menu order.
    pub const ALL: [Self; 2] = [Self::Reference, Self::Fast];

    /// The command-line name.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Reference => "reference",
            Self::Fast => "fast",
        }
    }
}
