//! MEDIT `.mesh` (ASCII), as written by Medit, MMG, CGAL, sfepy and meshio.
//!
//! Keywords may be indented and may have their count on the next line; `#` starts a comment;
//! `End` is optional (the end of the file ends the mesh). Read: `MeshVersionFormatted 1|2`,
//! `Dimension 2|3` (2D vertices get z = 0), `Vertices` (`x y [z] ref`), and `Edges`,
//! `Triangles`, `Quadrilaterals`, `Tetrahedra`, `Hexahedra`, `Prisms`, `Pyramids` (1-based
//! vertex indices, then a reference). The references become the point field `medit:ref` and
//! the cell field `medit:ref`. Cells keep the file's block order.
//!
//! Skipped: the blocks whose entry size is known (`Corners`, `Ridges`, `Required…`, `Normals`,
//! `Tangents`, `…AtVertices`, the P2/Q2 element blocks, …) and, with a warning, any other
//! `Keyword count` block followed by `count` lines. The binary `.meshb` is not read.
use std::path::Path;

use crate::cells::{CellType, MixedMesh};
use crate::error::{ImportError, Location};
use crate::field::Field;
use crate::io::text::{parse_f64, show, Cursor};
use crate::io::Dataset;

/// Element blocks: keyword, vertices per element, VTK type.
const ELEMENTS: &[(&str, usize, CellType)] = &[
    ("Edges", 2, CellType::Line),
    ("Triangles", 3, CellType::Triangle),
    ("Quadrilaterals", 4, CellType::Quad),
    ("Tetrahedra", 4, CellType::Tetra),
    ("Hexahedra", 8, CellType::Hexahedron),
    ("Prisms", 6, CellType::Wedge),
    ("Pyramids", 5, CellType::Pyramid),
];

/// Blocks skipped by their entry size in numbers: `(keyword, numbers per entry)`, where 0
/// means "the dimension".
const SKIPPED: &[(&str, usize)] = &[
    ("Corners", 1),
    ("Ridges", 1),
    ("RequiredVertices", 1),
    ("RequiredEdges", 1),
    ("RequiredTriangles", 1),
    ("RequiredQuadrilaterals", 1),
    ("RequiredTetrahedra", 1),
    ("RequiredHexahedra", 1),
    ("Normals", 0),
    ("Tangents", 0),
    ("NormalAtVertices", 2),
    ("TangentAtVertices", 2),
    ("NormalAtTriangleVertices", 3),
    ("NormalAtQuadrilateralVertices", 3),
    ("TangentAtEdgeVertices", 3),
    ("EdgesP2", 4),
    ("TrianglesP2", 7),
    ("QuadrilateralsQ2", 10),
    ("TetrahedraP2", 11),
    ("HexahedraQ2", 28),
    ("SubDomainFromMesh", 4),
    ("SubDomainFromGeom", 4),
    ("VertexOnGeometricVertex", 2),
    ("VertexOnGeometricEdge", 3),
    ("EdgeOnGeometricEdge", 2),
    ("Crack", 2),
    ("Equivalences", 2),
];

