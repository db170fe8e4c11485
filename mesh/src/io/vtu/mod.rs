//! VTK XML `.vtu` (unstructured grid) and `.vtp` (poly data): reader and `.vtu` writer.
//!
//! # Reading
//! Every encoding VTK writes is read: `format="ascii"`, `"binary"` (inline base64, the header
//! either encoded on its own or in one stream with the data) and `"appended"`, with
//! `<AppendedData encoding="raw">` (ParaView's default; the blob after the `_` marker is not
//! text, so only the XML before it is parsed) or `encoding="base64"`. Blocks compressed with
//! `vtkZLibDataCompressor` or `vtkLZ4DataCompressor` are decompressed in parallel, each block
//! straight into the output array; `vtkLZMADataCompressor` is refused with a clear error.
//! Headers are `UInt32` (also when `header_type` is absent) or `UInt64`, little- or big-endian.
//!
//! Pieces are concatenated. Poly data cells come out in VTK's cell order, verts, lines, polys,
//! strips, as vertex/poly-vertex, line/poly-line, triangle/quad/polygon and triangle-strip cells.
//! Point and cell arrays become [`Field`]s (any component count, integers as f32); string
//! arrays, `<FieldData>` and `<InformationKey>`s are skipped. Polyhedron cells (VTK type 42)
//! are refused, naming the cell.
//!
//! # Writing
//! [`write()`] writes one piece, appended raw binary with zlib-compressed blocks of 32 768 bytes
//! (`header_type="UInt64"`): Float64 points, Int64 connectivity and offsets, UInt8 types and
//! every point and cell field as Float32 with its `NumberOfComponents`. With
//! [`WriteOptions::ascii`](crate::io::WriteOptions::ascii) it writes `format="ascii"`
//! instead, with numbers that read back bit-exactly.
//!
//! # Layout
//! `parse` reads the XML structure (the `<VTKFile>` attributes, pieces and `<DataArray>`
//! tags, up to the appended blob), `decode` the values of each array (ascii, base64 and
//! appended data, headers, zlib and LZ4 blocks) and `write` writes; this module assembles
//! the pieces into one [`MixedMesh`].

pub(super) mod decode;
pub(super) mod parse;
pub(super) mod write;

use std::path::Path;

use crate::cells::{CellType, MixedMesh};
use crate::error::{ImportError, Location};
use crate::field::{Field, FieldSet};
use crate::io::Dataset;

use decode::Plan;
use parse::{parse_doc, ArrayDesc, Doc, Kind, PieceDesc};

pub use write::write;

// ---------------------------------------------------------------------------------------------
// Context and messages

/// The file being read, for messages.
pub(super) struct Ctx<'a> {
    pub(super) path: &'a Path,
    pub(super) bytes: &'a [u8],
}

impl Ctx<'_> {
    /// The 1-based line of byte `pos`.
    pub(super) fn line_of(&self, pos: usize) -> u64 {
        let end = pos.min(self.bytes.len());
        let nl = self
            .bytes
            .get(..end)
            .map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count());
        nl as u64 + 1
    }

    pub(super) fn at_line(&self, pos: usize, reason: impl Into<String>) -> ImportError {
        ImportError::malformed(self.path, Location::Line(self.line_of(pos)), reason)
    }

    pub(super) fn unsupported_at(&self, pos: usize, what: impl Into<String>) -> ImportError {
        ImportError::unsupported(self.path, Location::Line(self.line_of(pos)), what)
    }

    pub(super) fn at_byte(&self, pos: usize, reason: impl Into<String>) -> ImportError {
        ImportError::malformed(self.path, Location::Byte(pos as u64), reason)
    }

    pub(super) fn mesh_err(&self, source: crate::error::MeshError) -> ImportError {
        ImportError::Mesh {
            path: self.path.to_path_buf(),
            source,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Assembling the mesh

/// A planned field of one piece.
pub(super) struct FieldPlan<'a> {
    pub(super) name: String,
    pub(super) ncomp: usize,
    pub(super) plan: Plan<'a>,
}

/// How a group of cells gets its types.
enum Types<'a> {
    Array(Plan<'a>),
    /// Poly data section: 0 verts, 1 lines, 2 strips, 3 polys.
    Poly(usize),
}

/// A group of cells: a `<Cells>` element or one poly data section.
struct Group<'a> {
    conn: Plan<'a>,
    offsets: Plan<'a>,
    types: Types<'a>,
    ncells: usize,
}

