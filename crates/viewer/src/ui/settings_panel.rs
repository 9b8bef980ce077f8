//! The side panel: the scene, the estimator of A (and B) and its integrator, the sampler, the
//! reference and saving.
//! Built from the same enums as the command line, and showing only what applies to the scene: no
//! light-sampling choice without emitters, no heuristic where MIS has nothing to weigh.

use egui::{Color32, DragValue, RichText, Slider, TextEdit, Ui};
use pathlab_render::heuristic::Heuristic;
use pathlab_render::integrator_choice::Integrator;
use pathlab_render::material::{GgxSampling, MaterialKind};
use pathlab_render::sampler::Sampler;
use pathlab_render::scene::SceneSummary;
use pathlab_render::settings::{RenderSettings, MAX_REPLICAS};
use pathlab_render::shading::ShadingNormals;
use pathlab_render::strategy::{DirectStrategy, IndirectStrategy, LightPick, RouletteMode};

use crate::image_io::ImageFormat;
use crate::state::UiState;
use crate::ui::{curve_color, half_badge, Action};
use crate::worker::{SceneInfo, Snapshot, HALF_A, HALF_B};

/// Draws the side panel's contents.
pub fn settings_panel_ui(
    ui: &mut Ui,
    state: &mut UiState,
    scene: Option<&SceneInfo>,
    snapshot: Option<&Snapshot>,
    actions: &mut Vec<Action>,
) {
    // Up and down only: every row fits the panel's width (or widens the panel), so that no
    // control is ever cut at its side.
    egui::ScrollArea::vertical().auto_shrink([false, false]).show(ui, |ui| {
        crate::ui::expose_visible_rect(ui);
        scene_section(ui, state, scene, actions);
        let Some(scene) = scene else { return };
        ui.separator();
        environment_section(ui, state, scene);
        ui.separator();
        for half in [HALF_A, HALF_B] {
            if half == HALF_B && !state.compare {
                continue;
            }
            let color = snapshot
                .and_then(|snapshot| snapshot.halves.get(half))
                .map_or(Color32::GRAY, |half| curve_color(half.curve));
            ui.horizontal(|ui| {
                half_badge(ui, half, color);
                ui.label(RichText::new("Configuration").strong());
                if half == HALF_B {
                    ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                        if ui.small_button("B = A").on_hover_text("Copy A's settings to B").clicked() {
                            state.settings[HALF_B] = state.settings[HALF_A];
                        }
                        if ui.small_button("Swap").on_hover_text("Swap the settings of A and B").clicked() {
                            state.settings.swap(HALF_A, HALF_B);
                        }
                    });
                }
            });
            let salt = if half == HALF_A { "settings-a" } else { "settings-b" };
            configuration_ui(ui, salt, &mut state.settings[half], &scene.summary);
            ui.add_space(6.0);
        }
        let mut compare = state.compare;
        if ui
            .checkbox(&mut compare, "A/B compare")
            .on_hover_text(
                "Split the image: A on the left, B on the right, rendered alternately with equal sample counts (C)",
            )
            .changed()
        {
            set_compare(state, compare, &scene.summary);
        }
        ui.separator();
        sampler_section(ui, state);
        ui.separator();
        reference_section(ui, state, snapshot, actions);
        ui.separator();
        save_section(ui, state, actions);
    });
}

/// Turns A/B mode on (B starts as the counterpart of A) or off.
pub fn set_compare(state: &mut UiState, compare: bool, summary: &SceneSummary) {
    if compare && !state.compare {
        state.settings[HALF_B] = state.settings[HALF_A].counterpart(summary);
    }
    state.compare = compare;
}

