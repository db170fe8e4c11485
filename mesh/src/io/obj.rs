//! Wavefront OBJ (`.obj`): polygonal surfaces, lines and points.
//!
//! - `v x y z [w]` gives a point (`w`, a weight for rational curves, is ignored);
//!   `v x y z r g b` on every vertex gives the point field `colors`.
//! - `f` faces keep their polygons: 3 corners become triangles, 4 quads, more polygons.
//!   Corners are `v`, `v/vt`, `v/vt/vn` or `v//vn`, 1-based, or negative (relative to the
//!   last vertex defined). A face of 1 or 2 corners becomes a vertex or line cell.
//! - `l` becomes a line (2 vertices) or poly-line cell; `p` a vertex (or poly-vertex) cell.
//! - Normals: when every face corner names a normal and each vertex is always given the
//!   same one, they become the vector point field `normals` (NaN for vertices no face uses).
//!   Otherwise (normals per face corner) they are dropped with a note in the log.
//! - Objects and groups (`o`, `g`), smoothing groups and materials are ignored: everything is
//!   one mesh over the file's vertex numbering, so faces of different groups stay connected.
//!   Free-form geometry (`curv`, `surf`, …) is ignored with a warning.
//!
//! The reader is tetvis's own rather than `tobj`'s: `tobj` 4.0 renumbers the vertices of
//! every group separately (which disconnects the groups of `cow.obj` from each other), reads
//! `l a b c` as a triangle, reports errors without a line, and overflows (a panic in debug
//! builds) on relative texture or normal indices that point before the first one.
use std::path::Path;

use crate::cells::{CellType, MixedMesh};
use crate::error::{ImportError, Location};
use crate::field::Field;
use crate::io::off::polygon_type;
use crate::io::Dataset;

fn bad(path: &Path, line: u64, reason: impl Into<String>) -> ImportError {
    ImportError::malformed(path, Location::Line(line), reason)
}

/// Resolves a 1-based or negative (relative) OBJ index against `defined` items so far.
fn resolve(
    path: &Path,
    line: u64,
    tok: &str,
    defined: usize,
    what: &str,
) -> Result<u32, ImportError> {
    let i: i64 = tok
        .parse()
        .map_err(|_| bad(path, line, format!("bad {what} index `{tok}`")))?;
    let d = defined as i64;
    let zero_based = if i > 0 { i - 1 } else { d + i };
    if i == 0 || zero_based < 0 || zero_based >= d {
        return Err(bad(
            path,
            line,
            format!("{what} index {i} out of range ({defined} {what}s defined so far)"),
        ));
    }
    u32::try_from(zero_based).map_err(|_| bad(path, line, format!("{what} index {i} too large")))
}

const NONE: u32 = u32::MAX;