struct PiecePlan<'a> {
    npoints: usize,
    points: Option<Plan<'a>>,
    groups: Vec<Group<'a>>,
    ncells: usize,
    point_fields: Vec<FieldPlan<'a>>,
    cell_fields: Vec<FieldPlan<'a>>,
}

fn find<'x, 'a>(arrays: &'x [ArrayDesc<'a>], name: &str) -> Option<&'x ArrayDesc<'a>> {
    arrays.iter().find(|a| a.name.as_deref() == Some(name))
}

/// Plans the numeric arrays of a `<PointData>` or `<CellData>` (string arrays are skipped),
/// each with `tuples` tuples.
pub(super) fn plan_fields<'a>(
    ctx: &Ctx<'_>,
    doc: &Doc<'a>,
    arrays: &[ArrayDesc<'a>],
    tuples: usize,
    assoc: &str,
) -> Result<Vec<FieldPlan<'a>>, ImportError> {
    let mut out = Vec::new();
    for (i, a) in arrays.iter().enumerate() {
        if a.is_string {
            continue;
        }
        let name = a
            .name
            .clone()
            .unwrap_or_else(|| format!("{assoc}_array_{i}"));
        let plan = doc.plan(ctx, a, &format!("{assoc} array \"{name}\""))?;
        let want = tuples.saturating_mul(a.ncomp);
        if plan.n != want {
            return Err(ctx.at_line(
                a.pos,
                format!(
                    "{assoc} array \"{name}\" has {} values, but {tuples} tuples of {} components need {want}",
                    plan.n, a.ncomp
                ),
            ));
        }
        out.push(FieldPlan {
            name,
            ncomp: a.ncomp,
            plan,
        });
    }
    Ok(out)
}

fn plan_piece<'a>(
    ctx: &Ctx<'_>,
    doc: &Doc<'a>,
    p: &PieceDesc<'a>,
) -> Result<PiecePlan<'a>, ImportError> {
    let npoints = usize::try_from(p.npoints)
        .map_err(|_| ctx.at_line(p.pos, "NumberOfPoints is too large"))?;
    let points = match p.points.first() {
        Some(a) => {
            if a.ncomp != 3 {
                return Err(ctx.at_line(
                    a.pos,
                    format!("Points have {} components, expected 3", a.ncomp),
                ));
            }
            let plan = doc.plan(ctx, a, "Points")?;
            if Some(plan.n) != npoints.checked_mul(3) {
                return Err(ctx.at_line(
                    a.pos,
                    format!(
                        "Points: {} values, but NumberOfPoints=\"{}\" needs {} × 3",
                        plan.n, p.npoints, p.npoints
                    ),
                ));
            }
            Some(plan)
        }
        None if npoints == 0 => None,
        None => {
            return Err(ctx.at_line(
                p.pos,
                format!("NumberOfPoints=\"{npoints}\" but the piece has no <Points> array"),
            ))
        }
    };
    let mut groups = Vec::new();
    let group = |arrays: &[ArrayDesc<'a>],
                 label: &str,
                 claimed: u64,
                 types: Option<()>|
     -> Result<Option<Group<'a>>, ImportError> {
        let conn = find(arrays, "connectivity");
        let offs = find(arrays, "offsets");
        let (conn, offs) = match (conn, offs) {
            (Some(c), Some(o)) => (c, o),
            _ if claimed == 0 => return Ok(None),
            _ => {
                return Err(ctx.at_line(
                    p.pos,
                    format!("{label}: {claimed} cells claimed but no connectivity/offsets arrays"),
                ))
            }
        };
        let conn = doc.plan(ctx, conn, &format!("{label} connectivity"))?;
        let offsets = doc.plan(ctx, offs, &format!("{label} offsets"))?;
        if offsets.n as u64 != claimed {
            return Err(ctx.at_line(
                offsets.pos,
                format!(
                    "{label} offsets: {} values, but the piece claims {claimed} cells",
                    offsets.n
                ),
            ));
        }
        let types = match types {
            Some(()) => {
                let t = find(arrays, "types")
                    .ok_or_else(|| ctx.at_line(p.pos, format!("{label}: no types array")))?;
                let t = doc.plan(ctx, t, &format!("{label} types"))?;
                if t.n != offsets.n {
                    return Err(ctx.at_line(
                        t.pos,
                        format!("{label} types: {} values for {} cells", t.n, offsets.n),
                    ));
                }
                Types::Array(t)
            }
            None => Types::Poly(0),
        };
        let ncells = offsets.n;
        Ok(Some(Group {
            conn,
            offsets,
            types,
            ncells,
        }))
    };
    match doc.kind {
        Kind::Unstructured => {
            if let Some(g) = group(&p.cells, "Cells", p.ncells, Some(()))? {
                groups.push(g);
            }
        }
        // Grids are assembled by `io::vti`; `read` never plans their pieces here.
        Kind::Image | Kind::Rectilinear => {}
        Kind::Poly => {
            // VTK's cell order: verts, lines, polys, strips.
            for (sec, label) in [(0usize, "Verts"), (1, "Lines"), (3, "Polys"), (2, "Strips")] {
                let arrays = p.poly.get(sec).map_or(&[][..], Vec::as_slice);
                let claimed = p.npoly.get(sec).copied().unwrap_or(0);
                if let Some(mut g) = group(arrays, label, claimed, None)? {
                    g.types = Types::Poly(sec);
                    groups.push(g);
                }
            }
        }
    }
    let ncells = groups.iter().map(|g| g.ncells).sum();
    let point_fields = plan_fields(ctx, doc, &p.point_data, npoints, "point")?;
    let cell_fields = plan_fields(ctx, doc, &p.cell_data, ncells, "cell")?;
    Ok(PiecePlan {
        npoints,
        points,
        groups,
        ncells,
        point_fields,
        cell_fields,
    })
}

