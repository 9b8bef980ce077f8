//! Wavefront OBJ parsing: positions and faces, with file and line in every error.
//!
//! A small parser of our own rather than `tobj`, because ground rule 3 asks for the file and line
//! of every malformed input, and `tobj` reports errors without either. Polygons are split into
//! fans (OBJ faces are planar and convex); texture coordinates and vertex normals are accepted but
//! unused, and the loader says so.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use glam::Vec3;

use crate::error::{Error, Result};
use crate::mtl::{load_mtl, MtlEntry};

/// One triangle of the file, with the line of its `f` statement.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ObjTriangle {
    /// Zero-based indices into [`ObjMesh::positions`].
    pub vertices: [u32; 3],
    /// Index into [`ObjMesh::materials`], or `None` before any `usemtl`.
    pub material: Option<u32>,
    /// 1-based line number of the face.
    pub line: usize,
}

/// Everything pathlab takes from an OBJ file and its MTL libraries.
#[derive(Clone, Debug, Default)]
pub struct ObjMesh {
    /// The OBJ file itself.
    pub path: PathBuf,
    /// Vertex positions in file order.
    pub positions: Vec<Vec3>,
    /// Triangles after fan triangulation.
    pub triangles: Vec<ObjTriangle>,
    /// Materials of every `mtllib`, in the order they were read.
    pub materials: Vec<MtlEntry>,
    /// Statements and MTL keywords present but not modelled, each named once.
    pub ignored: BTreeSet<String>,
}

/// Reads and parses the OBJ file at `path` and the MTL files it names.
pub fn load_obj(path: &Path) -> Result<ObjMesh> {
    let text = std::fs::read_to_string(path).map_err(|reason| Error::io(path, "read", reason))?;
    parse_obj(&text, path)
}

/// Parses OBJ text; `path` names it in messages and locates its `mtllib` files.
pub fn parse_obj(text: &str, path: &Path) -> Result<ObjMesh> {
    let mut mesh = ObjMesh { path: path.to_path_buf(), ..ObjMesh::default() };
    let directory = path.parent().unwrap_or(Path::new(""));
    let mut current_material: Option<u32> = None;
    let mut pending_material: Option<(String, usize)> = None;
    // Reused from line to line: no allocation per line once they have grown.
    let mut arguments: Vec<&str> = Vec::with_capacity(8);
    let mut indices: Vec<u32> = Vec::with_capacity(8);
    // About one vertex per two faces in a closed mesh; a guess that saves most regrowth.
    mesh.positions.reserve(text.len() / 64);
    mesh.triangles.reserve(text.len() / 32);
    for (index, raw_line) in text.lines().enumerate() {
        let line_number = index + 1;
        let content = strip_comment(raw_line);
        let mut words = content.split_whitespace();
        let Some(keyword) = words.next() else { continue };
        arguments.clear();
        arguments.extend(words);
        match keyword {
            "v" => mesh.positions.push(parse_position(&arguments, path, line_number)?),
            "f" => {
                if let Some((name, use_line)) = pending_material.take() {
                    current_material = Some(find_material(&mesh.materials, &name, path, use_line)?);
                }
                parse_face(&arguments, &mut indices, &mut mesh, current_material, path, line_number)?;
            }
            "usemtl" => {
                let name = arguments.join(" ");
                if name.is_empty() {
                    return Err(Error::parse(path, line_number, "usemtl without a name"));
                }
                // Resolved at the next face, so that an `mtllib` later in the file still counts.
                pending_material = Some((name, line_number));
            }
            "mtllib" => {
                if arguments.is_empty() {
                    return Err(Error::parse(path, line_number, "mtllib without a file name"));
                }
                for name in &arguments {
                    let library_path = directory.join(name);
                    let library = load_mtl(&library_path).map_err(|error| match error {
                        Error::Io { reason, .. } => Error::parse(
                            path,
                            line_number,
                            format!("cannot read material library {}: {reason}", library_path.display()),
                        ),
                        other => other,
                    })?;
                    mesh.materials.extend(library.entries);
                    mesh.ignored.extend(library.ignored.into_iter().map(|keyword| format!("MTL `{keyword}`")));
                }
            }
            "vt" => {
                mesh.ignored.insert("OBJ `vt` (texture coordinates)".into());
            }
            "vn" => {
                mesh.ignored.insert("OBJ `vn` (vertex normals: shading uses geometric normals)".into());
            }
            "o" | "g" | "s" => {}
            other => {
                mesh.ignored.insert(format!("OBJ `{other}`"));
            }
        }
    }
    if mesh.triangles.is_empty() {
        return Err(Error::file(path, "no faces: the scene has nothing to render"));
    }
    Ok(mesh)
}

fn find_material(materials: &[MtlEntry], name: &str, path: &Path, line: usize) -> Result<u32> {
    // The last definition wins, as in most OBJ readers.
    materials.iter().rposition(|entry| entry.name == name).map(|index| index as u32).ok_or_else(|| {
        Error::parse(path, line, format!("usemtl `{name}`: no such material in the loaded mtllib files"))
    })
}

