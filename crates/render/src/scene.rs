//! A loaded scene: triangles, their surfaces, the lights, the BVH, and what the scene needs.
//!
//! Geometry is moved at load into a normalised "scene space": scaled by a power of two so that its
//! largest extent is about 1024. Radiance is invariant under a uniform scale, so images do not
//! change; what changes is that areas, squared distances and pdfs stay far from f32's underflow
//! and overflow, for scenes of size 1e-6 and 1e6 alike. A power of two
//! is exact in floating point, and the scene is deliberately not re-centred: moving a light
//! 1e-6 in front of a wall at z = 0 to z = -512 would leave four floats between them.

use std::collections::BTreeSet;
use std::path::Path;

use glam::Vec3;

use crate::bvh::{Bvh, BvhHit};
use crate::camera::{Camera, CameraSpec};
use crate::environment::Environment;
use crate::error::{Error, Result};
use crate::light::{Emitter, LightSample, Lights};
use crate::material::{Lambertian, Material, MaterialKind};
use crate::obj::{load_obj, ObjMesh};
use crate::offset::interpolate_with_error;
use crate::ray_packet::RayLanes;
use crate::shadow_query::{segment_query, shadow_query};
use crate::strategy::{DirectStrategy, IndirectStrategy};
use crate::Rgb;

/// The target size of the scene's largest extent in scene space.
const SCENE_SPACE_EXTENT: f64 = 1024.0;

/// A material together with its emission: what a triangle is made of.
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    /// The MTL name, or `(default)`.
    pub name: String,
    /// The BRDF.
    pub material: Material,
    /// Emitted radiance on the counter-clockwise side.
    pub emission: Rgb,
}

/// One triangle in scene space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneTriangle {
    /// Vertices in scene space.
    pub vertices: [Vec3; 3],
    /// Unit counter-clockwise geometric normal.
    pub normal: Vec3,
    /// Index into [`Scene::surfaces`].
    pub surface: u32,
    /// Index of the triangle's unit vertex normals in the scene's shading normals, or
    /// [`FLAT_SHADED`] when the file gives none (or a zero or non-finite one).
    pub shading_normals: u32,
}

/// [`SceneTriangle::shading_normals`] of a triangle shaded with its geometric normal.
pub const FLAT_SHADED: u32 = u32::MAX;

/// Where a ray hit the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceHit {
    /// The hit point, from barycentrics.
    pub point: Vec3,
    /// Bound on the rounding error of `point`, per axis.
    pub point_error: Vec3,
    /// Unit counter-clockwise geometric normal of the triangle.
    pub normal: Vec3,
    /// Unit shading normal: the vertex normals interpolated with the hit's barycentrics and
    /// normalised (pbrt-v4 and Mitsuba 3 do the same); `None` on a flat-shaded triangle.
    pub shading_normal: Option<Vec3>,
    /// Index of the triangle.
    pub triangle: u32,
    /// Distance along the (unit) ray direction.
    pub distance: f32,
}

/// The uniform scale from file coordinates to scene space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneTransform {
    /// A power of two, so that scaling is exact.
    pub scale: f64,
}

impl SceneTransform {
    /// A point of the file in scene space.
    #[must_use]
    pub fn scene_from_file(&self, point: Vec3) -> Vec3 {
        (point.as_dvec3() * self.scale).as_vec3()
    }
}

/// What a scene contains and which estimators make a difference on it, so that what the scene
/// does not need is left out ([`crate::settings::RenderSettings::fit_to`]).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SceneSummary {
    /// Number of triangles.
    pub triangles: usize,
    /// Number of emitting triangles.
    pub emitters: usize,
    /// Kinds of material that occur.
    pub material_kinds: Vec<MaterialKind>,
    /// Direct-light strategies that apply: all three when there are lights and a non-delta
    /// surface, otherwise only `brdf` (light sampling has nothing to do).
    pub direct_strategies: Vec<DirectStrategy>,
    /// Continuation samplers that apply: only the BRDF's own when every surface is a mirror.
    pub indirect_strategies: Vec<IndirectStrategy>,
    /// Whether light sampling (and so the MIS heuristic) can change anything: there are
    /// emitters or an environment, and a surface that is neither a mirror nor black.
    pub light_sampling_applies: bool,
    /// Whether an environment light (a sky that is not black) surrounds the scene.
    pub has_environment: bool,
    /// Whether Phong parameters exist in the scene.
    pub has_phong: bool,
    /// Whether some triangle has vertex normals, so that the choice of normals matters.
    pub has_vertex_normals: bool,
    /// Bounding box of the file's geometry, in file coordinates.
    pub bounds_min: [f32; 3],
    /// See `bounds_min`.
    pub bounds_max: [f32; 3],
}