/// The name of a VTK cell type tetvis does not read, for messages.
fn unknown_type_name(code: u8) -> String {
    match code {
        0 => "VTK_EMPTY_CELL (type 0)".into(),
        42 => "VTK_POLYHEDRON (type 42)".into(),
        41 => "VTK_CONVEX_POINT_SET (type 41)".into(),
        68..=74 => format!("a Lagrange cell (type {code})"),
        75..=81 => format!("a Bézier cell (type {code})"),
        c => format!("VTK cell type {c}"),
    }
}

/// Reads a `.vtu` or `.vtp` file's bytes (an `ImageData` or `RectilinearGrid` document is
/// read as [`crate::io::vti::read`] reads it: the XML says what the file holds).
///
/// # Errors
/// [`ImportError::Malformed`] naming the line (XML) or byte (binary data) and the reason;
/// [`ImportError::Unsupported`] for other VTK XML data set types, LZMA compression and
/// polyhedron cells; [`ImportError::Mesh`] when the cells do not make a valid mesh.
#[allow(clippy::too_many_lines)]
pub fn read(path: &Path, bytes: &[u8]) -> Result<Dataset, ImportError> {
    let ctx = Ctx { path, bytes };
    let doc = parse_doc(&ctx)?;
    if matches!(doc.kind, Kind::Image | Kind::Rectilinear) {
        return super::vti::assemble(&ctx, &doc);
    }
    let plans = doc
        .pieces
        .iter()
        .map(|p| plan_piece(&ctx, &doc, p))
        .collect::<Result<Vec<_>, _>>()?;

    let total_points: usize = plans.iter().map(|p| p.npoints).sum();
    let total_cells: usize = plans.iter().map(|p| p.ncells).sum();
    let total_conn: usize = plans
        .iter()
        .flat_map(|p| p.groups.iter())
        .map(|g| g.conn.n)
        .sum();
    if u32::try_from(total_conn).is_err() || u32::try_from(total_points).is_err() {
        return Err(ImportError::unsupported(
            path,
            Location::File,
            format!("{total_points} points and {total_conn} connectivity entries: more than 32-bit ids address"),
        ));
    }

    let mut mesh = MixedMesh {
        points: vec![[0.0; 3]; total_points],
        types: Vec::with_capacity(total_cells),
        offsets: vec![0u32; total_cells + 1],
        connectivity: vec![0u32; total_conn],
        point_data: FieldSet::new(),
        cell_data: FieldSet::new(),
    };
    let mut codes = Vec::new();
    let (mut pbase, mut cbase, mut kbase) = (0usize, 0usize, 0usize);
    for plan in &plans {
        if let Some(pp) = &plan.points {
            let dst = mesh
                .points
                .get_mut(pbase..pbase + plan.npoints)
                .unwrap_or(&mut [])
                .as_flattened_mut();
            pp.decode(&ctx, dst, "f64")?;
        }
        let np = u32::try_from(plan.npoints).unwrap_or(u32::MAX);
        let shift = u32::try_from(pbase).unwrap_or(u32::MAX);
        for g in &plan.groups {
            let kn = g.conn.n;
            let conn = mesh
                .connectivity
                .get_mut(kbase..kbase + kn)
                .unwrap_or(&mut []);
            g.conn.decode(&ctx, conn, "a 32-bit point id")?;
            let bad = conn.iter().position(|&v| v >= np);
            if let Some(i) = bad {
                return Err(ctx.at_line(
                    g.conn.pos,
                    format!(
                        "{}: entry {i} is point {}, but the piece has {} points",
                        g.conn.what,
                        conn.get(i).copied().unwrap_or(0),
                        plan.npoints
                    ),
                ));
            }
            if shift != 0 {
                conn.iter_mut().for_each(|v| *v += shift);
            }
            let offs = mesh
                .offsets
                .get_mut(cbase + 1..cbase + 1 + g.ncells)
                .unwrap_or(&mut []);
            g.offsets.decode(&ctx, offs, "a 32-bit offset")?;
            let mut prev = 0u32;
            for (i, &o) in offs.iter().enumerate() {
                if o < prev {
                    return Err(ctx.at_line(
                        g.offsets.pos,
                        format!(
                            "{}: offset {i} ({o}) is smaller than the one before ({prev})",
                            g.offsets.what
                        ),
                    ));
                }
                prev = o;
            }
            if prev as usize != kn {
                return Err(ctx.at_line(
                    g.offsets.pos,
                    format!(
                        "{}: the last offset is {prev}, but the connectivity has {kn} entries",
                        g.offsets.what
                    ),
                ));
            }
            // Shifted by the entries of earlier groups only now that every offset is at most
            // kn: kbase + kn <= total_conn fits a u32 (checked above), where a huge offset
            // shifted before the check overflowed.
            let kshift = u32::try_from(kbase).unwrap_or(u32::MAX);
            if kshift != 0 {
                offs.iter_mut().for_each(|o| *o += kshift);
            }
            match &g.types {
                Types::Array(tp) => {
                    codes.clear();
                    codes.resize(g.ncells, 0u8);
                    tp.decode(&ctx, &mut codes, "a cell type (0..255)")?;
                    for (i, &c) in codes.iter().enumerate() {
                        match CellType::from_vtk(c) {
                            Some(t) => mesh.types.push(t),
                            None => {
                                return Err(ImportError::unsupported(
                                    path,
                                    Location::Line(ctx.line_of(tp.pos)),
                                    format!(
                                        "cell {} is {}, which tetvis does not read",
                                        cbase + i,
                                        unknown_type_name(c)
                                    ),
                                ))
                            }
                        }
                    }
                }
                Types::Poly(sec) => {
                    let offs = mesh.offsets.get(cbase..=cbase + g.ncells).unwrap_or(&[]);
                    for w in offs.windows(2) {
                        let n = w
                            .get(1)
                            .copied()
                            .unwrap_or(0)
                            .saturating_sub(w.first().copied().unwrap_or(0));
                        mesh.types.push(match (sec, n) {
                            (0, 1) => CellType::Vertex,
                            (0, _) => CellType::PolyVertex,
                            (1, 2) => CellType::Line,
                            (1, _) => CellType::PolyLine,
                            (3, 3) => CellType::Triangle,
                            (3, 4) => CellType::Quad,
                            (3, _) => CellType::Polygon,
                            _ => CellType::TriangleStrip,
                        });
                    }
                }
            }
            cbase += g.ncells;
            kbase += kn;
        }
        pbase += plan.npoints;
    }

    // Fields: those of the first piece that every piece has with the same components.
    for (assoc, first) in [
        (0, plans.first().map(|p| &p.point_fields)),
        (1, plans.first().map(|p| &p.cell_fields)),
    ] {
        let Some(first) = first else { continue };
        for f0 in first {
            let parts: Option<Vec<&FieldPlan<'_>>> = plans
                .iter()
                .map(|p| {
                    let fs = if assoc == 0 {
                        &p.point_fields
                    } else {
                        &p.cell_fields
                    };
                    fs.iter().find(|f| f.name == f0.name && f.ncomp == f0.ncomp)
                })
                .collect();
            let Some(parts) = parts else {
                log::warn!(
                    "{}: field \"{}\" is missing from some pieces; dropped",
                    path.display(),
                    f0.name
                );
                continue;
            };
            let total: usize = parts.iter().map(|f| f.plan.n).sum();
            let mut values = vec![0f32; total];
            let mut at = 0;
            for f in parts {
                let dst = values.get_mut(at..at + f.plan.n).unwrap_or(&mut []);
                f.plan.decode(&ctx, dst, "f32")?;
                at += f.plan.n;
            }
            let field =
                Field::new(f0.name.clone(), f0.ncomp, values).map_err(|e| ctx.mesh_err(e))?;
            if assoc == 0 {
                mesh.point_data.insert(field);
            } else {
                mesh.cell_data.insert(field);
            }
        }
    }
    mesh.check().map_err(|e| ctx.mesh_err(e))?;
    Ok(Dataset::Unstructured(mesh))
}

