//! The top bar: run control, A/B mode, what the image shows and its exposure.

use egui::{RichText, Slider, Ui};

use crate::display::DisplayMode;
use crate::state::UiState;
use crate::ui::settings_panel::set_compare;
use crate::ui::Action;
use crate::worker::SceneInfo;

/// Draws the toolbar.
pub fn toolbar_ui(ui: &mut Ui, state: &mut UiState, scene: Option<&SceneInfo>, actions: &mut Vec<Action>) {
    ui.horizontal(|ui| {
        ui.label(RichText::new("pathlab").strong().size(15.0));
        ui.separator();
        let (icon, tip) = if state.paused {
            ("Resume", "Continue accumulating (Space)")
        } else {
            ("Pause", "Stop accumulating (Space)")
        };
        if ui.button(icon).on_hover_text(tip).clicked() {
            state.paused = !state.paused;
        }
        if ui.button("Reset").on_hover_text("Forget every sample and start again (R)").clicked() {
            actions.push(Action::Reset);
        }
        let mut compare = state.compare;
        if ui
            .add_enabled(scene.is_some(), egui::Button::selectable(compare, "A/B"))
            .on_hover_text("Split view: A left, B right, equal sample counts (C)")
            .clicked()
        {
            compare = !compare;
            if let Some(scene) = scene {
                set_compare(state, compare, &scene.summary);
            }
        }
        ui.separator();
        for mode in DisplayMode::ALL {
            ui.selectable_value(&mut state.display.mode, mode, mode.name()).on_hover_text(mode.description());
        }
        ui.separator();
        ui.add(Slider::new(&mut state.display.exposure, -10.0..=10.0).step_by(0.1).text("exposure (EV)"))
            .on_hover_text("Stops of exposure for the radiance; double-click the number to type");
        if ui.small_button("0").on_hover_text("Exposure 0").clicked() {
            state.display.exposure = 0.0;
        }
    });
}
