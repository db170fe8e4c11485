//! VTK XML image data `.vti` (uniform grids) and rectilinear grids `.vtr`: reader and writer.
//!
//! # Reading
//! An image data file is `<VTKFile type="ImageData">` holding
//! `<ImageData WholeExtent="x0 x1 y0 y1 z0 z1" Origin="ox oy oz" Spacing="sx sy sz"
//! [Direction="9 numbers"]>` and one or more `<Piece Extent="…">` with `<PointData>` and
//! `<CellData>` arrays (the VTK file formats document, "Image Data"). The point with index
//! (i, j, k) of the whole extent lies at `Origin + (i, j, k) · Spacing`, so the
//! [`Grid`] read numbers its points from the extent's first corner and has
//! `GridGeometry::Uniform { origin: Origin + (x0, y0, z0) · Spacing, spacing: Spacing }`.
//! A rectilinear grid (`type="RectilinearGrid"`) has the same extents, and each piece a
//! `<Coordinates>` element with its x, y and z arrays.
//!
//! The XML and the arrays are read by the `.vtu` machinery ([`crate::io::vtu`]), so every
//! encoding it reads is read here too: ascii, inline base64, appended raw or base64 data,
//! zlib and LZ4 blocks, `UInt32` and `UInt64` headers, both byte orders. The pieces must tile
//! the whole extent: their cells (for an axis of one point, the single layer) are disjoint
//! and cover every cell of the whole extent, so every point lies in a piece (a piece that
//! repeats another's extent, as VTK writes when it streams an unsplittable input, counts
//! once). Points shared by neighbouring pieces are read from each, and the last piece's
//! value is kept. Empty pieces (an extent with an upper bound below its lower bound, as VTK
//! writes them) are skipped. A point array `vtkGhostType` that hides points (bit 2, VTK's
//! `HIDDENPOINT`) becomes the grid's visibility instead of a field, as VTK blanks points.
//!
//! Refused with a typed error, never a panic: a `Direction` other than the identity (tetvis
//! grids are axis aligned), a spacing that is not finite or not positive on an axis with more
//! than one point, non-finite origins or coordinates, more than 2³¹ points, pieces that
//! overlap or leave a gap, arrays whose lengths do not match their piece, and, as for legacy
//! files, grids of more than 2²⁰ points without any data (nothing in such a file bounds its
//! size).
//!
//! # Writing
//! [`write()`] writes a uniform grid as image data, [`write_rectilinear`] a uniform or
//! rectilinear grid as a rectilinear grid: one piece with `WholeExtent` and `Extent`
//! `0 nx−1 0 ny−1 0 nz−1`, appended raw binary in zlib blocks with `UInt64` headers, every
//! field as `Float32` with its `NumberOfComponents` (as the `.vtu` writer does), or ascii
//! with numbers that read back bit-exactly with
//! [`WriteOptions::ascii`](crate::io::WriteOptions::ascii). Hidden points become a `UInt8`
//! point array `vtkGhostType` (2 where hidden), which ParaView honours.
//!
//! # Example
//! ```
//! use tetvis_mesh::io::{self, Dataset, WriteOptions};
//! use tetvis_mesh::{Field, Grid, GridGeometry};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let geometry = GridGeometry::Uniform { origin: [0.0, 1.0, 2.0], spacing: [0.5, 0.25, 1.0] };
//! let mut grid = Grid::new([4, 3, 2], geometry)?;
//! grid.point_data.insert(Field::scalar("s", (0..24).map(|i| i as f32).collect())?);
//! let dir = tempfile::tempdir()?;
//! let path = dir.path().join("grid.vti");
//! io::write_grid(&grid, &path, &WriteOptions::DEFAULT)?;
//! assert_eq!(io::read(&path)?, Dataset::Grid(grid));
//! # Ok(())
//! # }
//! ```

use std::io::Write;
use std::path::Path;

use super::vtu::decode::Plan;
use super::vtu::parse::{attr, Doc, Kind, PieceDesc};
use super::vtu::write::{float_text, out_fields, write_document, Data, OutArray};
use super::vtu::{plan_fields, Ctx, FieldPlan};
use crate::error::ImportError;
use crate::field::{Field, FieldSet};
use crate::grid::{Grid, GridGeometry};
use crate::io::{Dataset, WriteOptions};