/// Reads an OBJ file's bytes.
///
/// # Errors
/// [`ImportError::Malformed`] naming the line for a bad number, a bad or out-of-range index,
/// or a face without corners.
pub fn read(path: &Path, bytes: &[u8]) -> Result<Dataset, ImportError> {
    let mut mesh = MixedMesh::new();
    let mut colors: Vec<f32> = Vec::new();
    let mut colors_ok = true;
    let mut normals: Vec<[f32; 3]> = Vec::new();
    let mut nvt = 0usize;
    // The normal of each vertex as the faces give it.
    let mut vn_of_v: Vec<u32> = Vec::new();
    let mut normals_per_vertex = true;
    let mut corner_without_normal = false;
    let mut freeform_warned = false;
    let mut corners: Vec<u32> = Vec::new();
    let mut pos = 0usize;
    let mut line_no = 0u64;
    let mut joined = String::new();
    while pos < bytes.len() {
        // One logical line: physical lines joined where they end in a backslash.
        joined.clear();
        let first_line = line_no + 1;
        loop {
            let end = bytes[pos..]
                .iter()
                .position(|&c| c == b'\n')
                .map_or(bytes.len(), |i| pos + i);
            let raw = &bytes[pos..end];
            pos = (end + 1).min(bytes.len());
            line_no += 1;
            let text = std::str::from_utf8(raw)
                .map_err(|_| bad(path, line_no, "not UTF-8 text"))?
                .trim_end_matches('\r');
            match text.strip_suffix('\\') {
                Some(t) if pos < bytes.len() => {
                    joined.push_str(t);
                    joined.push(' ');
                }
                _ => {
                    joined.push_str(text);
                    break;
                }
            }
        }
        let no = first_line;
        let content = joined.split('#').next().unwrap_or("");
        let mut words = content.split_whitespace();
        let Some(key) = words.next() else {
            continue;
        };
        match key {
            "v" => {
                let mut v = [0.0f64; 7];
                let mut n = 0;
                for t in words {
                    let x: f64 = t
                        .parse()
                        .map_err(|_| bad(path, no, format!("bad number `{t}`")))?;
                    if n < 7 {
                        v[n] = x;
                    }
                    n += 1;
                }
                if n < 3 {
                    return Err(bad(
                        path,
                        no,
                        format!("a vertex needs x y z, found {n} numbers"),
                    ));
                }
                mesh.points.push([v[0], v[1], v[2]]);
                if n == 6 && colors_ok {
                    colors.extend(v[3..6].iter().map(|&c| c as f32));
                } else {
                    colors_ok = false;
                }
            }
            "vn" => {
                let mut v = [0.0f32; 3];
                let mut n = 0;
                for t in words {
                    let x: f32 = t
                        .parse()
                        .map_err(|_| bad(path, no, format!("bad number `{t}`")))?;
                    if n < 3 {
                        v[n] = x;
                    }
                    n += 1;
                }
                if n != 3 {
                    return Err(bad(
                        path,
                        no,
                        format!("a normal needs 3 numbers, found {n}"),
                    ));
                }
                normals.push(v);
            }
            "vt" => nvt += 1,
            "f" | "l" | "p" => {
                corners.clear();
                for t in words {
                    let mut parts = t.split('/');
                    let v = resolve(
                        path,
                        no,
                        parts.next().unwrap_or(""),
                        mesh.points.len(),
                        "vertex",
                    )?;
                    let vt = parts.next().filter(|s| !s.is_empty());
                    if let Some(vt) = vt {
                        resolve(path, no, vt, nvt, "texture coordinate")?;
                    }
                    let vn = match parts.next().filter(|s| !s.is_empty()) {
                        Some(vn) if key == "f" => {
                            Some(resolve(path, no, vn, normals.len(), "normal")?)
                        }
                        Some(_) => {
                            return Err(bad(
                                path,
                                no,
                                format!("`{key}` corners take no normal: `{t}`"),
                            ))
                        }
                        None => None,
                    };
                    if parts.next().is_some() {
                        return Err(bad(path, no, format!("bad corner `{t}`")));
                    }
                    if key == "f" {
                        match vn {
                            Some(vn) => {
                                if vn_of_v.len() < mesh.points.len() {
                                    vn_of_v.resize(mesh.points.len(), NONE);
                                }
                                let slot = &mut vn_of_v[v as usize];
                                if *slot == NONE {
                                    *slot = vn;
                                } else if *slot != vn {
                                    normals_per_vertex = false;
                                }
                            }
                            None => corner_without_normal = true,
                        }
                    }
                    corners.push(v);
                }
                let push = |mesh: &mut MixedMesh, t: CellType, c: &[u32]| {
                    mesh.push_cell(t, c).map_err(|source| ImportError::Mesh {
                        path: path.to_path_buf(),
                        source,
                    })
                };
                match (key, corners.len()) {
                    (_, 0) => return Err(bad(path, no, format!("`{key}` without vertices"))),
                    ("f", k) => {
                        if let Some(t) = polygon_type(k) {
                            push(&mut mesh, t, &corners)?;
                        }
                    }
                    ("l", 1) => return Err(bad(path, no, "a line needs at least 2 vertices")),
                    ("l", 2) => push(&mut mesh, CellType::Line, &corners)?,
                    ("l", _) => push(&mut mesh, CellType::PolyLine, &corners)?,
                    (_, 1) => push(&mut mesh, CellType::Vertex, &corners)?,
                    _ => push(&mut mesh, CellType::PolyVertex, &corners)?,
                }
            }
            "curv" | "curv2" | "surf" | "cstype" if !freeform_warned => {
                log::warn!(
                    "{}, line {no}: free-form geometry (`{key}`) ignored",
                    path.display()
                );
                freeform_warned = true;
            }
            _ => {}
        }
    }
    let mesh_err = |source| ImportError::Mesh {
        path: path.to_path_buf(),
        source,
    };
    if colors_ok && !mesh.points.is_empty() {
        mesh.point_data
            .insert(Field::new("colors", 3, colors).map_err(mesh_err)?);
    }
    let any_normal = vn_of_v.iter().any(|&n| n != NONE);
    if any_normal && normals_per_vertex && !corner_without_normal {
        let mut values = Vec::with_capacity(3 * mesh.points.len());
        for i in 0..mesh.points.len() {
            match vn_of_v.get(i).copied().filter(|&n| n != NONE) {
                Some(n) => values.extend(normals.get(n as usize).copied().unwrap_or([f32::NAN; 3])),
                None => values.extend([f32::NAN; 3]),
            }
        }
        mesh.point_data
            .insert(Field::new("normals", 3, values).map_err(mesh_err)?);
    } else if any_normal {
        log::info!(
            "{}: normals are given per face corner, not per vertex; not kept",
            path.display()
        );
    }
    mesh.check().map_err(mesh_err)?;
    Ok(Dataset::Unstructured(mesh))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mesh(s: &str) -> Result<MixedMesh, String> {
        match read(Path::new("m.obj"), s.as_bytes()) {
            Ok(Dataset::Unstructured(m)) => Ok(m),
            Ok(_) => Err("grid".into()),
            Err(e) => Err(e.to_string()),
        }
    }

    const SQUARE: &str = "# square\no a\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\n\
        vn 0 0 1\nvt 0 0\ng one\nf 1//1 2//1 3//1 4//1\ng two\nf -4/1/1 -1/1/1 5/1/1\n\
        l 1 2 \\\n 5\np 3\n";

    #[test]
    fn polygons_groups_relative_and_normals() -> Result<(), String> {
        let m = mesh(SQUARE)?;
        assert_eq!(m.points.len(), 5);
        assert_eq!(
            m.types,
            vec![
                CellType::Quad,
                CellType::Triangle,
                CellType::PolyLine,
                CellType::Vertex
            ]
        );
        assert_eq!(m.cell(1), &[1, 4, 4]);
        assert_eq!(m.cell(2), &[0, 1, 4]);
        let n = m.point_data.get("normals").ok_or("no normals")?;
        assert_eq!(n.tuple(0), &[0.0, 0.0, 1.0]);
        Ok(())
    }

    #[test]
    fn normals_per_corner_are_dropped_and_colours_kept() -> Result<(), String> {
        let m = mesh(
            "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nvn 0 0 1\nvn 0 0 -1\n\
                      f 1//1 2//1 3//1\nf 1//2 3//2 2//2\n",
        )?;
        assert!(m.point_data.get("normals").is_none());
        assert_eq!(
            m.point_data.get("colors").map(|f| f.tuple(2).to_vec()),
            Some(vec![0.0, 0.0, 1.0])
        );
        Ok(())
    }

    #[test]
    fn malformed() {
        let e = |s: &str| mesh(s).err().unwrap_or_default();
        assert!(e("v 0 0 x\n").contains("m.obj, line 1"));
        assert!(e("v 0 0\n").contains("line 1"));
        assert!(e("v 0 0 0\n\nf 1 2 3\n").contains("line 3"));
        assert!(e("v 0 0 0\nf 0 1 1\n").contains("line 2"));
        assert!(e("v 0 0 0\nf -2 1 1\n").contains("line 2"));
        assert!(e("v 0 0 0\nvt 0 0\nf 1/-5 1/1 1/1\n").contains("line 3"));
        assert!(e("v 0 0 0\nvn 0 0 1\nf 1//-9 1//1 1//1\n").contains("line 3"));
        assert!(e("v 0 0 0\nf 1/1/1/1\n").contains("line 2"));
        assert!(e("v 0 0 0\nf 99999999999999999999999\n").contains("line 2"));
        assert!(e("v 0 0 0\nf\n").contains("line 2"));
        assert!(e("v 0 0 0\nl 1\n").contains("line 2"));
        assert!(e("vn 0 1\n").contains("line 1"));
        let r = read(Path::new("m.obj"), b"v 1 2 3\n\xff\xfe\n");
        assert!(r
            .err()
            .is_some_and(|e| e.to_string().contains("m.obj, line 2")));
    }
}
