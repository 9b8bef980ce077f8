//! Display transforms: exposure and the sRGB transfer curve (IEC 61966-2-1).

use crate::Rgb;

/// Linear radiance times 2^`exposure_stops`, encoded as 8-bit sRGB with clamping.
#[must_use]
pub fn srgb8_from_linear(radiance: Rgb, exposure_stops: f32) -> [u8; 3] {
    let scale = exposure_stops.exp2();
    (radiance * scale).to_array().map(|value| {
        let value = if value.is_finite() { value.clamp(0.0, 1.0) } else { 0.0 };
        let encoded = if value <= 0.003_130_8 { 12.92 * value } else { 1.055 * value.powf(1.0 / 2.4) - 0.055 };
        (encoded * 255.0 + 0.5) as u8
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_endpoints_and_midpoint() {
        assert_eq!(srgb8_from_linear(Rgb::ZERO, 0.0), [0; 3]);
        assert_eq!(srgb8_from_linear(Rgb::ONE, 0.0), [255; 3]);
        assert_eq!(srgb8_from_linear(Rgb::splat(0.25), 1.0), [188; 3], "0.5 linear is 188 in sRGB");
        assert_eq!(srgb8_from_linear(Rgb::splat(f32::NAN), 0.0), [0; 3]);
    }
}