fn scene_section(ui: &mut Ui, state: &mut UiState, scene: Option<&SceneInfo>, actions: &mut Vec<Action>) {
    ui.label(RichText::new("Scene").strong());
    match scene {
        Some(scene) => {
            let name = scene
                .path
                .file_name()
                .map_or_else(|| scene.path.display().to_string(), |name| name.to_string_lossy().into_owned());
            ui.label(RichText::new(name).monospace()).on_hover_text(scene.path.display().to_string());
            let summary = &scene.summary;
            ui.label(
                RichText::new(format!(
                    "{} triangles · {} emitters · {}×{}",
                    summary.triangles, summary.emitters, scene.width, scene.height
                ))
                .small(),
            );
            let kinds: Vec<String> =
                summary.material_kinds.iter().map(|kind| format!("{kind:?}").to_lowercase()).collect();
            ui.label(RichText::new(format!("materials: {}", kinds.join(", "))).small());
            for warning in &scene.warnings {
                ui.label(RichText::new(format!("warning: {warning}")).small().color(ui.visuals().warn_fg_color));
            }
            for note in &scene.notes {
                ui.label(RichText::new(format!("note: {note}")).small());
            }
        }
        None => {
            ui.label(RichText::new("No scene loaded.").italics());
        }
    }
    right_to_left_row(ui, |ui| {
        if ui
            .add_enabled(scene.is_some(), egui::Button::new("Reload"))
            .on_hover_text("Open the scene file again")
            .clicked()
        {
            actions.push(Action::ReloadScene);
        }
        let open = ui.button("Open").clicked();
        let edit = ui.add(
            TextEdit::singleline(&mut state.open_path)
                .hint_text("scene .toml or .obj (or drop a file)")
                .desired_width(ui.available_width()),
        );
        let enter = edit.lost_focus() && ui.input(|input| input.key_pressed(egui::Key::Enter));
        if (open || enter) && !state.open_path.trim().is_empty() {
            actions.push(Action::OpenScene(state.open_path.trim().into()));
        }
    });
}

/// The environment light: on or off, its scale, and what it is.
fn environment_section(ui: &mut Ui, state: &mut UiState, scene: &SceneInfo) {
    ui.label(RichText::new("Environment").strong());
    let environment = &mut state.environment;
    ui.horizontal(|ui| {
        ui.checkbox(&mut environment.on, "Sky light").on_hover_text(
            "Light from infinitely far away, seen by every ray that leaves the scene (--env); \
             off is --env none. Drop a .exr map that is not the image's size on the window to use it.",
        );
        ui.add_enabled(
            environment.on,
            DragValue::new(&mut environment.scale).speed(0.01).range(0.0..=1.0e6).prefix("scale "),
        )
        .on_hover_text("Factor on the sky's radiance (--env-scale)");
    });
    let what = scene.environment.clone().unwrap_or_else(|| "none".into());
    ui.label(RichText::new(format!("now: {what}")).small());
    if let Some(map) = environment.map.clone() {
        let name =
            map.file_name().map_or_else(|| map.display().to_string(), |name| name.to_string_lossy().into_owned());
        ui.horizontal(|ui| {
            ui.label(RichText::new(format!("map: {name}")).small().monospace())
                .on_hover_text(map.display().to_string());
            if ui.small_button("Scene's own").on_hover_text("Go back to the scene's own sky").clicked() {
                environment.map = None;
            }
        });
    }
}

/// A row one widget high, filled from the right: buttons first, then a text field that takes
/// what is left (a field sized from the available width would feed back into the panel's width).
fn right_to_left_row(ui: &mut Ui, add_contents: impl FnOnce(&mut Ui)) {
    let size = egui::vec2(ui.available_width(), ui.spacing().interact_size.y);
    ui.allocate_ui_with_layout(size, egui::Layout::right_to_left(egui::Align::Center), add_contents);
}