/// A scene ready to render.
pub struct Scene {
    triangles: Vec<SceneTriangle>,
    shading_normals: Vec<[Vec3; 3]>,
    surfaces: Vec<Surface>,
    /// The acceleration structure over `triangles`.
    bvh: Bvh,
    lights: Lights,
    transform: SceneTransform,
    summary: SceneSummary,
    warnings: Vec<String>,
    /// Radius of the bounding sphere of the triangles, in scene space.
    radius: f32,
}

/// The warning of a scene with no light at all.
const NO_LIGHT_WARNING: &str =
    "the scene has no emitters and no environment: every image of it is black, and light sampling is skipped";

impl Scene {
    /// Loads an OBJ file (and its MTL libraries).
    pub fn load_obj(path: &Path) -> Result<Self> {
        Self::from_mesh(load_obj(path)?)
    }

    /// Builds a scene from a parsed OBJ mesh: resolves materials, normalises the scale, finds the
    /// emitters and builds the BVH.
    pub fn from_mesh(mesh: ObjMesh) -> Result<Self> {
        let mut warnings = Vec::new();
        let mut surfaces: Vec<Surface> = Vec::with_capacity(mesh.materials.len() + 1);
        for entry in &mesh.materials {
            let resolved = entry.resolve();
            warnings.extend(resolved.warning);
            surfaces.push(Surface {
                name: entry.name.clone(),
                material: resolved.material,
                emission: resolved.emission,
            });
        }
        let default_surface = surfaces.len() as u32;
        warnings.extend(mesh.warnings.iter().cloned());
        if mesh.triangles.iter().any(|triangle| triangle.material.is_none()) {
            warnings.push("faces without a material get a grey Lambertian default (albedo 0.5)".into());
        }
        surfaces.push(Surface {
            name: "(default)".into(),
            material: Material::Lambertian(Lambertian { albedo: Rgb::splat(0.5) }),
            emission: Rgb::ZERO,
        });
        if !mesh.ignored.is_empty() {
            let list: Vec<&str> = mesh.ignored.iter().map(String::as_str).collect();
            warnings.push(format!("ignored (not modelled by pathlab): {}", list.join(", ")));
        }

        let (min, max) = mesh
            .positions
            .iter()
            .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(min, max), point| (min.min(*point), max.max(*point)));
        let extent = f64::from((max - min).max_element());
        let scale = if extent > 0.0 { (SCENE_SPACE_EXTENT / extent).log2().round().exp2() } else { 1.0 };
        let transform = SceneTransform { scale };
        let positions: Vec<Vec3> = mesh.positions.iter().map(|point| transform.scene_from_file(*point)).collect();

        // Vertex normals are normalised once here; a zero or non-finite one makes its faces flat.
        let unit_normals: Vec<Option<Vec3>> =
            mesh.normals.iter().map(|normal| normal.try_normalize().filter(|unit| unit.is_finite())).collect();
        let mut triangles = Vec::with_capacity(mesh.triangles.len());
        let mut shading_normals = Vec::with_capacity(if mesh.normals.is_empty() { 0 } else { mesh.triangles.len() });
        let mut emitters = Vec::new();
        let mut dropped: Option<(usize, usize)> = None;
        for triangle in &mesh.triangles {
            let vertices = triangle.vertices.map(|index| positions[index as usize]);
            let cross = (vertices[1] - vertices[0]).cross(vertices[2] - vertices[0]);
            let area = 0.5 * cross.length();
            let normal = cross.normalize_or_zero();
            if !(area > 0.0 && area.is_finite()) || normal == Vec3::ZERO {
                // Degenerate at single precision in scene space: dropped like the parser's.
                let (count, _) = dropped.get_or_insert((0, triangle.line));
                *count += 1;
                continue;
            }
            let surface = triangle.material.unwrap_or(default_surface);
            let emission = surfaces[surface as usize].emission;
            if emission != Rgb::ZERO {
                emitters.push(Emitter { triangle: triangles.len() as u32, vertices, normal, area, radiance: emission });
            }
            let vertex_normals = triangle.normals.and_then(|indices| {
                let [a, b, c] = indices.map(|index| unit_normals.get(index as usize).copied().flatten());
                Some([a?, b?, c?])
            });
            let shading = match vertex_normals {
                Some(normals) => {
                    shading_normals.push(normals);
                    shading_normals.len() as u32 - 1
                }
                None => FLAT_SHADED,
            };
            triangles.push(SceneTriangle { vertices, normal, surface, shading_normals: shading });
        }
        if let Some((count, line)) = dropped {
            warnings.push(format!(
                "{}:{line}: {count} triangle(s) have zero area at single precision in scene space: dropped",
                mesh.path.display()
            ));
        }
        if triangles.is_empty() {
            return Err(Error::file(&mesh.path, "no faces: every triangle has zero area"));
        }
        if emitters.is_empty() {
            warnings.push(NO_LIGHT_WARNING.into());
        }