#[cfg(test)]
mod tests {
    use std::borrow::Cow;

    use base64::Engine as _;

    use super::decode::{convert, stream_bytes, DType, Stream, B64};
    use super::*;

    fn read_str(s: &str) -> Result<MixedMesh, ImportError> {
        match read(Path::new("t.vtu"), s.as_bytes())? {
            Dataset::Unstructured(m) => Ok(m),
            Dataset::Grid(_) => Err(ImportError::malformed("t.vtu", Location::File, "grid")),
        }
    }

    const ONE_TET: &str = r#"<VTKFile type="UnstructuredGrid" version="1.0">
<UnstructuredGrid><Piece NumberOfPoints="4" NumberOfCells="1">
<PointData><DataArray type="Float32" Name="s" format="ascii">1 2 3 4.5</DataArray></PointData>
<Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">0 0 0 1 0 0 0 1 0 0 0 1</DataArray></Points>
<Cells><DataArray type="Int32" Name="connectivity" format="ascii">0 1 2 3</DataArray>
<DataArray type="Int32" Name="offsets" format="ascii">4</DataArray>
<DataArray type="UInt8" Name="types" format="ascii">10</DataArray></Cells>
</Piece></UnstructuredGrid></VTKFile>"#;

    #[test]
    fn ascii_tet() -> Result<(), ImportError> {
        let m = read_str(ONE_TET)?;
        assert_eq!(m.points.len(), 4);
        assert_eq!(m.types, vec![CellType::Tetra]);
        assert_eq!(m.cell(0), &[0, 1, 2, 3]);
        assert_eq!(
            m.point_data.get("s").map(|f| f.values().to_vec()),
            Some(vec![1.0, 2.0, 3.0, 4.5])
        );
        Ok(())
    }

