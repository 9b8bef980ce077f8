//! What one source says about the settings: a scene file's `[render]` table, a set of
//! command-line flags, or a `key=value` list (`pathlab report --config`, the viewer's `--a` and
//! `--b`). Every field is optional; patches are laid over each other and resolved once, so each
//! value is checked, and each default chosen, in this one place for every front end.

use std::str::FromStr;

use crate::error::{Error, Result};
use crate::film::ErrorEstimate;
use crate::heuristic::{Heuristic, MisWeighting};
use crate::integrator_choice::Integrator;
use crate::material::GgxSampling;
use crate::sampler::Sampler;
use crate::shading::ShadingNormals;
use crate::strategy::{DirectStrategy, IndirectStrategy, LightPick, RouletteMode};

use super::{check_beta, check_cutoff_alpha, check_survival_probability, RenderSettings, Roulette};

/// The keys of a `key=value` list, in the words of the command line (`_` is accepted for `-`).
pub const KEYS: [&str; 18] = [
    "direct",
    "indirect",
    "heuristic",
    "beta",
    "cutoff-alpha",
    "light-pick",
    "max-depth",
    "rr",
    "rr-depth",
    "rr-prob",
    "normals",
    "ggx-sampling",
    "sampler",
    "replicas",
    "integrator",
    "seed",
    "spp",
    "exposure",
];

/// Settings one source gives; `None` leaves the value to the sources below it.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SettingsPatch {
    /// Direct-light strategy.
    pub direct: Option<DirectStrategy>,
    /// Continuation sampler.
    pub indirect: Option<IndirectStrategy>,
    /// MIS heuristic.
    pub heuristic: Option<Heuristic>,
    /// Exponent of the power heuristic.
    pub beta: Option<f32>,
    /// Threshold of the cutoff heuristic.
    pub cutoff_alpha: Option<f32>,
    /// How light sampling picks an emitter.
    pub light_pick: Option<LightPick>,
    /// Path segments including the camera ray; 0 or -1 is unlimited.
    pub max_depth: Option<i64>,
    /// Russian roulette mode; when absent and `rr_prob` is given, `fixed`.
    pub rr: Option<RouletteMode>,
    /// Path segments before roulette starts.
    pub rr_depth: Option<u32>,
    /// Survival probability of fixed roulette.
    pub rr_prob: Option<f32>,
    /// Vertex (shading) or geometric normals.
    pub normals: Option<ShadingNormals>,
    /// How the GGX lobe's microfacet normals are sampled.
    pub ggx_sampling: Option<GgxSampling>,
    /// How the numbers of a pixel's samples are placed.
    pub sampler: Option<Sampler>,
    /// Independently randomised replicas per pixel for the error estimate.
    pub replicas: Option<u32>,
    /// Which implementation of the path tracer renders (both give the same estimate).
    pub integrator: Option<Integrator>,
    /// Seed of the counter-based sampler.
    pub seed: Option<u64>,
    /// Samples per pixel.
    pub spp: Option<u32>,
    /// Exposure in stops of displayed and PNG images.
    pub exposure: Option<f32>,
}

/// A patch resolved over the built-in defaults and checked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResolvedSettings {
    /// The estimator.
    pub settings: RenderSettings,
    /// Seed of the counter-based sampler (default 0).
    pub seed: u64,
    /// Samples per pixel, if any source gave them (`pathlab render` then renders 16, the
    /// viewer renders until stopped).
    pub spp: Option<u32>,
    /// Exposure in stops, if any source gave it (the front ends then use 0).
    pub exposure: Option<f32>,
}

impl SettingsPatch {
    /// This patch with every value that `over` gives replaced by `over`'s.
    #[must_use]
    pub fn overlay(self, over: &Self) -> Self {
        Self {
            direct: over.direct.or(self.direct),
            indirect: over.indirect.or(self.indirect),
            heuristic: over.heuristic.or(self.heuristic),
            beta: over.beta.or(self.beta),
            cutoff_alpha: over.cutoff_alpha.or(self.cutoff_alpha),
            light_pick: over.light_pick.or(self.light_pick),
            max_depth: over.max_depth.or(self.max_depth),
            rr: over.rr.or(self.rr),
            rr_depth: over.rr_depth.or(self.rr_depth),
            rr_prob: over.rr_prob.or(self.rr_prob),
            normals: over.normals.or(self.normals),
            ggx_sampling: over.ggx_sampling.or(self.ggx_sampling),
            sampler: over.sampler.or(self.sampler),
            replicas: over.replicas.or(self.replicas),
            integrator: over.integrator.or(self.integrator),
            seed: over.seed.or(self.seed),
            spp: over.spp.or(self.spp),
            exposure: over.exposure.or(self.exposure),
        }
    }

