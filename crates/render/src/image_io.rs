//! Image files: linear float EXR and exposure-scaled sRGB PNG, shared by `pathlab` and the viewer.
//!
//! Every write goes to a temporary file beside the target that is renamed over it only when
//! complete, so a failed or interrupted write never leaves a partial file over a good one.
//! Compiled with the `image-io` feature.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::tonemap::srgb8_from_linear;
use crate::Rgb;

/// The image formats pathlab writes, by file extension.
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
            _ => Err(Error::file(path, "unknown image type; use a .exr or .png file name")),
        }
    }
}

/// Writes `pixels` (row-major, top row first) to `path` in the format its extension names.
pub fn write_image(path: &Path, width: u32, height: u32, pixels: &[[f32; 3]], exposure_stops: f32) -> Result<()> {
    let format = ImageFormat::from_path(path)?;
    write_through_temporary(path, |temporary| match format {
        ImageFormat::Exr => {
            use exr::prelude::{Encoding, Image, LineOrder, SpecificChannels, Vec2, WritableImage};
            let row = width as usize;
            let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
                let [red, green, blue] = pixels[y * row + x];
                (red, green, blue)
            });
            // exr's default encoding, with its tiles stored in increasing order: they are
            // compressed in parallel, and in "unspecified" order each is stored as it finishes,
            // which makes a different file of the same pixels from run to run.
            let encoding = Encoding { line_order: LineOrder::Increasing, ..Encoding::FAST_LOSSLESS };
            Image::from_encoded_channels((row, height as usize), encoding, channels)
                .write()
                .to_file(temporary)
                .map_err(|error| error.to_string())
        }
        ImageFormat::Png => {
            let bytes: Vec<u8> =
                pixels.iter().flat_map(|pixel| srgb8_from_linear(Rgb::from_array(*pixel), exposure_stops)).collect();
            let image = image::RgbImage::from_raw(width, height, bytes).ok_or("image buffer has the wrong size")?;
            image.save_with_format(temporary, image::ImageFormat::Png).map_err(|error| error.to_string())
        }
    })
}

/// Writes an RGBA8 image (a screenshot) as PNG.
pub fn write_rgba_png(path: &Path, width: u32, height: u32, rgba: Vec<u8>) -> Result<()> {
    write_through_temporary(path, |temporary| {
        let image = image::RgbaImage::from_raw(width, height, rgba).ok_or("screenshot buffer has the wrong size")?;
        image.save_with_format(temporary, image::ImageFormat::Png).map_err(|error| error.to_string())
    })
}

/// Writes `text` to `path`.
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    write_through_temporary(path, |temporary| std::fs::write(temporary, text).map_err(|error| error.to_string()))
}

/// Reads a linear RGB EXR: width, height and pixels, row-major from the top.
pub fn read_exr(path: &Path) -> Result<(u32, u32, Vec<[f32; 3]>)> {
    use exr::prelude::read_first_rgba_layer_from_file;
    let image = read_first_rgba_layer_from_file(
        path,
        |resolution, _| (resolution.width(), vec![[0.0f32; 3]; resolution.width() * resolution.height()]),
        |(width, pixels): &mut (usize, Vec<[f32; 3]>), position, (red, green, blue, _alpha): (f32, f32, f32, f32)| {
            pixels[position.y() * *width + position.x()] = [red, green, blue];
        },
    )
    .map_err(|error| Error::file(path, format!("cannot read EXR: {error}")))?;
    let size = image.layer_data.size;
    let (_, pixels) = image.layer_data.channel_data.pixels;
    Ok((size.width() as u32, size.height() as u32, pixels))
}

/// The width and height of an EXR's first layer, from its header alone.
pub fn exr_size(path: &Path) -> Result<(u32, u32)> {
    let metadata = exr::meta::MetaData::read_from_file(path, false)
        .map_err(|error| Error::file(path, format!("cannot read EXR: {error}")))?;
    let header = metadata.headers.first().ok_or_else(|| Error::file(path, "an EXR without layers"))?;
    Ok((header.layer_size.width() as u32, header.layer_size.height() as u32))
}

fn write_through_temporary(path: &Path, write: impl FnOnce(&Path) -> std::result::Result<(), String>) -> Result<()> {
    let name = path.file_name().map(|name| name.to_string_lossy().into_owned()).unwrap_or_default();
    let temporary: PathBuf = path.with_file_name(format!(".{name}.partial-{}", std::process::id()));
    if let Err(message) = write(&temporary) {
        let _ = std::fs::remove_file(&temporary);
        return Err(Error::file(path, format!("cannot write: {message}")));
    }
    std::fs::rename(&temporary, path).map_err(|reason| {
        let _ = std::fs::remove_file(&temporary);
        Error::io(path, "replace", reason)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::SampleStream;

    #[test]
    fn the_same_pixels_make_the_same_exr_file_which_reads_back_exactly() {
        // Pixels that differ everywhere, so that the 48 tiles take different times to compress
        // (stored as they finish, the copies differed in every run on two cores).
        let (width, height) = (512, 384);
        let mut stream = SampleStream::new(3, 0, 0);
        let pixels: Vec<[f32; 3]> =
            (0..width * height).map(|_| [stream.next_1d(), 4.0 * stream.next_1d(), 1e3 * stream.next_1d()]).collect();
        let directory = std::env::temp_dir().join(format!("pathlab-exr-test-{}", std::process::id()));
        std::fs::create_dir_all(&directory).expect("a temporary directory");
        let files: Vec<Vec<u8>> = (0..4)
            .map(|copy| {
                let path = directory.join(format!("copy-{copy}.exr"));
                write_image(&path, width, height, &pixels, 0.0).expect("the EXR is written");
                std::fs::read(&path).expect("the EXR is read")
            })
            .collect();
        let (read_width, read_height, read_pixels) = read_exr(&directory.join("copy-0.exr")).expect("the EXR reads");
        std::fs::remove_dir_all(&directory).expect("the temporary directory is removed");
        for (copy, bytes) in files.iter().enumerate().skip(1) {
            assert!(bytes == &files[0], "copy {copy} of the same pixels is a different file");
        }
        assert_eq!((read_width, read_height), (width, height));
        let bits = |image: &[[f32; 3]]| image.iter().flatten().map(|value| value.to_bits()).collect::<Vec<_>>();
        assert!(bits(&read_pixels) == bits(&pixels), "the pixels read back differ");
    }
}