    #[test]
    fn old_type_names_and_cdata() -> Result<(), ImportError> {
        let doc = ONE_TET
            .replace("type=\"Float32\"", "type=\"Float\"")
            .replace(
                "type=\"Int32\" Name=\"connectivity\" format=\"ascii\">0 1 2 3<",
                "type=\"Int\" Name=\"connectivity\" format=\"ascii\"><![CDATA[0 1 2 3]]><",
            );
        assert!(doc.contains("CDATA") && doc.contains("\"Float\""));
        let m = read_str(&doc)?;
        assert_eq!(m.cell(0), &[0, 1, 2, 3]);
        assert_eq!(m.point_data.get("s").map(|f| f.values()[3]), Some(4.5));
        Ok(())
    }

    #[test]
    fn conversions_check_ranges() {
        let mut out = [0u32; 2];
        let src: Vec<u8> = [-1i64, 5].iter().flat_map(|v| v.to_le_bytes()).collect();
        assert!(!convert(&src, DType::I64, false, &mut out));
        let src: Vec<u8> = [7i64, 5].iter().flat_map(|v| v.to_be_bytes()).collect();
        assert!(convert(&src, DType::I64, true, &mut out));
        assert_eq!(out, [7, 5]);
        let mut f = [0f32; 1];
        assert!(convert(&1.5f64.to_le_bytes(), DType::F64, false, &mut f));
        assert_eq!(f, [1.5]);
    }

    #[test]
    fn base64_ranges_decode_anywhere() {
        let data: Vec<u8> = (0..=255u8).collect();
        let text = B64.encode(&data);
        let s = Stream::B64(Cow::Borrowed(text.as_bytes()), 0);
        let mut buf = Vec::new();
        for (a, l) in [(0, 1), (1, 2), (2, 7), (100, 156), (254, 2)] {
            assert_eq!(stream_bytes(&s, a, l, &mut buf).ok(), data.get(a..a + l));
        }
        assert!(stream_bytes(&s, 250, 10, &mut buf).is_err());
    }

    #[test]
    fn bad_ascii_value_names_line() {
        let bad = ONE_TET.replace("0 1 2 3</", "0 1 x 3</");
        let e = read_str(&bad)
            .map(|_| ())
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains("t.vtu, line 5"), "{e}");
        assert!(e.contains("\"x\""), "{e}");
    }
}