    /// The settings this patch gives over the built-in defaults, every value checked; an error
    /// names the setting and the value.
    pub fn resolve(&self) -> Result<ResolvedSettings> {
        let builtin = RenderSettings::default();
        let max_depth = match self.max_depth {
            None | Some(0) | Some(-1) => 0,
            Some(depth) if depth > 0 && depth <= i64::from(u32::MAX) => depth as u32,
            Some(depth) => {
                return Err(Error::Setting(format!(
                    "max-depth must be a positive number of segments, or 0 or -1 for unlimited; got {depth}"
                )))
            }
        };
        let roulette_mode =
            self.rr.unwrap_or(if self.rr_prob.is_some() { RouletteMode::Fixed } else { builtin.roulette.mode });
        let settings = RenderSettings {
            direct: self.direct.unwrap_or(builtin.direct),
            indirect: self.indirect.unwrap_or(builtin.indirect),
            mis: MisWeighting {
                heuristic: self.heuristic.unwrap_or(builtin.mis.heuristic),
                beta: self.beta.unwrap_or(builtin.mis.beta),
                cutoff_alpha: self.cutoff_alpha.unwrap_or(builtin.mis.cutoff_alpha),
            },
            light_pick: self.light_pick.unwrap_or(builtin.light_pick),
            max_depth,
            roulette: Roulette {
                mode: roulette_mode,
                start_depth: self.rr_depth.unwrap_or(builtin.roulette.start_depth),
                survival_probability: self.rr_prob.unwrap_or(builtin.roulette.survival_probability),
            },
            normals: self.normals.unwrap_or(builtin.normals),
            ggx_sampling: self.ggx_sampling.unwrap_or(builtin.ggx_sampling),
            sampler: self.sampler.unwrap_or(builtin.sampler),
            replicas: self.replicas.unwrap_or(builtin.replicas),
            integrator: self.integrator.unwrap_or(builtin.integrator),
        };
        // A value that is given is checked even where it does not apply (a beta under the balance
        // heuristic): a scene file that says `beta = -3` is wrong whatever else it says.
        self.beta.map(check_beta).transpose()?;
        self.cutoff_alpha.map(check_cutoff_alpha).transpose()?;
        self.rr_prob.map(check_survival_probability).transpose()?;
        settings.validate()?;
        if self.spp == Some(0) {
            return Err(Error::Setting("spp must be at least 1".into()));
        }
        if let (Some(spp), ErrorEstimate::Replicas(replicas)) =
            (self.spp, settings.sampler.error_estimate(settings.replicas))
        {
            if spp % replicas != 0 {
                return Err(Error::Setting(format!(
                    "spp {spp} is not a multiple of replicas {replicas}: sampler={} estimates the error from equal replicas, sample s going to replica s mod {replicas}",
                    settings.sampler.name()
                )));
            }
        }
        if let Some(exposure) = self.exposure.filter(|exposure| !exposure.is_finite()) {
            return Err(Error::Setting(format!("exposure must be a finite number of stops, got {exposure}")));
        }
        Ok(ResolvedSettings { settings, seed: self.seed.unwrap_or(0), spp: self.spp, exposure: self.exposure })
    }
}

impl From<RenderSettings> for SettingsPatch {
    /// Every estimator value of `settings`, to lay other patches over.
    fn from(settings: RenderSettings) -> Self {
        Self {
            direct: Some(settings.direct),
            indirect: Some(settings.indirect),
            heuristic: Some(settings.mis.heuristic),
            beta: Some(settings.mis.beta),
            cutoff_alpha: Some(settings.mis.cutoff_alpha),
            light_pick: Some(settings.light_pick),
            max_depth: Some(i64::from(settings.max_depth)),
            rr: Some(settings.roulette.mode),
            rr_depth: Some(settings.roulette.start_depth),
            rr_prob: Some(settings.roulette.survival_probability),
            normals: Some(settings.normals),
            ggx_sampling: Some(settings.ggx_sampling),
            sampler: Some(settings.sampler),
            replicas: Some(settings.replicas),
            integrator: Some(settings.integrator),
            ..Self::default()
        }
    }
}

impl FromStr for SettingsPatch {
    type Err = Error;

