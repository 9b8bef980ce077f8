//! Everything that decides how a render estimates light, in one value, and the one way to get it:
//! every front end describes what it was told as a [`SettingsPatch`] (a scene file's `[render]`
//! table, a set of command-line flags, a `key=value` list), lays patches over each other with
//! [`SettingsPatch::overlay`], and turns the result into [`RenderSettings`] with
//! [`SettingsPatch::resolve`], which checks every value the same way for all of them. What a
//! particular scene cannot use is then left out by [`RenderSettings::fit_to`].

mod fit;
mod patch;

pub use fit::{ggx_sampling_applies, FittedSettings};
pub use patch::{ResolvedSettings, SettingsPatch, KEYS};

use crate::error::{Error, Result};
use crate::heuristic::{Heuristic, MisWeighting};
use crate::integrator_choice::Integrator;
use crate::material::GgxSampling;
use crate::sampler::Sampler;
use crate::shading::ShadingNormals;
use crate::strategy::{DirectStrategy, IndirectStrategy, LightPick, RouletteMode};

/// Checks the power heuristic's exponent.
pub(crate) fn check_beta(beta: f32) -> Result<()> {
    if beta.is_finite() && (0.0..=64.0).contains(&beta) {
        Ok(())
    } else {
        Err(Error::Setting(format!("beta must be a number in [0, 64], got {beta}")))
    }
}

/// Checks the cutoff heuristic's threshold.
pub(crate) fn check_cutoff_alpha(alpha: f32) -> Result<()> {
    if (0.0..=1.0).contains(&alpha) {
        Ok(())
    } else {
        Err(Error::Setting(format!("cutoff-alpha must be in [0, 1], got {alpha}")))
    }
}

/// Checks the survival probability of fixed roulette.
pub(crate) fn check_survival_probability(survival: f32) -> Result<()> {
    if survival > 0.0 && survival <= 1.0 {
        Ok(())
    } else {
        Err(Error::Setting(format!(
            "rr-prob, the survival probability of fixed roulette, must be in (0, 1], got {survival}"
        )))
    }
}

/// The largest number of replicas: each costs a pixel 32 bytes of film.
pub const MAX_REPLICAS: u32 = 64;

/// Checks the number of replicas.
pub(crate) fn check_replicas(replicas: u32) -> Result<()> {
    if (1..=MAX_REPLICAS).contains(&replicas) {
        Ok(())
    } else {
        Err(Error::Setting(format!("replicas must be a whole number in [1, {MAX_REPLICAS}], got {replicas}")))
    }
}

/// Russian roulette: when and how likely a path survives each further bounce.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Roulette {
    /// How the survival probability is chosen.
    pub mode: RouletteMode,
    /// Path segments (camera ray included) before roulette starts.
    pub start_depth: u32,
    /// Survival probability of [`RouletteMode::Fixed`], in (0, 1].
    pub survival_probability: f32,
}

impl Default for Roulette {
    fn default() -> Self {
        Self { mode: RouletteMode::Throughput, start_depth: 5, survival_probability: 0.8 }
    }
}

/// The estimator: strategies, heuristic, depth and roulette.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RenderSettings {
    /// Direct-light estimation at each vertex.
    pub direct: DirectStrategy,
    /// Continuation sampling at each non-delta vertex.
    pub indirect: IndirectStrategy,
    /// MIS heuristic and its parameters (used by [`DirectStrategy::Mis`]).
    pub mis: MisWeighting,
    /// How lights are picked for light sampling.
    pub light_pick: LightPick,
    /// Maximum number of path segments including the camera ray; 0 means unlimited
    /// (Mitsuba 3's convention: 1 shows emitters seen directly, 2 adds direct light).
    pub max_depth: u32,
    /// Russian roulette.
    pub roulette: Roulette,
    /// Whether vertex normals shade smooth models or every triangle is shaded flat.
    #[serde(default)]
    pub normals: ShadingNormals,
    /// How the GGX lobe's microfacet normals are drawn by BRDF sampling.
    #[serde(default)]
    pub ggx_sampling: GgxSampling,
    /// How the numbers of a pixel's samples are placed.
    #[serde(default)]
    pub sampler: Sampler,
    /// Independently randomised replicas per pixel, from whose spread the film estimates the
    /// error of stratified and low-discrepancy samples (the independent sampler needs none).
    #[serde(default = "default_replicas")]
    pub replicas: u32,
    /// Which implementation of the path tracer renders: the reference `trace_path` or the fast
    /// one. Both give the same samples (the fast one is tested against the reference, bit for
    /// bit), so the choice changes the speed, not the image.
    #[serde(default)]
    pub integrator: Integrator,
}

