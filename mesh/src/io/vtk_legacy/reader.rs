//! The legacy reader proper: header, geometry keywords per dataset type, attributes.

use std::path::Path;

use super::cursor::{decode_name, show, Cursor, DType};
use crate::cells::{CellType, MixedMesh};
use crate::error::{ImportError, MeshError};
use crate::field::{Association, Field, FieldSet};
use crate::grid::{Grid, GridGeometry};
use crate::io::Dataset;

/// The dataset types tetvis reads.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum Kind {
    Unstructured,
    StructuredPoints,
    StructuredGrid,
    Rectilinear,
    PolyData,
}

/// Cells as a `CELLS`, `POLYGONS`, … block gives them.
struct CellBlock {
    /// `offsets.len()` = cells + 1, starting at 0.
    offsets: Vec<u32>,
    connectivity: Vec<u32>,
    /// Where the block's keyword is.
    at: usize,
}

impl CellBlock {
    fn num_cells(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    fn cell(&self, i: usize) -> &[u32] {
        let a = self.offsets.get(i).copied().unwrap_or(0) as usize;
        let b = self.offsets.get(i + 1).copied().unwrap_or(0) as usize;
        self.connectivity.get(a..b).unwrap_or_default()
    }
}

/// The most points a `STRUCTURED_POINTS` or `RECTILINEAR_GRID` may have when it carries no
/// point or cell data (2^20, a 101³ grid): with data, the values in the file bound the point
/// count; without, nothing does, and converting the grid to tetrahedra would need about
/// 400 bytes per point.
const MAX_POINTS_WITHOUT_DATA: usize = 1 << 20;

const POLY_KEYWORDS: [&str; 4] = ["VERTICES", "LINES", "POLYGONS", "TRIANGLE_STRIPS"];

struct Reader<'a> {
    c: Cursor<'a>,
    path: &'a Path,
    kind: Kind,
    points: Option<(Vec<[f64; 3]>, usize)>,
    cells: Option<CellBlock>,
    types: Option<(Vec<CellType>, usize)>,
    poly: [Option<CellBlock>; 4],
    dims: Option<([usize; 3], usize)>,
    origin: [f64; 3],
    spacing: [f64; 3],
    coords: [Option<(Vec<f64>, usize)>; 3],
    /// The attribute section being read: association and tuple count.
    assoc: Option<(Association, usize)>,
    /// Fields in file order, made a [`FieldSet`] at the end ([`fields`]): one by one, the
    /// inserts would be quadratic in the number of arrays, which a file may make large.
    point_data: Vec<Field>,
    cell_data: Vec<Field>,
    last_components: usize,
}

/// Reads a legacy file (see the module docs of `vtk_legacy`).
pub(super) fn read(path: &Path, bytes: &[u8]) -> Result<Dataset, ImportError> {
    let bytes = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    let mut c = Cursor::new(path, bytes);
    let first = c
        .line()
        .ok_or_else(|| c.err(0, "empty file: expected '# vtk DataFile Version x.y'"))?;
    let words: Vec<&[u8]> = first
        .split(|&ch| super::cursor::is_space(ch))
        .filter(|w| !w.is_empty())
        .collect();
    let is_vtk = match words.as_slice() {
        [hash, vtk, ..] if *hash == b"#" => vtk.eq_ignore_ascii_case(b"vtk"),
        [hashvtk, ..] => hashvtk.eq_ignore_ascii_case(b"#vtk"),
        [] => false,
    };
    if !is_vtk {
        return Err(c.err(
            0,
            format!(
                "not a VTK legacy file: the first line must be '# vtk DataFile Version x.y', found '{}'",
                show(first)
            ),
        ));
    }
    // The title (any text, possibly empty).
    if c.line().is_none() {
        return Err(c.err(
            c.pos(),
            "the file ends after its first line: expected a title",
        ));
    }
    let (at, fmt) = c.word("ASCII or BINARY")?;
    if fmt.eq_ignore_ascii_case(b"BINARY") {
        c.binary = true;
    } else if !fmt.eq_ignore_ascii_case(b"ASCII") {
        return Err(c.err(
            at,
            format!("expected ASCII or BINARY, found '{}'", show(fmt)),
        ));
    }
    let _ = c.line();
    let (at, kw) = c.word("DATASET")?;
    if !kw.eq_ignore_ascii_case(b"DATASET") {
        if kw.eq_ignore_ascii_case(b"FIELD") {
            return Err(c.unsupported(at, "a file of field data only (no DATASET)"));
        }
        return Err(c.err(at, format!("expected DATASET, found '{}'", show(kw))));
    }
    let (at, ty) = c.word("a dataset type")?;
    let kind = match ty.to_ascii_uppercase().as_slice() {
        b"UNSTRUCTURED_GRID" => Kind::Unstructured,
        b"STRUCTURED_POINTS" => Kind::StructuredPoints,
        b"STRUCTURED_GRID" => Kind::StructuredGrid,
        b"RECTILINEAR_GRID" => Kind::Rectilinear,
        b"POLYDATA" => Kind::PolyData,
        b"FIELD" | b"IMAGE_DATA" | b"HYPER_TREE_GRID" | b"GRAPH" | b"TABLE" => {
            return Err(c.unsupported(
                at,
                format!("dataset type {} (tetvis reads UNSTRUCTURED_GRID, POLYDATA, STRUCTURED_POINTS, STRUCTURED_GRID and RECTILINEAR_GRID)", show(ty)),
            ))
        }
        _ => {
            return Err(c.err(
                at,
                format!("unknown dataset type '{}'", show(ty)),
            ))
        }
    };
    let mut r = Reader {
        c,
        path,
        kind,
        points: None,
        cells: None,
        types: None,
        poly: [None, None, None, None],
        dims: None,
        origin: [0.0; 3],
        spacing: [1.0; 3],
        coords: [None, None, None],
        assoc: None,
        point_data: Vec::new(),
        cell_data: Vec::new(),
        last_components: 1,
    };
    r.run()?;
    r.finish()
}