/// The most points a grid may have (2³¹).
pub const MAX_GRID_POINTS: u64 = 1 << 31;

/// The most points a grid without any point or cell data may have (2²⁰, as for legacy files).
const MAX_POINTS_WITHOUT_DATA: u64 = 1 << 20;

/// The most pieces a file may have (their tiling is checked pair by pair).
const MAX_PIECES: usize = 4096;

/// Extent values beyond this magnitude are refused (so that sums and products never overflow).
const MAX_EXTENT: i64 = 1 << 40;

/// VTK's `vtkDataSetAttributes::HIDDENPOINT` bit of a `vtkGhostType` value.
const HIDDEN_POINT: u8 = 2;

/// The name of VTK's ghost array.
const GHOST: &str = "vtkGhostType";

/// Reads a `.vti` or `.vtr` file's bytes; `path` is used in messages. (Any VTK XML type is
/// read: the document says what it holds.)
///
/// # Errors
/// [`ImportError::Malformed`] naming the line (XML) or byte (binary data) and the reason,
/// [`ImportError::Unsupported`] for a rotated image (`Direction`), LZMA compression or a
/// grid too large; [`ImportError::Mesh`] when the grid is not valid.
pub fn read(path: &Path, bytes: &[u8]) -> Result<Dataset, ImportError> {
    super::vtu::read(path, bytes)
}

/// An extent: the first and last index along each axis.
type Extent = [[i64; 2]; 3];

fn parse_extent(ctx: &Ctx<'_>, text: &str, pos: usize, what: &str) -> Result<Extent, ImportError> {
    let words: Vec<&str> = text.split_ascii_whitespace().collect();
    if words.len() != 6 {
        return Err(ctx.at_line(
            pos,
            format!("{what}=\"{text}\" must have 6 integers (x0 x1 y0 y1 z0 z1)"),
        ));
    }
    let mut e = [[0i64; 2]; 3];
    for (i, w) in words.iter().enumerate() {
        let v = w
            .parse::<i64>()
            .ok()
            .filter(|v| v.abs() <= MAX_EXTENT)
            .ok_or_else(|| {
                ctx.at_line(
                    pos,
                    format!("{what}=\"{text}\": \"{w}\" is not an integer of at most 2^40"),
                )
            })?;
        if let Some(slot) = e.get_mut(i / 2).and_then(|a| a.get_mut(i % 2)) {
            *slot = v;
        }
    }
    Ok(e)
}

fn parse_floats<const N: usize>(
    ctx: &Ctx<'_>,
    doc: &Doc<'_>,
    key: &str,
    default: [f64; N],
) -> Result<[f64; N], ImportError> {
    let pos = doc.dataset_pos;
    let Some(text) = attr(&doc.dataset_attrs, key) else {
        return Ok(default);
    };
    let words: Vec<&str> = text.split_ascii_whitespace().collect();
    if words.len() != N {
        return Err(ctx.at_line(pos, format!("{key}=\"{text}\" must have {N} numbers")));
    }
    let mut out = default;
    for (o, w) in out.iter_mut().zip(&words) {
        *o = w
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| {
                ctx.at_line(
                    pos,
                    format!("{key}=\"{text}\": \"{w}\" is not a finite number"),
                )
            })?;
    }
    Ok(out)
}

/// The number of points along each axis of a non-empty extent.
fn extent_dims(e: &Extent) -> [u64; 3] {
    e.map(|[a, b]| b.abs_diff(a) + 1)
}

/// A piece of the grid, planned.
struct GridPiece<'a> {
    /// Offset of the piece's first point in the whole extent.
    offset: [usize; 3],
    /// Points along each axis.
    dims: [usize; 3],
    /// Cells along each axis (1 along an axis where the whole grid has one point).
    cell_dims: [usize; 3],
    point_fields: Vec<FieldPlan<'a>>,
    cell_fields: Vec<FieldPlan<'a>>,
    coords: Vec<Plan<'a>>,
}