/// The controls of one configuration. `salt` keeps A's and B's widgets apart.
pub fn configuration_ui(ui: &mut Ui, salt: &str, settings: &mut RenderSettings, summary: &SceneSummary) {
    egui::Grid::new(salt).num_columns(2).spacing([8.0, 5.0]).show(ui, |ui| {
        if summary.direct_strategies.len() > 1 {
            ui.label("Direct light");
            ui.horizontal_wrapped(|ui| {
                for strategy in summary.direct_strategies.iter().copied() {
                    ui.selectable_value(&mut settings.direct, strategy, strategy.name())
                        .on_hover_text(direct_help(strategy));
                }
            });
            ui.end_row();
        }
        if settings.direct == DirectStrategy::Mis && summary.light_sampling_applies {
            ui.label("MIS heuristic");
            // A menu rather than a row of buttons: four names wrap in a narrow panel, and a grid
            // row does not grow with a wrapped cell, so the second line would cover the next row.
            egui::ComboBox::from_id_salt((salt, "heuristic"))
                .selected_text(settings.mis.heuristic.name())
                .show_ui(ui, |ui| {
                    for heuristic in Heuristic::ALL {
                        ui.selectable_value(&mut settings.mis.heuristic, heuristic, heuristic.name())
                            .on_hover_text(heuristic_help(heuristic));
                    }
                })
                .response
                .on_hover_text(heuristic_help(settings.mis.heuristic));
            ui.end_row();
            match settings.mis.heuristic {
                Heuristic::Power => {
                    let label = ui.label("beta");
                    ui.add(Slider::new(&mut settings.mis.beta, 0.0..=8.0).step_by(0.25))
                        .labelled_by(label.id)
                        .on_hover_text("Exponent of the power heuristic; 2 is Veach's recommendation, 1 is balance");
                    ui.end_row();
                }
                Heuristic::Cutoff => {
                    let label = ui.label("alpha");
                    ui.add(Slider::new(&mut settings.mis.cutoff_alpha, 0.0..=1.0).step_by(0.01))
                        .labelled_by(label.id)
                        .on_hover_text("Strategies below alpha times the largest pdf get no weight");
                    ui.end_row();
                }
                _ => {}
            }
        }
        if settings.direct.samples_lights() && summary.emitters > 0 {
            ui.label("Light pick");
            ui.horizontal(|ui| {
                for pick in LightPick::ALL {
                    ui.selectable_value(&mut settings.light_pick, pick, pick.name()).on_hover_text(match pick {
                        LightPick::Area => "Uniformly by area over all emitters",
                        LightPick::Power => "In proportion to emitted power (area × luminance)",
                    });
                }
            });
            ui.end_row();
        }
        if summary.indirect_strategies.len() > 1 {
            ui.label("Continuation");
            ui.horizontal(|ui| {
                for strategy in summary.indirect_strategies.iter().copied() {
                    ui.selectable_value(&mut settings.indirect, strategy, strategy.name())
                        .on_hover_text(match strategy {
                        IndirectStrategy::Brdf if summary.has_phong => {
                            "Importance-sample the BRDF: the lobe mixture of each Phong material, cosine for Lambertian"
                        }
                        IndirectStrategy::Brdf => "Importance-sample the BRDF (cosine for Lambertian)",
                        IndirectStrategy::Cosine => "Cosine-weighted hemisphere",
                        IndirectStrategy::Uniform => "Uniform hemisphere in solid angle",
                    });
                }
            });
            ui.end_row();
        }
        if summary.has_vertex_normals {
            ui.label("Normals");
            ui.horizontal(|ui| {
                for normals in ShadingNormals::ALL {
                    ui.selectable_value(&mut settings.normals, normals, normals.name()).on_hover_text(match normals {
                        ShadingNormals::Shading => "Interpolated vertex normals: smooth models look smooth",
                        ShadingNormals::Geometric => "The triangles' own normals: every model looks faceted",
                    });
                }
            });
            ui.end_row();
        }
        if summary.material_kinds.contains(&MaterialKind::Ggx) {
            ui.label("GGX sampling");
            ui.add_enabled_ui(settings.indirect == IndirectStrategy::Brdf, |ui| {
                ui.horizontal(|ui| {
                    for sampling in GgxSampling::ALL {
                        ui.selectable_value(&mut settings.ggx_sampling, sampling, sampling.name()).on_hover_text(
                            match sampling {
                                GgxSampling::Ndf => "Microfacet normals from D(m) cos θm (Walter et al. 2007)",
                                GgxSampling::Vndf => {
                                    "Only the normals visible from the viewer (Heitz 2018): less noise at grazing views"
                                }
                            },
                        );
                    }
                })
            })
            .response
            .on_disabled_hover_text("Applies when the continuation samples the BRDF");
            ui.end_row();
        }
        ui.label("Sampler");
        egui::ComboBox::from_id_salt((salt, "sampler"))
            .selected_text(settings.sampler.name())
            .show_ui(ui, |ui| {
                for sampler in Sampler::ALL {
                    ui.selectable_value(&mut settings.sampler, sampler, sampler.name())
                        .on_hover_text(sampler_help(sampler));
                }
            })
            .response
            .on_hover_text(sampler_help(settings.sampler));
        ui.end_row();
        if !settings.sampler.samples_are_independent() {
            let label = ui.label("Replicas");
            ui.add(DragValue::new(&mut settings.replicas).range(1..=MAX_REPLICAS).speed(0.05))
                .labelled_by(label.id)
                .on_hover_text(
                    "Independently randomised replicas per pixel: the error is estimated from the spread of their \
                     means (the sample variance of correlated samples overstates it). Each pass renders one \
                     round of them; 1 leaves the error unestimated",
                );
            ui.end_row();
        }
        let label = ui.label("Max depth");
        ui.add(DragValue::new(&mut settings.max_depth).range(0..=256).speed(0.1).custom_formatter(|value, _| {
            if value < 0.5 {
                "unlimited".into()
            } else {
                format!("{value:.0}")
            }
        }))
        .labelled_by(label.id)
        .on_hover_text("Path segments including the camera ray: 1 shows emitters, 2 adds direct light; 0 is unlimited");
        ui.end_row();
        ui.label("Roulette");
        ui.horizontal(|ui| {
            for mode in RouletteMode::ALL {
                ui.selectable_value(&mut settings.roulette.mode, mode, mode.name()).on_hover_text(match mode {
                    RouletteMode::Off => "Never end paths at random (only max depth ends them)",
                    RouletteMode::Fixed => "A fixed survival probability after the start depth",
                    RouletteMode::Throughput => {
                        "Survival min(max throughput channel, 0.95), as in Mitsuba 3 and pbrt-v4"
                    }
                });
            }
        });
        ui.end_row();
        if settings.roulette.mode != RouletteMode::Off {
            let label = ui.label("RR from depth");
            ui.add(DragValue::new(&mut settings.roulette.start_depth).range(1..=64).speed(0.1)).labelled_by(label.id);
            ui.end_row();
        }
        if settings.roulette.mode == RouletteMode::Fixed {
            let label = ui.label("Survival");
            ui.add(Slider::new(&mut settings.roulette.survival_probability, 0.05..=1.0).step_by(0.05))
                .labelled_by(label.id)
                .on_hover_text("Probability that a path continues at each vertex after the start depth");
            ui.end_row();
        }
        ui.label("Integrator");
        egui::ComboBox::from_id_salt((salt, "integrator"))
            .selected_text(settings.integrator.name())
            .show_ui(ui, |ui| {
                for integrator in Integrator::ALL {
                    ui.selectable_value(&mut settings.integrator, integrator, integrator.name())
                        .on_hover_text(integrator_help(integrator));
                }
            })
            .response
            .on_hover_text(integrator_help(settings.integrator));
        ui.end_row();
    });
    if summary.direct_strategies.len() == 1 {
        let reason = if summary.emitters == 0 { "no emitters" } else { "only mirrors" };
        ui.label(
            RichText::new(format!("Light sampling does not apply ({reason}): direct light by BRDF sampling only."))
                .small()
                .weak(),
        );
    }
    if let Err(error) = settings.validate() {
        ui.label(RichText::new(error.to_string()).color(ui.visuals().error_fg_color));
    }
}