    /// Parses a comma-separated `key=value` list in the words of the command line, such as
    /// `direct=light,heuristic=balance,max-depth=4` (the form [`RenderSettings::label`] writes).
    /// Values are checked for their type here and for their range by [`Self::resolve`].
    fn from_str(text: &str) -> Result<Self> {
        let mut patch = Self::default();
        for pair in text.split(',').map(str::trim).filter(|pair| !pair.is_empty()) {
            let (key, value) =
                pair.split_once('=').ok_or_else(|| Error::Setting(format!("`{pair}` is not key=value")))?;
            let key = key.trim().replace('_', "-");
            let value = value.trim();
            match key.as_str() {
                "direct" => patch.direct = Some(pick(&DirectStrategy::ALL, value, DirectStrategy::name, &key)?),
                "indirect" => patch.indirect = Some(pick(&IndirectStrategy::ALL, value, IndirectStrategy::name, &key)?),
                "heuristic" => patch.heuristic = Some(pick(&Heuristic::ALL, value, Heuristic::name, &key)?),
                "light-pick" => patch.light_pick = Some(pick(&LightPick::ALL, value, LightPick::name, &key)?),
                "rr" => patch.rr = Some(pick(&RouletteMode::ALL, value, RouletteMode::name, &key)?),
                "normals" => patch.normals = Some(pick(&ShadingNormals::ALL, value, ShadingNormals::name, &key)?),
                "ggx-sampling" => patch.ggx_sampling = Some(pick(&GgxSampling::ALL, value, GgxSampling::name, &key)?),
                "sampler" => patch.sampler = Some(pick(&Sampler::ALL, value, Sampler::name, &key)?),
                "integrator" => patch.integrator = Some(pick(&Integrator::ALL, value, Integrator::name, &key)?),
                "replicas" => patch.replicas = Some(number(value, &key)?),
                "beta" => patch.beta = Some(number(value, &key)?),
                "cutoff-alpha" => patch.cutoff_alpha = Some(number(value, &key)?),
                "rr-prob" => patch.rr_prob = Some(number(value, &key)?),
                "exposure" => patch.exposure = Some(number(value, &key)?),
                "rr-depth" => patch.rr_depth = Some(number(value, &key)?),
                "spp" => patch.spp = Some(number(value, &key)?),
                "seed" => patch.seed = Some(number(value, &key)?),
                "max-depth" => patch.max_depth = Some(number(value, &key)?),
                _ => return Err(Error::Setting(format!("unknown key `{key}`; use {}", KEYS.join(", ")))),
            }
        }
        Ok(patch)
    }
}

fn number<T: FromStr>(value: &str, key: &str) -> Result<T> {
    let kind = if std::any::type_name::<T>().starts_with('f') { "a number" } else { "a whole number" };
    value.parse().map_err(|_| Error::Setting(format!("{key}: `{value}` is not {kind}")))
}

