//! pathlab's renderer: unbiased Monte Carlo path tracing of OBJ/MTL scenes on the CPU, with every
//! sampling strategy and MIS heuristic of Zhao's CS295 lecture "Monte Carlo Path Tracing II" (UC
//! Irvine, 2017) and Veach's thesis (1997, ch. 9), and the statistics to compare them.
//!
//! The pieces, one concept a file: a [`scene`] read from a [`scene_file`] through [`obj`] and
//! [`mtl`] (bytes decoded by [`text`], repairs reported as [`notes`]), intersected through its
//! [`bvh`] of watertight [`triangle`]s; the [`camera`]; [`material`]s in a local shading
//! [`frame`], about vertex or geometric normals ([`shading`]); area [`light`]s and the
//! [`environment`] (a constant sky or an [`environment_map`], chosen by an
//! [`environment_choice`]), picked from a discrete
//! [`distribution`]; warps in [`sampling`]; the [`heuristic`]s and [`strategy`]s gathered in
//! [`settings`]; the path tracer in [`integrator`] (and its fast twins, the wavefront and the
//! paths in lanes, chosen by [`integrator_choice`]), spawning rays with [`offset`] and drawing numbers from the
//! counter-based [`sampler`] (independent, stratified or Sobol); passes of [`render`] into the
//! [`film`] (Welford statistics); [`metrics`] of error against a reference, display transforms in
//! [`tonemap`] and, with the `image-io` feature, EXR and PNG files in `image_io`; the typed
//! [`error`]s.
//!
//! The one-dimensional MIS laboratory is the crate `pathlab-mis1d`, the tests' statistics
//! `pathlab-testkit`.

pub mod bvh;
mod bvh_traversal;
pub mod camera;
mod diffuse_continuation;
pub mod distribution;
pub mod environment;
pub mod environment_choice;
pub mod environment_map;
pub mod error;
pub mod film;
pub mod frame;
pub mod heuristic;
#[cfg(feature = "image-io")]
pub mod image_io;
pub mod integrator;
pub mod integrator_choice;
mod lane_groups;
mod lane_paths;
pub mod light;
mod light_samples;
pub mod material;
pub mod metrics;
pub mod mtl;
pub mod notes;
pub mod obj;
pub mod offset;
mod ray_packet;
pub mod render;
pub mod sampler;
pub mod sampling;
pub mod scene;
pub mod scene_file;
pub mod settings;
pub mod shading;
mod shadow_query;
pub mod strategy;
pub mod text;
pub mod tonemap;
pub mod triangle;
mod wavefront;
mod wide_node;

pub use error::{Error, Result};

/// Linear RGB radiance or reflectance.
pub type Rgb = glam::Vec3;

/// Rec. 709 luminance of a linear RGB value.
#[inline]
#[must_use]
pub fn luminance(color: Rgb) -> f32 {
    color.dot(Rgb::new(0.2126, 0.7152, 0.0722))
}

/// The largest of the three channels.
#[inline]
#[must_use]
pub fn max_channel(color: Rgb) -> f32 {
    color.max_element()
}