/// Reads a MEDIT `.mesh` file's bytes.
///
/// # Errors
/// [`ImportError::Malformed`] with the line of the problem, [`ImportError::Unsupported`] for
/// binary `.meshb` data and unknown keywords, [`ImportError::Mesh`] when the result is not a
/// valid mesh.
pub fn read(path: &Path, bytes: &[u8]) -> Result<Dataset, ImportError> {
    let is_meshb = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("meshb"));
    if is_meshb || matches!(bytes.get(..4), Some([1, 0, 0, 0] | [0, 0, 0, 1])) {
        return Err(ImportError::unsupported(
            path,
            Location::Byte(0),
            "binary MEDIT (.meshb) files; convert to ASCII .mesh first",
        ));
    }
    let mut c = Cursor::new(path, bytes);
    c.hash_comments = true;
    let mut mesh = MixedMesh::new();
    let mut point_ref: Vec<f32> = Vec::new();
    let mut cell_ref: Vec<f32> = Vec::new();
    let mut dim = 3usize;
    let mut seen_vertices = false;
    let mut idx = [0u32; 8];
    while let Some((at, kw)) = c.token() {
        let is = |k: &str| kw.eq_ignore_ascii_case(k.as_bytes());
        if is("End") {
            break;
        }
        if is("MeshVersionFormatted") {
            let vat = here(&mut c);
            let v = c.u64("the mesh version")?;
            if !(1..=4).contains(&v) {
                return Err(c.err(vat, format!("MeshVersionFormatted {v} (expected 1 to 4)")));
            }
            continue;
        }
        if is("Dimension") {
            let dat = here(&mut c);
            let d = c.u64("the dimension")?;
            dim = match d {
                2 | 3 => d as usize,
                _ => return Err(c.err(dat, format!("Dimension {d} (expected 2 or 3)"))),
            };
            continue;
        }
        if is("Vertices") {
            let nat = here(&mut c);
            let n = c.u64("the number of vertices")?;
            let n = c.check(nat, "vertices", n, 2 * dim as u64 + 1)?;
            mesh.points.reserve_exact(n);
            point_ref.reserve_exact(n);
            for _ in 0..n {
                let mut p = [0.0f64; 3];
                for x in p.iter_mut().take(dim) {
                    *x = c.f64("a vertex coordinate")?;
                }
                mesh.points.push(p);
                point_ref.push(reference(&mut c)?);
            }
            if u32::try_from(mesh.points.len()).is_err() {
                return Err(c.unsupported(nat, "more than 2^32 - 1 vertices"));
            }
            seen_vertices = true;
            continue;
        }
        if let Some(&(name, k, kind)) = ELEMENTS.iter().find(|e| is(e.0)) {
            let nat = here(&mut c);
            let n = c.u64("the number of elements")?;
            let n = c.check(nat, name, n, 2 * k as u64 + 1)?;
            mesh.types.reserve(n);
            mesh.offsets.reserve(n);
            mesh.connectivity.reserve(n.saturating_mul(k));
            cell_ref.reserve(n);
            for j in 0..n {
                for slot in idx.iter_mut().take(k) {
                    let vat = here(&mut c);
                    let v = c.u64("a vertex index")?;
                    let bad = v == 0 || (seen_vertices && v > mesh.points.len() as u64);
                    if bad || v > u64::from(u32::MAX) {
                        return Err(c.err(
                            vat,
                            format!(
                                "{name} {}: vertex index {v} is not in 1..={}",
                                j + 1,
                                mesh.points.len()
                            ),
                        ));
                    }
                    *slot = (v - 1) as u32;
                }
                mesh.push_cell(kind, idx.get(..k).unwrap_or(&[]))
                    .map_err(|source| ImportError::Mesh {
                        path: path.to_path_buf(),
                        source,
                    })?;
                cell_ref.push(reference(&mut c)?);
            }
            continue;
        }
        if let Some(&(_, per)) = SKIPPED.iter().find(|e| is(e.0)) {
            let per = if per == 0 { dim } else { per };
            let nat = here(&mut c);
            let n = c.u64("the number of entries")?;
            let n = c.check(nat, "entries", n, 2 * per as u64 - 1)?;
            for _ in 0..n.saturating_mul(per) {
                c.next("a number")?;
            }
            continue;
        }
        // Unknown keyword: accept `Keyword count` and skip `count` lines.
        let kw_text = show(kw);
        if !kw.first().is_some_and(u8::is_ascii_alphabetic) {
            return Err(c.err(
                at,
                format!("expected a keyword such as Vertices or Tetrahedra, found '{kw_text}'"),
            ));
        }
        let nat = here(&mut c);
        let n = match c.token() {
            Some((_, t)) => crate::io::text::parse_u64(t),
            None => None,
        };
        let Some(n) = n else {
            return Err(c.unsupported(
                at,
                format!("MEDIT keyword '{kw_text}' (not followed by a count)"),
            ));
        };
        let n = c.check(nat, &kw_text, n, 2)?;
        log::warn!(
            "{}: skipping {n} lines of the unknown MEDIT block '{kw_text}'",
            path.display()
        );
        for _ in 0..n {
            if c.at_eof() {
                return Err(c.err(
                    c.pos,
                    format!("unexpected end of file in block '{kw_text}'"),
                ));
            }
            c.skip_line();
        }
    }
    let wrap = |source| ImportError::Mesh {
        path: path.to_path_buf(),
        source,
    };
    if !mesh.points.is_empty() {
        mesh.point_data
            .insert(Field::scalar("medit:ref", point_ref).map_err(wrap)?);
    }
    if mesh.num_cells() > 0 {
        mesh.cell_data
            .insert(Field::scalar("medit:ref", cell_ref).map_err(wrap)?);
    }
    mesh.check().map_err(wrap)?;
    Ok(Dataset::Unstructured(mesh))
}

