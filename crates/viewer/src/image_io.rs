//! Writing and reading images as `pathlab render` does: linear float EXR, exposure-scaled sRGB
//! PNG (through a temporary file renamed over the target), and EXR references.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use pathlab_render::tonemap::srgb8_from_linear;
use pathlab_render::Rgb;

/// The image formats the viewer writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    /// OpenEXR, linear 32-bit float RGB.
    Exr,
    /// PNG, 8-bit sRGB after exposure.
    Png,
}

impl ImageFormat {
    /// The file extension.
    #[must_use]
    pub const fn extension(self) -> &'static str {
        match self {
            Self::Exr => "exr",
            Self::Png => "png",
        }
    }

    /// The format named by `path`'s extension.
    pub fn from_path(path: &Path) -> Result<Self> {
        match path.extension().and_then(|extension| extension.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("exr") => Ok(Self::Exr),
            Some("png") => Ok(Self::Png),
            _ => bail!("{}: unknown image type; use a .exr or .png file name", path.display()),
        }
    }
}

/// Writes `pixels` (row-major, top row first) to `path` in the format its extension names.
pub fn write_image(path: &Path, width: u32, height: u32, pixels: &[[f32; 3]], exposure_stops: f32) -> Result<()> {
    let format = ImageFormat::from_path(path)?;
    let temporary = temporary_path(path);
    let written = match format {
        ImageFormat::Exr => write_exr(&temporary, width, height, pixels),
        ImageFormat::Png => write_png(&temporary, width, height, pixels, exposure_stops),
    };
    if let Err(error) = written {
        let _ = std::fs::remove_file(&temporary);
        return Err(error.context(format!("cannot write {}", path.display())));
    }
    std::fs::rename(&temporary, path).with_context(|| format!("cannot move the finished image to {}", path.display()))
}

/// Writes an RGBA8 image (a screenshot) as PNG.
pub fn write_rgba_png(path: &Path, width: u32, height: u32, rgba: Vec<u8>) -> Result<()> {
    let temporary = temporary_path(path);
    let image = image::RgbaImage::from_raw(width, height, rgba).context("screenshot buffer has the wrong size")?;
    image
        .save_with_format(&temporary, image::ImageFormat::Png)
        .with_context(|| format!("cannot write {}", path.display()))?;
    std::fs::rename(&temporary, path).with_context(|| format!("cannot move the finished image to {}", path.display()))
}

fn temporary_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|name| name.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.partial-{}", std::process::id()))
}

fn write_exr(path: &Path, width: u32, height: u32, pixels: &[[f32; 3]]) -> Result<()> {
    let width_usize = width as usize;
    exr::prelude::write_rgb_file(path, width_usize, height as usize, |x, y| {
        let [red, green, blue] = pixels[y * width_usize + x];
        (red, green, blue)
    })
    .map_err(|error| anyhow::anyhow!("{error}"))
}

fn write_png(path: &Path, width: u32, height: u32, pixels: &[[f32; 3]], exposure_stops: f32) -> Result<()> {
    let bytes: Vec<u8> =
        pixels.iter().flat_map(|pixel| srgb8_from_linear(Rgb::from_array(*pixel), exposure_stops)).collect();
    let image = image::RgbImage::from_raw(width, height, bytes).context("image buffer has the wrong size")?;
    image.save_with_format(path, image::ImageFormat::Png).map_err(|error| anyhow::anyhow!("{error}"))
}

/// A linear RGB image read from an EXR, used as the ground truth of the true RMSE.
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    /// Where it came from (a file, or "A at 4096 spp").
    pub name: String,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Linear RGB, row-major from the top-left.
    pub pixels: Vec<[f32; 3]>,
}

/// Reads a linear RGB EXR.
pub fn read_exr(path: &Path) -> Result<Reference> {
    use exr::prelude::*;
    let image = read_first_rgba_layer_from_file(
        path,
        |resolution, _| (resolution.width(), vec![[0.0f32; 3]; resolution.width() * resolution.height()]),
        |(width, pixels), position, (red, green, blue, _alpha): (f32, f32, f32, f32)| {
            pixels[position.y() * *width + position.x()] = [red, green, blue];
        },
    )
    .map_err(|error| anyhow::anyhow!("{}: cannot read EXR: {error}", path.display()))?;
    let size = image.layer_data.size;
    let (_, pixels) = image.layer_data.channel_data.pixels;
    Ok(Reference { name: path.display().to_string(), width: size.width() as u32, height: size.height() as u32, pixels })
}