/// The cell box of a piece (or of the whole extent): per axis the half-open range of cell
/// indices, the single layer [w0, w0 + 1) along an axis where the whole grid has one point.
fn cell_box(e: &Extent, whole: &Extent) -> [[i64; 2]; 3] {
    let mut b = [[0i64; 2]; 3];
    for ((slot, [a0, a1]), [w0, w1]) in b.iter_mut().zip(e).zip(whole) {
        *slot = if w0 == w1 { [*w0, w0 + 1] } else { [*a0, *a1] };
    }
    b
}

fn box_volume(b: &[[i64; 2]; 3]) -> u128 {
    b.iter().map(|[a, c]| u128::from(c.abs_diff(*a))).product()
}

fn boxes_overlap(p: &[[i64; 2]; 3], q: &[[i64; 2]; 3]) -> bool {
    p.iter()
        .zip(q)
        .all(|([a0, a1], [b0, b1])| a0.max(b0) < a1.min(b1))
}

fn plan_grid_piece<'a>(
    ctx: &Ctx<'_>,
    doc: &Doc<'a>,
    p: &PieceDesc<'a>,
    e: &Extent,
    whole: &Extent,
    solid_cells: bool,
) -> Result<GridPiece<'a>, ImportError> {
    let to_usize = |v: u64| usize::try_from(v).unwrap_or(usize::MAX);
    let dims = extent_dims(e).map(to_usize);
    let cb = cell_box(e, whole);
    let cell_dims = cb.map(|[a, b]| to_usize(b.abs_diff(a)));
    let mut offset = [0usize; 3];
    for ((o, [a, _]), [w, _]) in offset.iter_mut().zip(e).zip(whole) {
        *o = to_usize(a.abs_diff(*w));
    }
    // Below 2^31 each: the piece lies inside the whole extent, which is checked to be.
    let npoints: usize = dims.iter().product();
    let ncells: usize = if solid_cells {
        cell_dims.iter().product()
    } else {
        0
    };
    let point_fields = plan_fields(ctx, doc, &p.point_data, npoints, "point")?;
    let cell_fields = plan_fields(ctx, doc, &p.cell_data, ncells, "cell")?;
    let mut coords = Vec::new();
    if doc.kind == Kind::Rectilinear {
        if p.coords.len() != 3 {
            return Err(ctx.at_line(
                p.pos,
                format!(
                    "a RectilinearGrid piece needs <Coordinates> with 3 arrays (x, y, z), this one has {}",
                    p.coords.len()
                ),
            ));
        }
        for ((a, &n), axis) in p.coords.iter().zip(&dims).zip(["x", "y", "z"]) {
            let plan = doc.plan(ctx, a, &format!("{axis} coordinates"))?;
            if plan.n != n {
                return Err(ctx.at_line(
                    a.pos,
                    format!(
                        "{axis} coordinates: {} values, but the piece's extent has {n} points along {axis}",
                        plan.n
                    ),
                ));
            }
            coords.push(plan);
        }
    }
    Ok(GridPiece {
        offset,
        dims,
        cell_dims,
        point_fields,
        cell_fields,
        coords,
    })
}

/// Copies a piece's tuples (`sub` points or cells per axis, `ncomp` values each) into the
/// whole grid's array (`whole` per axis), at `offset`.
fn scatter(
    dst: &mut [f32],
    whole: [usize; 3],
    src: &[f32],
    sub: [usize; 3],
    offset: [usize; 3],
    ncomp: usize,
) {
    let row = sub[0] * ncomp;
    if row == 0 {
        return;
    }
    for (r, s) in src.chunks_exact(row).enumerate() {
        let (j, k) = (r % sub[1].max(1), r / sub[1].max(1));
        let start = ((offset[2] + k) * whole[1] + offset[1] + j) * whole[0] + offset[0];
        if let Some(d) = dst.get_mut(start * ncomp..start * ncomp + row) {
            d.copy_from_slice(s);
        }
    }
}