/// The offset of the next token, for messages.
fn here(c: &mut Cursor<'_>) -> usize {
    c.skip_ws();
    c.pos
}

/// A reference number: an integer, though some writers give it as a real.
fn reference(c: &mut Cursor<'_>) -> Result<f32, ImportError> {
    let (at, t) = c.next("a reference number")?;
    match crate::io::text::parse_i64(t) {
        Some(v) => Ok(v as f32),
        None => parse_f64(t).map(|v| v as f32).ok_or_else(|| {
            c.err(
                at,
                format!("expected a reference number, found '{}'", show(t)),
            )
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rd(s: &str) -> Result<MixedMesh, ImportError> {
        match read(Path::new("m.mesh"), s.as_bytes())? {
            Dataset::Unstructured(m) => Ok(m),
            Dataset::Grid(_) => Ok(MixedMesh::new()),
        }
    }

    const TET: &str = "MeshVersionFormatted 2\n# a comment\n Dimension\n 3\n Vertices\n 4\n0 0 0 1\n1 0 0 2\n0 1 0 3\n0 0 1 4\nCorners 2 1 2\nTetrahedra\n1\n1 2 3 4 7 # trailing comment\nTriangles 1\n1 2 3 9\n";

    #[test]
    fn small_mesh() -> Result<(), ImportError> {
        let m = rd(TET)?;
        assert_eq!(m.points.len(), 4);
        assert_eq!(m.types, vec![CellType::Tetra, CellType::Triangle]);
        assert_eq!(m.cell(0), &[0, 1, 2, 3]);
        assert_eq!(
            m.point_data.get("medit:ref").map(|f| f.values().to_vec()),
            Some(vec![1.0, 2.0, 3.0, 4.0])
        );
        assert_eq!(
            m.cell_data.get("medit:ref").map(|f| f.values().to_vec()),
            Some(vec![7.0, 9.0])
        );
        let m = rd(&format!("{TET}End\ngarbage that is ignored"))?;
        assert_eq!(m.num_cells(), 2);
        let m = rd(&TET.replace("Corners 2 1 2", "MyBlock 2\n1 2 3\n4 5 6"))?;
        assert_eq!(m.num_cells(), 2);
        Ok(())
    }

    #[test]
    fn errors() {
        let e = |s: &str| rd(s).err().map(|e| e.to_string()).unwrap_or_default();
        let m = e(&TET.replace("1 2 3 4 7", "1 2 3 5 7"));
        assert!(
            m.contains("m.mesh, line 14") && m.contains("index 5"),
            "{m}"
        );
        let m = e(&TET.replace("1 2 3 4 7", "0 2 3 4 7"));
        assert!(m.contains("line 14") && m.contains("index 0"), "{m}");
        let m = e(&TET.replace("1 0 0 2", "1 0 zz 2"));
        assert!(m.contains("line 8") && m.contains("'zz'"), "{m}");
        let m = e(&TET.replace("Tetrahedra\n1\n", "Tetrahedra\n1000000000000\n"));
        assert!(m.contains("line 13") && m.contains("1000000000000"), "{m}");
        let m = e(&TET.replace("1 2 3 4 7 # trailing comment", "1 2 3 4"));
        assert!(m.contains("line 15") && m.contains("'Triangles'"), "{m}");
        let m = e(&TET.replace("Triangles 1\n1 2 3 9\n", "Triangles 1\n1 2\n"));
        assert!(m.contains("line 15") && m.contains("claims 1"), "{m}");
        let m = e("MeshVersionFormatted 2\nDimension 3\nVertices 1\n0 0 0 0\n12 3\n");
        assert!(m.contains("line 5") && m.contains("keyword"), "{m}");
        let m = e("MeshVersionFormatted 2\nGeometry\n\"x.geo\"\n");
        assert!(m.contains("unsupported") && m.contains("Geometry"), "{m}");
        let b = read(Path::new("m.mesh"), &[1, 0, 0, 0, 1, 0, 0, 0]);
        assert!(b.err().is_some_and(|e| e.to_string().contains(".meshb")));
        for k in 0..TET.len() {
            let _ = rd(&TET[..k]);
        }
    }
}