fn sampler_section(ui: &mut Ui, state: &mut UiState) {
    egui::Grid::new("sampler").num_columns(2).spacing([8.0, 5.0]).show(ui, |ui| {
        let label = ui.label("Seed");
        ui.horizontal(|ui| {
            ui.add(DragValue::new(&mut state.seed).speed(0.2)).labelled_by(label.id);
            if ui.small_button("next").on_hover_text("Seed + 1: an independent render of the same settings").clicked() {
                state.seed = state.seed.wrapping_add(1);
            }
        });
        ui.end_row();
        let label = ui.label("Stop at");
        ui.add(
            DragValue::new(&mut state.target_spp)
                .range(0..=1_000_000)
                .speed(1.0)
                .custom_formatter(|value, _| if value < 0.5 { "never".into() } else { format!("{value:.0} spp") })
                .custom_parser(|text| {
                    let text = text.trim().trim_end_matches("spp").trim();
                    if text == "never" {
                        Some(0.0)
                    } else {
                        text.parse().ok()
                    }
                }),
        )
        .labelled_by(label.id)
        .on_hover_text("Pause when every configuration has this many samples per pixel");
        ui.end_row();
    });
}

fn reference_section(ui: &mut Ui, state: &mut UiState, snapshot: Option<&Snapshot>, actions: &mut Vec<Action>) {
    ui.label(RichText::new("Reference").strong());
    match snapshot.and_then(|snapshot| snapshot.reference.as_deref()) {
        Some(name) => {
            ui.label(RichText::new(name).small().monospace());
        }
        None => {
            ui.label(RichText::new("none: the plot shows the film's own estimate of the RMSE").small().weak());
        }
    }
    right_to_left_row(ui, |ui| {
        let load = ui.button("Load").clicked();
        ui.add(
            TextEdit::singleline(&mut state.reference_path)
                .hint_text("reference .exr")
                .desired_width(ui.available_width()),
        );
        if load && !state.reference_path.trim().is_empty() {
            actions.push(Action::LoadReference(state.reference_path.trim().into()));
        }
    });
    ui.horizontal(|ui| {
        if ui.button("Use A as reference").on_hover_text("Take A's current mean image as ground truth").clicked() {
            actions.push(Action::ReferenceFromLane(HALF_A));
        }
        if ui
            .add_enabled(snapshot.is_some_and(|snapshot| snapshot.reference.is_some()), egui::Button::new("Clear"))
            .clicked()
        {
            actions.push(Action::ClearReference);
        }
    });
}