/// Builds the grid of an `ImageData` or `RectilinearGrid` document (called by the `.vtu`
/// reader, which parsed it).
#[allow(clippy::too_many_lines)]
pub(super) fn assemble(ctx: &Ctx<'_>, doc: &Doc<'_>) -> Result<Dataset, ImportError> {
    let tag = doc.kind.tag();
    let dpos = doc.dataset_pos;
    let whole_text = attr(&doc.dataset_attrs, "WholeExtent")
        .ok_or_else(|| ctx.at_line(dpos, format!("<{tag}> has no WholeExtent")))?;
    let whole = parse_extent(ctx, whole_text, dpos, "WholeExtent")?;
    if whole.iter().any(|[a, b]| b < a) {
        return Err(ctx.at_line(
            dpos,
            format!("WholeExtent=\"{whole_text}\" is empty (an upper bound below its lower bound)"),
        ));
    }
    let wdims = extent_dims(&whole);
    let n = wdims
        .iter()
        .try_fold(1u64, |a, &d| a.checked_mul(d))
        .filter(|&n| n <= MAX_GRID_POINTS)
        .ok_or_else(|| {
            ctx.unsupported_at(
                dpos,
                format!(
                    "WholeExtent=\"{whole_text}\" has {wdims:?} points per axis, more than the {MAX_GRID_POINTS} points tetvis grids may have"
                ),
            )
        })?;
    let dims = wdims.map(|d| usize::try_from(d).unwrap_or(usize::MAX));
    let n = usize::try_from(n).unwrap_or(usize::MAX);
    let solid_cells = dims.iter().any(|&d| d > 1);

    let geometry_uniform = if doc.kind == Kind::Image {
        let origin = parse_floats(ctx, doc, "Origin", [0.0; 3])?;
        let spacing = parse_floats(ctx, doc, "Spacing", [1.0; 3])?;
        let identity = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let direction = parse_floats(ctx, doc, "Direction", identity)?;
        if direction != identity {
            return Err(ctx.unsupported_at(
                dpos,
                format!(
                    "Direction=\"{}\" rotates the image; tetvis grids are axis aligned (only the identity direction is read)",
                    attr(&doc.dataset_attrs, "Direction").unwrap_or("")
                ),
            ));
        }
        for (a, (&s, &d)) in spacing.iter().zip(&dims).enumerate() {
            if d > 1 && s <= 0.0 {
                return Err(ctx.at_line(
                    dpos,
                    format!(
                        "Spacing along {} is {s}; it must be positive on an axis with {d} points",
                        ["x", "y", "z"].get(a).copied().unwrap_or("x")
                    ),
                ));
            }
        }
        let mut o = origin;
        for ((o, s), [w0, _]) in o.iter_mut().zip(&spacing).zip(&whole) {
            #[allow(clippy::cast_precision_loss)]
            let shift = *w0 as f64 * s;
            *o += shift;
        }
        if o.iter().any(|v| !v.is_finite()) {
            return Err(ctx.at_line(
                dpos,
                "Origin + WholeExtent's first corner × Spacing is not finite",
            ));
        }
        Some(GridGeometry::Uniform { origin: o, spacing })
    } else {
        None
    };

    // The pieces, and their tiling of the whole extent.
    let live: Vec<(&PieceDesc<'_>, Extent)> = {
        let mut v = Vec::new();
        for p in &doc.pieces {
            let e = match p.extent.as_deref() {
                Some(t) => parse_extent(ctx, t, p.pos, "Extent")?,
                None if doc.pieces.len() == 1 => whole,
                None => return Err(ctx.at_line(p.pos, "<Piece> has no Extent")),
            };
            if e.iter().any(|[a, b]| b < a) {
                continue; // an empty piece
            }
            if e.iter()
                .zip(&whole)
                .any(|([a0, a1], [w0, w1])| a0 < w0 || a1 > w1)
            {
                return Err(ctx.at_line(
                    p.pos,
                    format!(
                        "Extent=\"{}\" reaches outside WholeExtent=\"{whole_text}\"",
                        p.extent.as_deref().unwrap_or("")
                    ),
                ));
            }
            v.push((p, e));
        }
        v
    };
    if live.is_empty() {
        return Err(ctx.at_line(dpos, format!("<{tag}> has no non-empty <Piece>")));
    }
    if live.len() > MAX_PIECES {
        return Err(ctx.unsupported_at(
            dpos,
            format!("{} pieces (tetvis reads at most {MAX_PIECES})", live.len()),
        ));
    }
    let boxes: Vec<_> = live.iter().map(|(_, e)| cell_box(e, &whole)).collect();
    // A piece repeated with the same extent (VTK's writer streams the whole extent as every
    // piece when its input cannot split it) covers nothing new: it counts once.
    let mut distinct: Vec<usize> = Vec::new();
    for (i, b) in boxes.iter().enumerate() {
        let repeat = distinct.iter().any(|&j| boxes.get(j) == Some(b));
        if repeat {
            continue;
        }
        if let Some(j) = distinct
            .iter()
            .copied()
            .find(|&j| boxes.get(j).is_some_and(|c| boxes_overlap(b, c)))
        {
            let pos = live.get(i).map_or(dpos, |(p, _)| p.pos);
            return Err(ctx.at_line(
                pos,
                format!("piece {i} overlaps piece {j}: the pieces must tile WholeExtent"),
            ));
        }
        distinct.push(i);
    }
    let covered: u128 = distinct
        .iter()
        .filter_map(|&i| boxes.get(i))
        .map(box_volume)
        .sum();
    let want = box_volume(&cell_box(&whole, &whole));
    if covered != want {
        return Err(ctx.at_line(
            dpos,
            format!(
                "the pieces cover {covered} of the {want} cells of WholeExtent=\"{whole_text}\"; they must tile it"
            ),
        ));
    }
    let pieces = live
        .iter()
        .map(|(p, e)| plan_grid_piece(ctx, doc, p, e, &whole, solid_cells))
        .collect::<Result<Vec<_>, _>>()?;

    // Geometry.
    let geometry = match geometry_uniform {
        Some(g) => g,
        None => {
            let mut axes: [Vec<f64>; 3] = dims.map(|d| vec![0.0; d]);
            for piece in &pieces {
                for (((plan, axis), &off), &len) in piece
                    .coords
                    .iter()
                    .zip(axes.iter_mut())
                    .zip(&piece.offset)
                    .zip(&piece.dims)
                {
                    let dst = axis.get_mut(off..off + len).unwrap_or(&mut []);
                    plan.decode(ctx, dst, "f64")?;
                    if let Some(i) = dst.iter().position(|v| !v.is_finite()) {
                        return Err(ctx
                            .at_line(plan.pos, format!("{}: value {i} is not finite", plan.what)));
                    }
                }
            }
            let [x, y, z] = axes;
            GridGeometry::Rectilinear { x, y, z }
        }
    };

    // Fields: those of the first piece that every piece has with the same components.
    let whole_cells = Grid::new(dims, geometry.clone())
        .map_err(|e| ctx.mesh_err(e))?
        .cell_dims();
    let single = pieces.len() == 1;
    let mut point_data = Vec::new();
    let mut cell_data = Vec::new();
    for assoc in [0usize, 1] {
        fn fields_of<'p, 'a>(p: &'p GridPiece<'a>, assoc: usize) -> &'p [FieldPlan<'a>] {
            if assoc == 0 {
                &p.point_fields
            } else {
                &p.cell_fields
            }
        }
        let Some(first) = pieces.first().map(|p| fields_of(p, assoc)) else {
            continue;
        };
        for f0 in first {
            let parts: Option<Vec<(&GridPiece<'_>, &FieldPlan<'_>)>> = pieces
                .iter()
                .map(|p| {
                    fields_of(p, assoc)
                        .iter()
                        .find(|f| f.name == f0.name && f.ncomp == f0.ncomp)
                        .map(|f| (p, f))
                })
                .collect();
            let Some(parts) = parts else {
                log::warn!(
                    "{}: field \"{}\" is missing from some pieces; dropped",
                    ctx.path.display(),
                    f0.name
                );
                continue;
            };
            let (tuples, wdims) = if assoc == 0 {
                (n, dims)
            } else {
                (
                    if solid_cells {
                        whole_cells.iter().product()
                    } else {
                        0
                    },
                    whole_cells,
                )
            };
            let mut values;
            if single {
                values = vec![0f32; f0.plan.n];
                f0.plan.decode(ctx, &mut values, "f32")?;
            } else {
                values = vec![0f32; tuples * f0.ncomp];
                let mut buf = Vec::new();
                for (p, f) in parts {
                    buf.clear();
                    buf.resize(f.plan.n, 0f32);
                    f.plan.decode(ctx, &mut buf, "f32")?;
                    let sub = if assoc == 0 { p.dims } else { p.cell_dims };
                    let mut off = p.offset;
                    if assoc == 1 {
                        // Along an axis of one point the only cell layer is at offset 0.
                        for (o, &d) in off.iter_mut().zip(&dims) {
                            if d == 1 {
                                *o = 0;
                            }
                        }
                    }
                    scatter(&mut values, wdims, &buf, sub, off, f0.ncomp);
                }
            }
            let field =
                Field::new(f0.name.clone(), f0.ncomp, values).map_err(|e| ctx.mesh_err(e))?;
            if assoc == 0 {
                point_data.push(field);
            } else {
                cell_data.push(field);
            }
        }
    }
    let visible = take_ghost(&mut point_data);
    if point_data.is_empty()
        && cell_data.is_empty()
        && visible.is_none()
        && n as u64 > MAX_POINTS_WITHOUT_DATA
    {
        return Err(ctx.unsupported_at(
            dpos,
            format!(
                "WholeExtent=\"{whole_text}\": {n} points and no point or cell data (a grid without data may have at most {MAX_POINTS_WITHOUT_DATA} points)"
            ),
        ));
    }
    let mut g = Grid::new(dims, geometry).map_err(|e| ctx.mesh_err(e))?;
    g.point_data = FieldSet::new();
    g.point_data.insert_all(point_data);
    g.cell_data.insert_all(cell_data);
    g.visible = visible;
    g.point_data
        .check_len(g.num_points())
        .map_err(|e| ctx.mesh_err(e))?;
    g.cell_data
        .check_len(g.num_cells())
        .map_err(|e| ctx.mesh_err(e))?;
    Ok(Dataset::Grid(g))
}