/// Replicas of the built-in settings.
const fn default_replicas() -> u32 {
    DEFAULT_REPLICAS
}

/// The built-in number of replicas: see docs/performance.md for the measurements behind it.
pub const DEFAULT_REPLICAS: u32 = 4;

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            direct: DirectStrategy::Mis,
            indirect: IndirectStrategy::Brdf,
            mis: MisWeighting::default(),
            light_pick: LightPick::Power,
            max_depth: 0,
            roulette: Roulette::default(),
            normals: ShadingNormals::Shading,
            ggx_sampling: GgxSampling::default(),
            sampler: Sampler::default(),
            replicas: DEFAULT_REPLICAS,
            integrator: Integrator::default(),
        }
    }
}

impl RenderSettings {
    /// Checks every parameter that applies; an error names the parameter and the value.
    pub fn validate(&self) -> Result<()> {
        if self.mis.heuristic == Heuristic::Power {
            check_beta(self.mis.beta)?;
        }
        if self.mis.heuristic == Heuristic::Cutoff {
            check_cutoff_alpha(self.mis.cutoff_alpha)?;
        }
        check_replicas(self.replicas)?;
        let survival = self.roulette.survival_probability;
        if self.roulette.mode == RouletteMode::Fixed {
            check_survival_probability(survival)?;
        }
        if self.max_depth == 0 && self.roulette.mode == RouletteMode::Off {
            return Err(Error::Setting(
                "max-depth 0 (unlimited) with rr=off never ends a path in a closed scene; set a max depth or a roulette mode".into(),
            ));
        }
        if self.max_depth == 0 && self.roulette.mode == RouletteMode::Fixed && survival >= 1.0 {
            return Err(Error::Setting(
                "max-depth 0 (unlimited) with rr-prob 1 never ends a path in a closed scene".into(),
            ));
        }
        Ok(())
    }

    /// A label such as `direct=mis,indirect=brdf,heuristic=power,beta=2,light-pick=power`, in the
    /// words of the command line: the two strategies always, then every other setting that
    /// applies and differs from the default (depth and roulette included), so that two runs
    /// with different labels differ and [`SettingsPatch`] parses a label back into the settings.
    /// The integrator is named too when it is not the default: both give the same estimate, but
    /// a curve or a report row of each must still say which one ran.
    #[must_use]
    pub fn label(&self) -> String {
        let builtin = Self::default();
        let mut label = format!("direct={},indirect={}", self.direct.name(), self.indirect.name());
        if self.direct == DirectStrategy::Mis {
            label += &format!(",heuristic={}", self.mis.heuristic.name());
            match self.mis.heuristic {
                Heuristic::Power => label += &format!(",beta={}", self.mis.beta),
                Heuristic::Cutoff => label += &format!(",cutoff-alpha={}", self.mis.cutoff_alpha),
                _ => {}
            }
        }
        if self.direct.samples_lights() {
            label += &format!(",light-pick={}", self.light_pick.name());
        }
        if self.max_depth != builtin.max_depth {
            label += &format!(",max-depth={}", self.max_depth);
        }
        if self.roulette != builtin.roulette {
            label += &format!(",rr={}", self.roulette.mode.name());
            if self.roulette.mode != RouletteMode::Off {
                label += &format!(",rr-depth={}", self.roulette.start_depth);
            }
            if self.roulette.mode == RouletteMode::Fixed {
                label += &format!(",rr-prob={}", self.roulette.survival_probability);
            }
        }
        if self.normals != ShadingNormals::Shading {
            label += &format!(",normals={}", self.normals.name());
        }
        if self.ggx_sampling != builtin.ggx_sampling {
            label += &format!(",ggx-sampling={}", self.ggx_sampling.name());
        }
        if self.sampler != builtin.sampler {
            label += &format!(",sampler={}", self.sampler.name());
        }
        if !self.sampler.samples_are_independent() && self.replicas != builtin.replicas {
            label += &format!(",replicas={}", self.replicas);
        }
        if self.integrator != builtin.integrator {
            label += &format!(",integrator={}", self.integrator.name());
        }
        label
    }
}