fn save_section(ui: &mut Ui, state: &mut UiState, actions: &mut Vec<Action>) {
    ui.label(RichText::new("Save").strong());
    ui.add(
        TextEdit::singleline(&mut state.save_stem)
            .hint_text("output path without extension")
            .desired_width(ui.available_width()),
    );
    ui.horizontal(|ui| {
        if ui.button("Save EXR").on_hover_text("Linear float RGB mean image (-a/-b suffixes in A/B mode)").clicked() {
            actions.push(Action::Save(ImageFormat::Exr));
        }
        if ui.button("Save PNG").on_hover_text("sRGB after the exposure").clicked() {
            actions.push(Action::Save(ImageFormat::Png));
        }
    });
}

const fn sampler_help(sampler: Sampler) -> &'static str {
    match sampler {
        Sampler::Independent => "Independent uniform numbers: the sample variance measures the error",
        Sampler::Stratified => "Jittered strata in sets of 16 per replica, a permutation per dimension",
        Sampler::Sobol => "Owen-scrambled Sobol points (Burley 2020): every power-of-two prefix stratified",
    }
}

/// Both integrators give the same estimate, so the hover says what differs: how the paths are
/// traced, and so the speed.
const fn integrator_help(integrator: Integrator) -> &'static str {
    match integrator {
        Integrator::Reference => {
            "trace_path, one path at a time as in the lecture's pseudo-code: the readable reference; \
             the same estimate as fast"
        }
        Integrator::Fast => {
            "The wavefront: a batch of paths advanced stage by stage, faster; the same estimate as the reference"
        }
    }
}

const fn direct_help(strategy: DirectStrategy) -> &'static str {
    match strategy {
        DirectStrategy::Light => "Next-event estimation: sample a point on the luminaires and trace a shadow ray",
        DirectStrategy::Brdf => "Only emission found by the continuation ray",
        DirectStrategy::Mis => "Both, combined with the MIS heuristic",
    }
}

const fn heuristic_help(heuristic: Heuristic) -> &'static str {
    match heuristic {
        Heuristic::Constant => "Equal shares (1/2 when both strategies can produce the sample)",
        Heuristic::Balance => "p_this / (p_this + p_other): Veach's provably good default",
        Heuristic::Power => "p^beta / (p^beta + q^beta); beta = 2 is Veach's recommendation",
        Heuristic::Maximum => "All weight to the strategy with the larger pdf",
        Heuristic::Cutoff => "Balance over the strategies whose pdf is at least alpha times the largest",
    }
}