/// Takes VTK's blanking out of a grid's point fields: a one-component `vtkGhostType` field
/// with a hidden point (bit 2, `HIDDENPOINT`, set) is removed and returned as the
/// visibility (`false` where hidden). A ghost array that hides nothing (one that marks
/// duplicate points of a parallel data set, say) stays a field.
pub(super) fn take_ghost(point_data: &mut Vec<Field>) -> Option<Vec<bool>> {
    let i = point_data
        .iter()
        .rposition(|f| f.name() == GHOST && f.components() == 1)?;
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let visible: Vec<bool> = point_data
        .get(i)?
        .values()
        .iter()
        .map(|&g| (g as u8) & HIDDEN_POINT == 0)
        .collect();
    if !visible.contains(&false) {
        return None;
    }
    point_data.remove(i);
    Some(visible)
}

// ---------------------------------------------------------------------------------------------
// Writing

/// `vtkGhostType` values (2 = hidden) when the grid hides some points.
pub(super) fn ghost_values(grid: &Grid) -> Option<Vec<u8>> {
    let v = grid.visible.as_ref()?;
    v.contains(&false).then(|| {
        v.iter()
            .map(|&s| if s { 0 } else { HIDDEN_POINT })
            .collect()
    })
}

fn invalid(msg: String) -> std::io::Error {
    std::io::Error::new(std::io::ErrorKind::InvalidInput, msg)
}