fn parse_position(arguments: &[&str], path: &Path, line: usize) -> Result<Vec3> {
    // A fourth value (w) or a vertex colour may follow; only x, y, z are used.
    if arguments.len() < 3 {
        return Err(Error::parse(path, line, format!("`v` needs 3 coordinates, got {}", arguments.len())));
    }
    let mut coordinates = [0.0f32; 3];
    for (coordinate, word) in coordinates.iter_mut().zip(arguments) {
        let value: f32 = word
            .parse()
            .map_err(|_| Error::parse(path, line, format!("vertex coordinate `{word}` is not a number")))?;
        if !value.is_finite() {
            return Err(Error::parse(path, line, format!("vertex coordinate `{word}` is not finite")));
        }
        *coordinate = value;
    }
    Ok(Vec3::from_array(coordinates))
}

/// The line without its `#` comment.
#[inline]
fn strip_comment(line: &str) -> &str {
    match line.as_bytes().iter().position(|&byte| byte == b'#') {
        Some(end) => &line[..end],
        None => line,
    }
}

fn parse_face(
    arguments: &[&str],
    indices: &mut Vec<u32>,
    mesh: &mut ObjMesh,
    material: Option<u32>,
    path: &Path,
    line: usize,
) -> Result<()> {
    if arguments.len() < 3 {
        return Err(Error::parse(path, line, format!("a face needs at least 3 vertices, got {}", arguments.len())));
    }
    let vertex_count = mesh.positions.len() as i64;
    indices.clear();
    for word in arguments {
        // `v`, `v/vt`, `v//vn` or `v/vt/vn`: only the position index counts.
        let position = match word.as_bytes().iter().position(|&byte| byte == b'/') {
            Some(end) => &word[..end],
            None => word,
        };
        let index: i64 =
            position.parse().map_err(|_| Error::parse(path, line, format!("face vertex `{word}` is not an index")))?;
        // OBJ indices are 1-based; negative ones count back from the latest vertex.
        let resolved = if index > 0 { index - 1 } else { vertex_count + index };
        if index == 0 || !(0..vertex_count).contains(&resolved) {
            return Err(Error::parse(
                path,
                line,
                format!("face vertex {index} is out of range: {vertex_count} vertices are defined so far"),
            ));
        }
        indices.push(resolved as u32);
    }
    for corner in 1..indices.len() - 1 {
        let vertices = [indices[0], indices[corner], indices[corner + 1]];
        let [a, b, c] = vertices.map(|index| mesh.positions[index as usize]);
        if is_degenerate(a, b, c) {
            return Err(Error::parse(
                path,
                line,
                format!(
                    "degenerate triangle (zero area): vertices {:?}, {:?}, {:?}",
                    a.to_array(),
                    b.to_array(),
                    c.to_array()
                ),
            ));
        }
        mesh.triangles.push(ObjTriangle { vertices, material, line });
    }
    Ok(())
}

/// True when the triangle has no area at floating-point precision: its edges are parallel to
/// within about one f32 ulp of their length (a relative test, so tiny triangles are kept).
fn is_degenerate(a: Vec3, b: Vec3, c: Vec3) -> bool {
    let first = (b - a).as_dvec3();
    let second = (c - a).as_dvec3();
    let cross = first.cross(second).length();
    !(cross > 1e-7 * first.length() * second.length())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<ObjMesh> {
        parse_obj(text, Path::new("test.obj"))
    }

    #[test]
    fn quads_fan_into_triangles_and_negative_indices_resolve() {
        let mesh = parse("v 0 0 0\r\nv 1 0 0\r\nv 1 1 0\r\nv 0 1 0\r\nf -4 -3 -2 -1\r\n").expect("parses");
        assert_eq!(mesh.triangles.len(), 2);
        assert_eq!(mesh.triangles[1].vertices, [0, 2, 3]);
        assert_eq!(mesh.triangles[1].line, 5);
        let mesh = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n").expect("parses");
        assert!(mesh.ignored.iter().any(|item| item.contains("vn")));
    }

    #[test]
    fn every_malformed_input_is_named_with_its_line() {
        let cases = [
            ("v 0 0 nan\n", "test.obj:1: vertex coordinate `nan` is not finite"),
            ("v 0 0\n", "test.obj:1: `v` needs 3 coordinates, got 2"),
            ("v 0 0 x\n", "test.obj:1: vertex coordinate `x` is not a number"),
            ("v 0 0 0\nv 1 0 0\nf 1 2 3\n", "test.obj:3: face vertex 3 is out of range: 2 vertices are defined so far"),
            ("v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", "test.obj:4: degenerate triangle"),
            ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", "test.obj:4: a face needs at least 3 vertices"),
            ("v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl nothing\nf 1 2 3\n", "test.obj:4: usemtl `nothing`"),
            ("v 0 0 0\n", "test.obj: no faces"),
        ];
        for (text, expected) in cases {
            let message = parse(text).expect_err(text).to_string();
            assert!(message.starts_with(expected), "{message:?} should start with {expected:?}");
        }
        let missing = parse("mtllib nowhere.mtl\n").expect_err("missing library").to_string();
        assert!(missing.starts_with("test.obj:1: cannot read material library nowhere.mtl"), "{missing}");
    }

    #[test]
    fn tiny_triangles_are_not_degenerate() {
        let scale = 1e-6;
        assert!(!is_degenerate(Vec3::ZERO, Vec3::X * scale, Vec3::Y * scale));
        assert!(is_degenerate(Vec3::ZERO, Vec3::X, Vec3::X * 2.0));
    }
}
