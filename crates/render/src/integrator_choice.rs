//! Which implementation of the path tracer renders: the readable reference, or the wavefront
//! that traces a batch of paths stage by stage. Both give the same samples, bit for bit
//! (`tests/wavefront.rs`); the wavefront is the default because it is the faster
//! (docs/performance.md, "Fast path, steps 3 and 4").

/// Which implementation traces the camera paths.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// `trace_path`: one path at a time, written as the lecture's pseudo-code.
    Reference,
    /// The wavefront: a batch of paths per thread, advanced one stage (closest hit, shading,
    /// shadow rays) at a time over the whole batch; same samples, less time.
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