        let bvh = Bvh::build(&triangles.iter().map(|triangle| triangle.vertices).collect::<Vec<_>>());
        let lights = Lights::new(emitters, triangles.len());
        let mut summary = summarize(&triangles, &surfaces, &lights, min, max);
        summary.has_vertex_normals = !shading_normals.is_empty();
        let (scene_min, scene_max) = triangles
            .iter()
            .flat_map(|triangle| triangle.vertices)
            .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(low, high), point| (low.min(point), high.max(point)));
        let radius = 0.5 * (scene_max - scene_min).length();
        Ok(Self { triangles, shading_normals, surfaces, bvh, lights, transform, summary, warnings, radius })
    }

    /// Puts `environment` around the scene, replacing any there was; `None` or a black one
    /// leaves the scene lit by its emitters alone.
    pub fn set_environment(&mut self, environment: Option<Environment>) {
        let emitters = std::mem::take(&mut self.lights);
        self.lights = emitters.with_environment(environment, self.radius);
        self.summary = SceneSummary {
            has_vertex_normals: self.summary.has_vertex_normals,
            ..summarize(
                &self.triangles,
                &self.surfaces,
                &self.lights,
                Vec3::from(self.summary.bounds_min),
                Vec3::from(self.summary.bounds_max),
            )
        };
        self.warnings.retain(|warning| warning != NO_LIGHT_WARNING);
        if self.lights.is_empty() {
            self.warnings.push(NO_LIGHT_WARNING.into());
        }
    }

    /// The environment light, if there is one that is not black.
    #[must_use]
    pub fn environment(&self) -> Option<&Environment> {
        self.lights.environment()
    }

    /// The closest surface along the unit direction `direction` from `origin`.
    #[must_use]
    pub fn intersect(&self, origin: Vec3, direction: Vec3) -> Option<SurfaceHit> {
        self.bvh.closest_hit(origin, direction, f32::INFINITY).map(|found| self.surface_hit(found))
    }

    /// The closest surface along each ray of the first `count` lanes of `rays` (origin, unit
    /// direction), pushed onto `hits` in lane order: what [`Self::intersect`] returns for each,
    /// found by a packet of rays in a small scene.
    pub(crate) fn intersect_lanes(&self, rays: &RayLanes, count: usize, hits: &mut Vec<Option<SurfaceHit>>) {
        self.bvh.closest_hits_lanes(rays, count, |found| hits.push(found.map(|found| self.surface_hit(found))));
    }

    /// The triangle and barycentrics of the closest hit of each ray of the first `count` lanes of
    /// `rays`, handed to `found` in lane order: [`Self::intersect_lanes`] before the surface point
    /// is computed.
    pub(crate) fn closest_hits_lanes(&self, rays: &RayLanes, count: usize, found: impl FnMut(Option<BvhHit>)) {
        self.bvh.closest_hits_lanes(rays, count, found);
    }

    /// The surface point of a hit the BVH found.
    fn surface_hit(&self, found: BvhHit) -> SurfaceHit {
        let triangle = &self.triangles[found.triangle as usize];
        let (point, point_error) = interpolate_with_error(&triangle.vertices, found.hit.barycentric);
        let shading_normal = self.shading_normals.get(triangle.shading_normals as usize).and_then(|normals| {
            let weights = found.hit.barycentric;
            let interpolated = normals[0] * weights.x + normals[1] * weights.y + normals[2] * weights.z;
            // Opposite vertex normals can cancel: the geometric normal is then the honest answer.
            interpolated.try_normalize()
        });
        SurfaceHit {
            point,
            point_error,
            normal: triangle.normal,
            shading_normal,
            triangle: found.triangle,
            distance: found.hit.t,
        }
    }

    /// True when the segment from surface point `from` to light point `to` is unblocked (the
    /// offset segment of `segment_query`).
    #[must_use]
    pub fn unoccluded(&self, from: &SurfaceHit, to: Vec3, to_error: Vec3, to_normal: Vec3) -> bool {
        segment_query(from, to, to_error, to_normal)
            .is_none_or(|query| !self.bvh.occluded(query.origin, query.direction, query.t_max))
    }

    /// True when nothing blocks light sample `light` from surface point `from`: the segment to
    /// a point on an area light, or the whole ray toward the environment.
    #[must_use]
    pub fn sees(&self, from: &SurfaceHit, light: &LightSample) -> bool {
        shadow_query(from, light).is_none_or(|query| !self.bvh.occluded(query.origin, query.direction, query.t_max))
    }

    /// The bits of the lanes of `used` whose rays in `rays` are occluded, sixteen rays at once:
    /// what [`Self::sees`] finds of the queries of `shadow_query`, by a packet in a small scene.
    pub(crate) fn occluded_lanes(&self, rays: &RayLanes, used: u32) -> u32 {
        self.bvh.occluded_lanes(rays, used)
    }

    /// The surface of triangle `triangle`.
    #[must_use]
    pub fn surface_of(&self, triangle: u32) -> &Surface {
        &self.surfaces[self.triangles[triangle as usize].surface as usize]
    }

    /// All surfaces; the last is the default one.
    #[must_use]
    pub fn surfaces(&self) -> &[Surface] {
        &self.surfaces
    }

    /// All triangles in scene space.
    #[must_use]
    pub fn triangles(&self) -> &[SceneTriangle] {
        &self.triangles
    }

    /// The emitters.
    #[must_use]
    pub fn lights(&self) -> &Lights {
        &self.lights
    }

    /// The transform from file coordinates into scene space.
    #[must_use]
    pub fn transform(&self) -> SceneTransform {
        self.transform
    }

    /// What the scene contains and which strategies apply.
    #[must_use]
    pub fn summary(&self) -> &SceneSummary {
        &self.summary
    }

    /// Things the user should know about the scene (ignored MTL keywords, energy fixes, no
    /// lights).
    #[must_use]
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// True when some triangle has vertex normals (so that `--normals` makes a difference).
    #[must_use]
    pub fn has_shading_normals(&self) -> bool {
        !self.shading_normals.is_empty()
    }

    /// Memory held by the BVH, triangles and vertex normals, in bytes.
    #[must_use]
    pub fn memory_bytes(&self) -> usize {
        self.bvh.memory_bytes()
            + self.triangles.len() * std::mem::size_of::<SceneTriangle>()
            + self.shading_normals.len() * std::mem::size_of::<[Vec3; 3]>()
    }

    /// A camera in scene space from a specification in file coordinates.
    pub fn camera(&self, spec: &CameraSpec, width: u32, height: u32) -> Result<Camera> {
        spec.validate()?;
        if !(1..=16384).contains(&width) || !(1..=16384).contains(&height) {
            return Err(Error::Setting(format!("image size must be 1 to 16384 pixels a side, got {width}x{height}")));
        }
        let eye = self.transform.scene_from_file(Vec3::from(spec.eye));
        let target = self.transform.scene_from_file(Vec3::from(spec.target));
        if eye == target {
            return Err(Error::Setting("camera eye and target coincide at single precision".into()));
        }
        Ok(Camera::new(eye, target, Vec3::from(spec.up), spec.fov_y_degrees, width, height))
    }
}