fn pick<T: Copy>(all: &[T], value: &str, name: fn(T) -> &'static str, key: &str) -> Result<T> {
    all.iter().copied().find(|item| name(*item) == value).ok_or_else(|| {
        let names: Vec<&str> = all.iter().map(|item| name(*item)).collect();
        Error::Setting(format!("{key}: `{value}` is not one of {}", names.join(", ")))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The integrator that is not the default, whichever the default is.
    fn other_integrator() -> Integrator {
        Integrator::ALL.into_iter().find(|&integrator| integrator != Integrator::default()).expect("two integrators")
    }

    #[test]
    fn labels_round_trip() {
        let settings = RenderSettings {
            direct: DirectStrategy::Mis,
            mis: MisWeighting { heuristic: Heuristic::Power, beta: 3.0, cutoff_alpha: 0.1 },
            max_depth: 4,
            roulette: Roulette { mode: RouletteMode::Fixed, start_depth: 2, survival_probability: 0.5 },
            normals: ShadingNormals::Geometric,
            ggx_sampling: GgxSampling::Ndf,
            sampler: Sampler::Sobol,
            replicas: 8,
            integrator: other_integrator(),
            ..RenderSettings::default()
        };
        let label = settings.label();
        assert!(label.contains("ggx-sampling=ndf"), "a sampler that differs from the default is named: {label}");
        assert!(label.contains("sampler=sobol,replicas=8"), "{label}");
        let named = format!(",integrator={}", other_integrator().name());
        assert!(label.ends_with(&named), "an integrator that differs from the default is named: {label}");
        let builtin = RenderSettings { integrator: Integrator::default(), ..settings };
        assert!(!builtin.label().contains("integrator"), "the default integrator is not named");
        assert_ne!(builtin.label(), label, "runs of the two integrators are told apart");
        let independent = RenderSettings { sampler: Sampler::Independent, ..settings };
        assert!(!independent.label().contains("replicas"), "the independent sampler needs no replicas");
        let parsed: SettingsPatch = label.parse().expect("a label parses");
        assert_eq!(parsed.resolve().map(|resolved| resolved.settings).ok(), Some(settings), "{label}");
        assert!(!RenderSettings::default().label().contains("ggx"), "the default sampler is not named");
        let from_settings = SettingsPatch::from(settings).resolve().map(|resolved| resolved.settings).ok();
        assert_eq!(from_settings, Some(settings), "a patch made from settings gives them back");
        let off = RenderSettings {
            max_depth: 3,
            roulette: Roulette { mode: RouletteMode::Off, ..Roulette::default() },
            ..settings
        };
        let parsed: SettingsPatch = off.label().parse().expect("a label parses");
        assert_eq!(parsed.resolve().map(|resolved| resolved.settings).ok(), Some(off), "{}", off.label());
    }

    #[test]
    fn later_patches_win_and_rr_prob_implies_fixed() {
        let file: SettingsPatch = "direct=light,beta=3,seed=7".parse().expect("valid");
        let flags: SettingsPatch = "direct=brdf,rr-prob=0.5".parse().expect("valid");
        let resolved = file.overlay(&flags).resolve().expect("valid");
        assert_eq!(resolved.settings.direct, DirectStrategy::Brdf);
        assert_eq!(resolved.settings.mis.beta, 3.0);
        assert_eq!(resolved.seed, 7);
        assert_eq!(resolved.settings.roulette.mode, RouletteMode::Fixed);
        assert_eq!(resolved.settings.roulette.survival_probability, 0.5);
        assert_eq!(resolved.settings.integrator, Integrator::default(), "no source names one: the default");
        let file: SettingsPatch = "integrator=fast".parse().expect("valid");
        let flags: SettingsPatch = "integrator=reference".parse().expect("valid");
        assert_eq!(file.overlay(&flags).resolve().expect("valid").settings.integrator, Integrator::Reference);
        assert_eq!(
            file.overlay(&SettingsPatch::default()).resolve().expect("valid").settings.integrator,
            Integrator::Fast
        );
        let explicit: SettingsPatch = "rr=throughput".parse().expect("valid");
        let resolved = flags.overlay(&explicit).resolve().expect("valid");
        assert_eq!(resolved.settings.roulette.mode, RouletteMode::Throughput);
    }

    #[test]
    fn bad_values_say_why() {
        let unknown = "direct=sun".parse::<SettingsPatch>().expect_err("sun is no strategy").to_string();
        assert!(unknown.contains("light, brdf, mis"), "{unknown}");
        let sampler = "sampler=halton".parse::<SettingsPatch>().expect_err("no such sampler").to_string();
        assert!(sampler.ends_with("sampler: `halton` is not one of independent, stratified, sobol"), "{sampler}");
        let sampler = "ggx-sampling=beckmann".parse::<SettingsPatch>().expect_err("no such sampler").to_string();
        assert!(sampler.ends_with("ggx-sampling: `beckmann` is not one of ndf, vndf"), "{sampler}");
        let integrator = "integrator=gpu".parse::<SettingsPatch>().expect_err("no such integrator").to_string();
        assert!(integrator.ends_with("integrator: `gpu` is not one of reference, fast"), "{integrator}");
        let key = "bogus=1".parse::<SettingsPatch>().expect_err("no such key").to_string();
        assert!(key.contains("unknown key `bogus`") && key.contains("rr-prob"), "{key}");
        let not_number = "beta=two".parse::<SettingsPatch>().expect_err("not a number").to_string();
        assert!(not_number.contains("beta: `two`"), "{not_number}");
        for (text, message) in [
            ("max-depth=0,rr=off", "never ends a path"),
            ("max-depth=-2", "max-depth must be"),
            ("heuristic=power,beta=-3", "beta must be"),
            ("spp=0", "spp must be at least 1"),
            ("exposure=inf", "exposure must be"),
            ("rr-prob=1.5", "rr-prob, the survival probability"),
            ("sampler=sobol,replicas=0", "replicas must be"),
            ("replicas=65", "replicas must be"),
            ("sampler=sobol,replicas=4,spp=10", "spp 10 is not a multiple of replicas 4"),
        ] {
            let patch: SettingsPatch = text.parse().expect("parses");
            let error = patch.resolve().expect_err(text).to_string();
            assert!(error.contains(message), "{text}: {error}");
        }
    }

    #[test]
    fn scene_file_keys_are_the_command_line_keys() {
        let table: SettingsPatch = toml::from_str(
            "max_depth = 8\nrr_prob = 0.5\ncutoff_alpha = 0.2\nlight_pick = \"area\"\nspp = 4\nggx_sampling = \"ndf\"\nsampler = \"sobol\"\nreplicas = 8\nintegrator = \"fast\"",
        )
        .expect("valid table");
        let list: SettingsPatch =
            "max-depth=8,rr-prob=0.5,cutoff-alpha=0.2,light-pick=area,spp=4,ggx-sampling=ndf,sampler=sobol,replicas=8,integrator=fast"
                .parse()
                .expect("valid");
        assert_eq!(table, list);
        assert_eq!(table.integrator, Some(Integrator::Fast));
        assert!(toml::from_str::<SettingsPatch>("bogus = 1").is_err());
        assert!(toml::from_str::<SettingsPatch>("integrator = \"gpu\"").is_err(), "an unknown integrator is refused");
    }
}