/// The extent `0 nx−1 0 ny−1 0 nz−1` of a grid.
fn extent_text(grid: &Grid) -> String {
    let [a, b, c] = grid.dims().map(|d| d.saturating_sub(1));
    format!("0 {a} 0 {b} 0 {c}")
}

fn triple(v: &[f64; 3]) -> String {
    v.map(float_text).join(" ")
}

/// Writes the point and cell data sections (and `extra` sections) of a grid.
fn write_grid_document(
    grid: &Grid,
    w: &mut dyn Write,
    opts: &WriteOptions,
    kind: &str,
    dataset_attrs: &str,
    extra: &[(&str, &[OutArray<'_>])],
) -> std::io::Result<()> {
    let ghost = ghost_values(grid);
    let mut point_data = out_fields(&grid.point_data);
    if let Some(g) = &ghost {
        point_data.retain(|a| a.name != GHOST);
        point_data.push(OutArray {
            name: GHOST.into(),
            ncomp: 1,
            data: Data::U8(g),
        });
    }
    let cell_data = out_fields(&grid.cell_data);
    let mut sections: Vec<(&str, &[OutArray<'_>])> =
        vec![("PointData", &point_data), ("CellData", &cell_data)];
    sections.extend_from_slice(extra);
    let piece = format!(" Extent=\"{}\"", extent_text(grid));
    write_document(w, kind, dataset_attrs, &piece, &sections, opts)
}

/// Writes a uniform grid as `.vti` image data: one piece, appended raw binary with zlib
/// blocks, or ascii with [`WriteOptions::ascii`].
///
/// # Errors
/// [`std::io::ErrorKind::InvalidInput`] for a rectilinear or curvilinear grid (image data
/// has one origin and spacing), and whatever `w` reports.
pub fn write(grid: &Grid, w: &mut dyn Write, opts: &WriteOptions) -> std::io::Result<()> {
    let GridGeometry::Uniform { origin, spacing } = grid.geometry() else {
        return Err(invalid(
            "a .vti holds a uniform grid (one origin and spacing); this grid is not uniform".into(),
        ));
    };
    let attrs = format!(
        " WholeExtent=\"{}\" Origin=\"{}\" Spacing=\"{}\" Direction=\"1 0 0 0 1 0 0 0 1\"",
        extent_text(grid),
        triple(origin),
        triple(spacing)
    );
    write_grid_document(grid, w, opts, "ImageData", &attrs, &[])
}

/// Writes a uniform or rectilinear grid as a `.vtr` rectilinear grid (Float64 coordinates),
/// with the encodings of [`write()`].
///
/// # Errors
/// [`std::io::ErrorKind::InvalidInput`] for a curvilinear grid, and whatever `w` reports.
pub fn write_rectilinear(
    grid: &Grid,
    w: &mut dyn Write,
    opts: &WriteOptions,
) -> std::io::Result<()> {
    let axes: [Vec<f64>; 3] = match grid.geometry() {
        GridGeometry::Uniform { .. } => {
            let d = grid.dims();
            [
                (0..d[0]).map(|i| grid.point(i, 0, 0)[0]).collect(),
                (0..d[1]).map(|j| grid.point(0, j, 0)[1]).collect(),
                (0..d[2]).map(|k| grid.point(0, 0, k)[2]).collect(),
            ]
        }
        GridGeometry::Rectilinear { x, y, z } => [x.clone(), y.clone(), z.clone()],
        GridGeometry::Curvilinear { .. } => {
            return Err(invalid(
                "a .vtr holds a rectilinear grid (one coordinate list per axis); this grid is curvilinear".into(),
            ))
        }
    };
    let coords: Vec<OutArray<'_>> = axes
        .iter()
        .zip(["x_coordinates", "y_coordinates", "z_coordinates"])
        .map(|(v, name)| OutArray {
            name: name.into(),
            ncomp: 1,
            data: Data::F64(v),
        })
        .collect();
    let attrs = format!(" WholeExtent=\"{}\"", extent_text(grid));
    write_grid_document(
        grid,
        w,
        opts,
        "RectilinearGrid",
        &attrs,
        &[("Coordinates", &coords)],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiles_are_checked_by_volume_and_overlap() {
        let whole: Extent = [[0, 4], [0, 2], [3, 3]];
        let a: Extent = [[0, 2], [0, 2], [3, 3]];
        let b: Extent = [[2, 4], [0, 2], [3, 3]];
        let (ba, bb, bw) = (
            cell_box(&a, &whole),
            cell_box(&b, &whole),
            cell_box(&whole, &whole),
        );
        assert!(!boxes_overlap(&ba, &bb));
        assert_eq!(box_volume(&ba) + box_volume(&bb), box_volume(&bw));
        assert!(boxes_overlap(&ba, &ba));
    }

    #[test]
    fn scatter_places_rows() {
        let mut dst = vec![0f32; 3 * 2 * 2];
        let src = [1f32, 2.0, 3.0, 4.0];
        scatter(&mut dst, [3, 2, 2], &src, [2, 1, 2], [1, 1, 0], 1);
        assert_eq!(
            dst,
            [0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 0.0, 0.0, 0.0, 0.0, 3.0, 4.0]
        );
    }
}