/// The fields read, as a set: a later array of the same name replaces the earlier one.
fn fields(read: Vec<Field>) -> FieldSet {
    let mut s = FieldSet::new();
    s.insert_all(read);
    s
}

fn mesh_err(path: &Path, source: MeshError) -> ImportError {
    ImportError::Mesh {
        path: path.to_path_buf(),
        source,
    }
}

impl Reader<'_> {
    fn run(&mut self) -> Result<(), ImportError> {
        while !self.c.at_end() {
            let (at, kw) = self.c.word("a keyword")?;
            let k = String::from_utf8_lossy(kw).to_ascii_uppercase();
            let kind = self.kind;
            match k.as_str() {
                "POINTS"
                    if matches!(
                        kind,
                        Kind::Unstructured | Kind::StructuredGrid | Kind::PolyData
                    ) =>
                {
                    self.read_points(at)?;
                }
                "CELLS" if kind == Kind::Unstructured => {
                    if self.cells.is_some() {
                        return Err(self.c.err(at, "a second CELLS block"));
                    }
                    let b = self.cell_block(at, "CELLS")?;
                    self.check_types_match(&b, self.types.as_ref())?;
                    self.cells = Some(b);
                }
                "CELL_TYPES" if kind == Kind::Unstructured => self.read_cell_types(at)?,
                "VERTICES" | "LINES" | "POLYGONS" | "TRIANGLE_STRIPS" if kind == Kind::PolyData => {
                    let i = POLY_KEYWORDS.iter().position(|&p| p == k).unwrap_or(0);
                    if self.poly.get(i).is_some_and(Option::is_some) {
                        return Err(self.c.err(at, format!("a second {k} block")));
                    }
                    let b =
                        self.cell_block(at, POLY_KEYWORDS.get(i).copied().unwrap_or("cells"))?;
                    if let Some(slot) = self.poly.get_mut(i) {
                        *slot = Some(b);
                    }
                }
                "DIMENSIONS" if kind != Kind::Unstructured && kind != Kind::PolyData => {
                    let mut d = [0usize; 3];
                    for (i, v) in d.iter_mut().enumerate() {
                        let (wat, n) = self.c.count("a grid dimension")?;
                        *v = usize::try_from(n).ok().filter(|&n| n >= 1).ok_or_else(|| {
                            self.c.err(
                                wat,
                                format!(
                                    "DIMENSIONS: dimension {i} is {n}; each must be at least 1"
                                ),
                            )
                        })?;
                    }
                    d.iter()
                        .try_fold(1usize, |a, &x| a.checked_mul(x))
                        .filter(|&n| n <= u32::MAX as usize)
                        .ok_or_else(|| {
                            self.c.err(at, format!("DIMENSIONS {d:?}: too many points"))
                        })?;
                    self.dims = Some((d, at));
                }
                "ORIGIN" if kind == Kind::StructuredPoints => {
                    for i in 0..3 {
                        self.origin[i] = self.c.real("an ORIGIN coordinate")?;
                    }
                }
                "SPACING" | "ASPECT_RATIO" if kind == Kind::StructuredPoints => {
                    for i in 0..3 {
                        self.spacing[i] = self.c.real("a SPACING value")?;
                    }
                }
                "X_COORDINATES" | "Y_COORDINATES" | "Z_COORDINATES"
                    if kind == Kind::Rectilinear =>
                {
                    let axis = usize::from(k.as_bytes().first().copied().unwrap_or(b'X') - b'X');
                    let (_, n) = self.c.count("a coordinate count")?;
                    let dt = self.dtype()?;
                    self.c.end_header();
                    let v: Vec<f64> = self.c.array(at, n, dt, &k)?;
                    self.c.skip_metadata(1);
                    if let Some(slot) = self.coords.get_mut(axis) {
                        *slot = Some((v, at));
                    }
                }
                "FIELD" => {
                    let target = self.assoc;
                    self.read_field(target)?;
                }
                "POINT_DATA" => {
                    let (_, n) = self.c.count("a point count")?;
                    let expected = self.num_points(at)?;
                    if n != expected as u64 {
                        return Err(self.c.err(
                            at,
                            format!("POINT_DATA {n}, but the dataset has {expected} points"),
                        ));
                    }
                    self.assoc = Some((Association::Point, expected));
                }
                "CELL_DATA" => {
                    let (_, n) = self.c.count("a cell count")?;
                    let expected = self.num_cells(at)?;
                    if n != expected as u64 {
                        return Err(self.c.err(
                            at,
                            format!("CELL_DATA {n}, but the dataset has {expected} cells"),
                        ));
                    }
                    self.assoc = Some((Association::Cell, expected));
                }
                "METADATA" => {
                    self.c.rewind(at);
                    self.c.skip_metadata(self.last_components);
                }
                "SCALARS"
                | "COLOR_SCALARS"
                | "LOOKUP_TABLE"
                | "VECTORS"
                | "NORMALS"
                | "TEXTURE_COORDINATES"
                | "TENSORS"
                | "TENSORS6"
                | "GLOBAL_IDS"
                | "PEDIGREE_IDS"
                | "EDGE_FLAGS"
                | "RATIONAL_WEIGHTS"
                | "HIGHER_ORDER_DEGREES" => self.attribute(at, &k)?,
                _ => {
                    return Err(self.c.err(
                        at,
                        format!(
                            "unexpected keyword '{}' for DATASET {}",
                            show(kw),
                            kind_name(kind)
                        ),
                    ))
                }
            }
        }
        Ok(())
    }

    /// The next word as a value type.
    fn dtype(&mut self) -> Result<DType, ImportError> {
        let (at, w) = self.c.word("a value type")?;
        DType::parse(w).ok_or_else(|| self.c.unsupported(at, format!("value type '{}'", show(w))))
    }

    fn read_points(&mut self, at: usize) -> Result<(), ImportError> {
        if self.points.is_some() {
            return Err(self.c.err(at, "a second POINTS block"));
        }
        let (_, n) = self.c.count("a point count")?;
        let dt = self.dtype()?;
        self.c.end_header();
        let count = n
            .checked_mul(3)
            .ok_or_else(|| self.c.err(at, format!("POINTS {n}: too many")))?;
        let v: Vec<f64> = self.c.array(at, count, dt, "POINTS")?;
        self.c.skip_metadata(3);
        let pts = v.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
        self.points = Some((pts, at));
        Ok(())
    }

    /// Reads a cell list after its keyword: `n size` and count-prefixed cells (4.x), or
    /// `n+1 size` with `OFFSETS` and `CONNECTIVITY` arrays (5.x).
    fn cell_block(&mut self, at: usize, what: &str) -> Result<CellBlock, ImportError> {
        let (_, a) = self.c.count("a cell count")?;
        let (_, b) = self.c.count("a cell list size")?;
        self.c.end_header();
        let new_layout = if self.c.binary {
            self.c.at_keyword("OFFSETS")
        } else {
            self.c
                .peek_word()
                .is_some_and(|w| w.eq_ignore_ascii_case(b"OFFSETS"))
        };
        let int = if self.c.binary {
            DType::I32
        } else {
            DType::I64
        };
        if !new_layout {
            if a > b {
                return Err(self.c.err(
                    at,
                    format!("{what} {a} {b}: {a} cells cannot fit in a list of {b} numbers"),
                ));
            }
            let data: Vec<i64> = self.c.array(at, b, int, what)?;
            self.c.skip_metadata(1);
            let na = usize::try_from(a).unwrap_or(usize::MAX);
            let mut offsets = Vec::with_capacity(na.saturating_add(1));
            offsets.push(0u32);
            let mut conn = Vec::with_capacity(data.len().saturating_sub(na));
            let mut i = 0usize;
            for cell in 0..na {
                let ends = || {
                    self.c.err(
                        at,
                        format!("{what} {a} {b}: the list ends inside cell {cell}"),
                    )
                };
                let k = *data.get(i).ok_or_else(ends)?;
                let k = usize::try_from(k).map_err(|_| {
                    self.c
                        .err(at, format!("{what}: cell {cell} has {k} points"))
                })?;
                let ids = i
                    .checked_add(1)
                    .and_then(|s| Some((s, s.checked_add(k)?)))
                    .and_then(|(s, e)| data.get(s..e))
                    .ok_or_else(ends)?;
                for &v in ids {
                    conn.push(self.point_id(at, what, cell, v)?);
                }
                i += 1 + k;
                offsets.push(self.offset(conn.len())?);
            }
            if i != data.len() {
                return Err(self.c.err(
                    at,
                    format!("{what} {a} {b}: the {a} cells use {i} numbers, not {b}"),
                ));
            }
            return Ok(CellBlock {
                offsets,
                connectivity: conn,
                at,
            });
        }
        let (oat, _) = self.c.word("OFFSETS")?;
        let dt = self.dtype()?;
        self.c.end_header();
        let offs: Vec<i64> = self.c.array(oat, a, dt, "OFFSETS")?;
        self.c.skip_metadata(1);
        let (cat, kw) = self.c.word("CONNECTIVITY")?;
        if !kw.eq_ignore_ascii_case(b"CONNECTIVITY") {
            return Err(self.c.err(
                cat,
                format!("expected CONNECTIVITY after OFFSETS, found '{}'", show(kw)),
            ));
        }
        let dt = self.dtype()?;
        self.c.end_header();
        let data: Vec<i64> = self.c.array(cat, b, dt, "CONNECTIVITY")?;
        self.c.skip_metadata(1);
        let mut offsets = Vec::with_capacity(offs.len().max(1));
        offsets.push(0u32);
        if offs.is_empty() && !data.is_empty() {
            return Err(self
                .c
                .err(oat, "OFFSETS: no offsets for a non-empty CONNECTIVITY"));
        }
        if offs.first().is_some_and(|&o| o != 0) {
            return Err(self.c.err(oat, "OFFSETS must start at 0"));
        }
        let mut prev = 0i64;
        for (i, &o) in offs.iter().enumerate().skip(1) {
            if o < prev || o > b as i64 {
                return Err(self.c.err(
                    oat,
                    format!(
                        "OFFSETS: offset {i} is {o}, after {prev}, with {b} connectivity entries"
                    ),
                ));
            }
            prev = o;
            offsets.push(self.offset(o as usize)?);
        }
        // Also with a single offset (no cells): connectivity entries after the last offset
        // belong to no cell, and a tetrahedral mesh would read them as tetrahedra.
        if !offs.is_empty() && prev != b as i64 {
            return Err(self.c.err(
                oat,
                format!("OFFSETS: the last offset is {prev}, but CONNECTIVITY has {b} entries"),
            ));
        }
        let mut conn = Vec::with_capacity(data.len());
        let mut cell = 0usize;
        for (j, &v) in data.iter().enumerate() {
            while offsets.get(cell + 1).is_some_and(|&e| e as usize <= j) {
                cell += 1;
            }
            conn.push(self.point_id(cat, "CONNECTIVITY", cell, v)?);
        }
        Ok(CellBlock {
            offsets,
            connectivity: conn,
            at,
        })
    }

    fn point_id(&self, at: usize, what: &str, cell: usize, v: i64) -> Result<u32, ImportError> {
        u32::try_from(v).map_err(|_| {
            self.c
                .err(at, format!("{what}: cell {cell} refers to point {v}"))
        })
    }

    fn offset(&self, n: usize) -> Result<u32, ImportError> {
        u32::try_from(n).map_err(|_| {
            mesh_err(
                self.path,
                MeshError::TooLarge {
                    what: "connectivity entries",
                    count: n as u64,
                    max: u64::from(u32::MAX),
                },
            )
        })
    }

    fn read_cell_types(&mut self, at: usize) -> Result<(), ImportError> {
        if self.types.is_some() {
            return Err(self.c.err(at, "a second CELL_TYPES block"));
        }
        let (_, n) = self.c.count("a cell count")?;
        self.c.end_header();
        let int = if self.c.binary {
            DType::I32
        } else {
            DType::I64
        };
        let codes: Vec<i64> = self.c.array(at, n, int, "CELL_TYPES")?;
        self.c.skip_metadata(1);
        let mut types = Vec::with_capacity(codes.len());
        for (i, &code) in codes.iter().enumerate() {
            let t = u8::try_from(code).ok().and_then(CellType::from_vtk);
            match t {
                Some(t) => types.push(t),
                None if (0..=100).contains(&code) => {
                    return Err(self.c.unsupported(
                        at,
                        format!(
                        "CELL_TYPES: cell {i} has VTK cell type {code}, which tetvis does not read"
                    ),
                    ))
                }
                None => {
                    return Err(self.c.err(
                        at,
                        format!(
                        "CELL_TYPES: cell {i} has type code {code}, which is not a VTK cell type"
                    ),
                    ))
                }
            }
        }
        let t = (types, at);
        if let Some(b) = &self.cells {
            self.check_types_match(b, Some(&t))?;
        }
        self.types = Some(t);
        Ok(())
    }

    /// Checks that `CELLS` and `CELL_TYPES` agree: same count, vertex counts the types allow.
    fn check_types_match(
        &self,
        b: &CellBlock,
        types: Option<&(Vec<CellType>, usize)>,
    ) -> Result<(), ImportError> {
        let Some((types, tat)) = types else {
            return Ok(());
        };
        if types.len() != b.num_cells() {
            return Err(self.c.err(
                *tat,
                format!(
                    "CELL_TYPES has {} cells, CELLS has {}",
                    types.len(),
                    b.num_cells()
                ),
            ));
        }
        for (i, &t) in types.iter().enumerate() {
            let k = b.cell(i).len();
            if !t.accepts(k) {
                return Err(self
                    .c
                    .err(*tat, format!("cell {i} is a {t} but has {k} points")));
            }
        }
        Ok(())
    }

    fn grid_dims(&self, at: usize, what: &str) -> Result<[usize; 3], ImportError> {
        self.dims
            .map(|d| d.0)
            .ok_or_else(|| self.c.err(at, format!("{what} before DIMENSIONS")))
    }

    fn num_points(&self, at: usize) -> Result<usize, ImportError> {
        match self.kind {
            Kind::StructuredPoints | Kind::Rectilinear | Kind::StructuredGrid => {
                Ok(self.grid_dims(at, "POINT_DATA")?.iter().product())
            }
            Kind::Unstructured | Kind::PolyData => {
                Ok(self.points.as_ref().map_or(0, |p| p.0.len()))
            }
        }
    }

    fn num_cells(&self, at: usize) -> Result<usize, ImportError> {
        match self.kind {
            Kind::StructuredPoints | Kind::Rectilinear | Kind::StructuredGrid => {
                let d = self.grid_dims(at, "CELL_DATA")?;
                if d.iter().all(|&n| n <= 1) {
                    Ok(0)
                } else {
                    Ok(d.iter().map(|&n| n.saturating_sub(1).max(1)).product())
                }
            }
            Kind::Unstructured => Ok(match (&self.types, &self.cells) {
                (Some(t), _) => t.0.len(),
                (None, Some(c)) => c.num_cells(),
                (None, None) => 0,
            }),
            Kind::PolyData => Ok(self.poly.iter().flatten().map(CellBlock::num_cells).sum()),
        }
    }

    /// A data attribute after `POINT_DATA` / `CELL_DATA`.
    fn attribute(&mut self, at: usize, kw: &str) -> Result<(), ImportError> {
        let Some((assoc, n)) = self.assoc else {
            return Err(self.c.err(
                at,
                format!("{kw} outside a POINT_DATA or CELL_DATA section"),
            ));
        };
        let (_, name) = self.c.word("an attribute name")?;
        let name = decode_name(name);
        match kw {
            "SCALARS" => {
                let dt = self.dtype()?;
                let rest = self.c.rest_of_line();
                let ncomp = match rest.first() {
                    None => 1,
                    Some(w) => std::str::from_utf8(w)
                        .ok()
                        .and_then(|s| s.parse::<u64>().ok())
                        .filter(|&k| k >= 1)
                        .ok_or_else(|| {
                            self.c.err(
                                at,
                                format!("SCALARS {name}: bad component count '{}'", show(w)),
                            )
                        })?,
                };
                let has_table = if self.c.binary {
                    self.c.at_keyword("LOOKUP_TABLE")
                } else {
                    self.c
                        .peek_word()
                        .is_some_and(|w| w.eq_ignore_ascii_case(b"LOOKUP_TABLE"))
                };
                if has_table {
                    let _ = self.c.word("LOOKUP_TABLE")?;
                    let _ = self.c.word("a lookup table name")?;
                    self.c.end_header();
                }
                self.data_array(at, name, ncomp, n, dt, assoc)
            }
            "COLOR_SCALARS" => {
                let (_, k) = self.c.count("a colour component count")?;
                self.c.end_header();
                let count = self.tuples(at, n, k)?;
                let mut v: Vec<f32> = if self.c.binary {
                    self.c.array(at, count, DType::U8, "COLOR_SCALARS")?
                } else {
                    self.c.array(at, count, DType::F32, "COLOR_SCALARS")?
                };
                if self.c.binary {
                    for x in &mut v {
                        *x /= 255.0;
                    }
                }
                self.c.skip_metadata(k as usize);
                self.insert(assoc, &name, k, v)
            }
            "LOOKUP_TABLE" => {
                // A colour table: four values per entry (unsigned chars in binary); unused.
                let (_, size) = self.c.count("a lookup table size")?;
                self.c.end_header();
                let count = self.tuples(at, usize::try_from(size).unwrap_or(usize::MAX), 4)?;
                let dt = if self.c.binary { DType::U8 } else { DType::F32 };
                self.c.skip_values(at, count, dt, "LOOKUP_TABLE")
            }
            "TEXTURE_COORDINATES" => {
                let (_, dim) = self.c.count("a texture dimension")?;
                let dt = self.dtype()?;
                self.c.end_header();
                self.data_array(at, name, dim, n, dt, assoc)
            }
            _ => {
                let ncomp = match kw {
                    "VECTORS" | "NORMALS" | "HIGHER_ORDER_DEGREES" => 3,
                    "TENSORS" => 9,
                    "TENSORS6" => 6,
                    _ => 1,
                };
                let dt = self.dtype()?;
                self.c.end_header();
                self.data_array(at, name, ncomp, n, dt, assoc)
            }
        }
    }

    /// `tuples × components`, checked.
    fn tuples(&self, at: usize, n: usize, k: u64) -> Result<u64, ImportError> {
        (n as u64).checked_mul(k).ok_or_else(|| {
            self.c
                .err(at, format!("{n} tuples of {k} values: too many"))
        })
    }

    /// Reads `n` tuples of `ncomp` values and keeps them as a field (strings are skipped).
    fn data_array(
        &mut self,
        at: usize,
        name: String,
        ncomp: u64,
        n: usize,
        dt: DType,
        assoc: Association,
    ) -> Result<(), ImportError> {
        let count = self.tuples(at, n, ncomp)?;
        if dt == DType::Str {
            self.c.skip_values(at, count, dt, &name)?;
            self.c.skip_metadata(ncomp as usize);
            return Ok(());
        }
        let v: Vec<f32> = self.c.array(at, count, dt, &name)?;
        self.c.skip_metadata(ncomp as usize);
        self.insert(assoc, &name, ncomp, v)
    }

    fn insert(
        &mut self,
        assoc: Association,
        name: &str,
        ncomp: u64,
        values: Vec<f32>,
    ) -> Result<(), ImportError> {
        self.last_components = ncomp as usize;
        let f = Field::new(name, ncomp as usize, values).map_err(|e| mesh_err(self.path, e))?;
        match assoc {
            Association::Point => self.point_data.push(f),
            Association::Cell => self.cell_data.push(f),
        }
        Ok(())
    }

    /// `FIELD name k` and its arrays; kept when inside an attribute section, else skipped.
    fn read_field(&mut self, target: Option<(Association, usize)>) -> Result<(), ImportError> {
        let _ = self.c.word("a field name")?;
        let (_, k) = self.c.count("an array count")?;
        for _ in 0..k {
            let (aat, aname) = self.c.word("a field array name")?;
            if aname.eq_ignore_ascii_case(b"NULL_ARRAY") {
                continue;
            }
            let name = decode_name(aname);
            let (_, ncomp) = self.c.count("a component count")?;
            let (_, ntuples) = self.c.count("a tuple count")?;
            let dt = self.dtype()?;
            self.c.end_header();
            let count = ncomp.checked_mul(ntuples).ok_or_else(|| {
                self.c.err(
                    aat,
                    format!("array '{name}': {ncomp} × {ntuples} values: too many"),
                )
            })?;
            match target {
                Some((assoc, n)) if dt != DType::Str => {
                    if ntuples != n as u64 {
                        return Err(self.c.err(
                            aat,
                            format!(
                                "array '{name}' has {ntuples} tuples, but the {} data has {n}",
                                assoc.as_str()
                            ),
                        ));
                    }
                    if ncomp == 0 {
                        return Err(self.c.err(aat, format!("array '{name}' has 0 components")));
                    }
                    let v: Vec<f32> = self.c.array(aat, count, dt, &name)?;
                    self.c.skip_metadata(ncomp as usize);
                    self.insert(assoc, &name, ncomp, v)?;
                }
                _ => {
                    self.c.skip_values(aat, count, dt, &name)?;
                    self.c.skip_metadata(ncomp as usize);
                }
            }
        }
        Ok(())
    }

    fn finish(mut self) -> Result<Dataset, ImportError> {
        let path = self.path;
        let me = |e| mesh_err(path, e);
        match self.kind {
            Kind::Unstructured => {
                let mut m = MixedMesh::new();
                if let Some((p, _)) = self.points.take() {
                    m.points = p;
                }
                match (self.cells.take(), self.types.take()) {
                    (Some(b), Some((t, _))) => {
                        self.check_ids(&b, m.points.len())?;
                        m.types = t;
                        m.offsets = b.offsets;
                        m.connectivity = b.connectivity;
                    }
                    (Some(b), None) if b.num_cells() > 0 => {
                        return Err(self.c.err(b.at, "CELLS without CELL_TYPES"));
                    }
                    (None, Some((t, at))) if !t.is_empty() => {
                        return Err(self.c.err(at, "CELL_TYPES without CELLS"));
                    }
                    _ => {}
                }
                m.point_data = fields(std::mem::take(&mut self.point_data));
                m.cell_data = fields(std::mem::take(&mut self.cell_data));
                m.check().map_err(me)?;
                Ok(Dataset::Unstructured(m))
            }
            Kind::PolyData => {
                let mut m = MixedMesh::new();
                if let Some((p, _)) = self.points.take() {
                    m.points = p;
                }
                for (slot, block) in self.poly.iter().enumerate() {
                    let Some(b) = block else { continue };
                    self.check_ids(b, m.points.len())?;
                    for i in 0..b.num_cells() {
                        let v = b.cell(i);
                        let t = match (slot, v.len()) {
                            (0, 1) => Some(CellType::Vertex),
                            (0, k) if k > 1 => Some(CellType::PolyVertex),
                            (1, 2) => Some(CellType::Line),
                            (1, k) if k > 2 => Some(CellType::PolyLine),
                            (2, 3) => Some(CellType::Triangle),
                            (2, 4) => Some(CellType::Quad),
                            (2, k) if k > 4 => Some(CellType::Polygon),
                            (3, k) if k >= 3 => Some(CellType::TriangleStrip),
                            _ => None,
                        };
                        let t = t.ok_or_else(|| {
                            self.c.err(
                                b.at,
                                format!(
                                    "{}: cell {i} has {} points",
                                    POLY_KEYWORDS.get(slot).copied().unwrap_or("cells"),
                                    v.len()
                                ),
                            )
                        })?;
                        m.push_cell(t, v).map_err(me)?;
                    }
                }
                m.point_data = fields(std::mem::take(&mut self.point_data));
                m.cell_data = fields(std::mem::take(&mut self.cell_data));
                m.check().map_err(me)?;
                Ok(Dataset::Unstructured(m))
            }
            Kind::StructuredPoints | Kind::StructuredGrid | Kind::Rectilinear => {
                let (dims, dat) = self
                    .dims
                    .ok_or_else(|| self.c.err(self.c.pos(), "the grid has no DIMENSIONS"))?;
                let n: usize = dims.iter().product();
                let geometry = match self.kind {
                    Kind::StructuredPoints => GridGeometry::Uniform {
                        origin: self.origin,
                        spacing: self.spacing,
                    },
                    Kind::StructuredGrid => {
                        let (points, pat) = self
                            .points
                            .take()
                            .ok_or_else(|| self.c.err(dat, "STRUCTURED_GRID without POINTS"))?;
                        if points.len() != n {
                            return Err(self.c.err(
                                pat,
                                format!(
                                    "POINTS has {} points, DIMENSIONS {dims:?} need {n}",
                                    points.len()
                                ),
                            ));
                        }
                        GridGeometry::Curvilinear { points }
                    }
                    _ => {
                        let mut axes: [Vec<f64>; 3] = [Vec::new(), Vec::new(), Vec::new()];
                        for (i, (slot, axis)) in std::mem::take(&mut self.coords)
                            .into_iter()
                            .zip(&mut axes)
                            .enumerate()
                        {
                            let name = ["X", "Y", "Z"].get(i).copied().unwrap_or("X");
                            let (v, cat) = slot.ok_or_else(|| {
                                self.c.err(
                                    dat,
                                    format!("RECTILINEAR_GRID without {name}_COORDINATES"),
                                )
                            })?;
                            let want = dims.get(i).copied().unwrap_or(0);
                            if v.len() != want {
                                return Err(self.c.err(
                                    cat,
                                    format!(
                                        "{name}_COORDINATES has {} values, DIMENSIONS say {want}",
                                        v.len()
                                    ),
                                ));
                            }
                            *axis = v;
                        }
                        let [x, y, z] = axes;
                        GridGeometry::Rectilinear { x, y, z }
                    }
                };
                // Uniform and rectilinear grids cost the file a few numbers whatever their
                // size; only data ties their point count to the file's bytes. Without any,
                // a few dozen bytes could ask for billions of points and tetrahedra.
                let implicit = matches!(self.kind, Kind::StructuredPoints | Kind::Rectilinear);
                if implicit
                    && self.point_data.is_empty()
                    && self.cell_data.is_empty()
                    && n > MAX_POINTS_WITHOUT_DATA
                {
                    return Err(self.c.unsupported(
                        dat,
                        format!(
                            "DIMENSIONS {dims:?}: {n} points and no point or cell data (a {} \
                             without data may have at most {MAX_POINTS_WITHOUT_DATA} points)",
                            kind_name(self.kind)
                        ),
                    ));
                }
                let mut g = Grid::new(dims, geometry).map_err(me)?;
                let mut point_data = std::mem::take(&mut self.point_data);
                g.visible = crate::io::vti::take_ghost(&mut point_data);
                g.point_data = fields(point_data);
                g.cell_data = fields(std::mem::take(&mut self.cell_data));
                g.point_data.check_len(g.num_points()).map_err(me)?;
                g.cell_data.check_len(g.num_cells()).map_err(me)?;
                Ok(Dataset::Grid(g))
            }
        }
    }

    /// Checks that every point id of a cell block names a point.
    fn check_ids(&self, b: &CellBlock, num_points: usize) -> Result<(), ImportError> {
        if let Some(pos) = b
            .connectivity
            .iter()
            .position(|&p| p as usize >= num_points)
        {
            let cell = b
                .offsets
                .partition_point(|&o| o as usize <= pos)
                .saturating_sub(1);
            let p = b.connectivity.get(pos).copied().unwrap_or(0);
            return Err(self.c.err(
                b.at,
                format!("cell {cell} refers to point {p}, but there are {num_points} points"),
            ));
        }
        Ok(())
    }
}

const fn kind_name(k: Kind) -> &'static str {
    match k {
        Kind::Unstructured => "UNSTRUCTURED_GRID",
        Kind::StructuredPoints => "STRUCTURED_POINTS",
        Kind::StructuredGrid => "STRUCTURED_GRID",
        Kind::Rectilinear => "RECTILINEAR_GRID",
        Kind::PolyData => "POLYDATA",
    }
}