fn summarize(triangles: &[SceneTriangle], surfaces: &[Surface], lights: &Lights, min: Vec3, max: Vec3) -> SceneSummary {
    let used: BTreeSet<u32> = triangles.iter().map(|triangle| triangle.surface).collect();
    let used_materials: Vec<&Material> = used.iter().map(|&index| &surfaces[index as usize].material).collect();
    let material_kinds: BTreeSet<MaterialKind> = used_materials.iter().map(|material| material.kind()).collect();
    let has_non_delta = used_materials.iter().any(|material| !material.is_delta() && !material.is_black());
    let light_sampling_applies = !lights.is_empty() && has_non_delta;
    SceneSummary {
        triangles: triangles.len(),
        emitters: lights.emitters().len(),
        has_phong: material_kinds.contains(&MaterialKind::Phong),
        material_kinds: material_kinds.into_iter().collect(),
        direct_strategies: if light_sampling_applies {
            DirectStrategy::ALL.to_vec()
        } else {
            vec![DirectStrategy::Brdf]
        },
        indirect_strategies: if has_non_delta { IndirectStrategy::ALL.to_vec() } else { vec![IndirectStrategy::Brdf] },
        light_sampling_applies,
        has_environment: lights.environment().is_some(),
        has_vertex_normals: false,
        bounds_min: min.to_array(),
        bounds_max: max.to_array(),
    }
}
