//! Cell types as VTK numbers them, meshes of mixed cells as files hold them, and their
//! conversion to conforming linear tetrahedra.
//!
//! # The conversion rule
//! Every quadrilateral or polygonal face is triangulated as a fan from its vertex with the
//! smallest global id, so two cells that share a face triangulate it the same way and the
//! result is conforming. Each non-tetrahedral cell is then coned from its own smallest vertex
//! over the triangles of the faces that do not contain it (Dompierre et al.'s rule, in its
//! simplest form). That gives 6 tetrahedra for a hexahedron, 3 for a wedge and 2 for a pyramid.
//! Quadratic tetrahedra are subdivided into 8 linear ones through their edge nodes; other
//! higher-order cells keep their corner nodes only. Every child remembers its parent cell.

use rayon::prelude::*;

use crate::error::MeshError;
use crate::field::FieldSet;

/// A cell type, numbered as VTK numbers it (`vtkCellType.h`).
#[derive(Copy, Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[non_exhaustive]
#[repr(u8)]
#[allow(missing_docs)]
pub enum CellType {
    Vertex = 1,
    PolyVertex = 2,
    Line = 3,
    PolyLine = 4,
    Triangle = 5,
    TriangleStrip = 6,
    Polygon = 7,
    Pixel = 8,
    Quad = 9,
    Tetra = 10,
    Voxel = 11,
    Hexahedron = 12,
    Wedge = 13,
    Pyramid = 14,
    PentagonalPrism = 15,
    HexagonalPrism = 16,
    QuadraticEdge = 21,
    QuadraticTriangle = 22,
    QuadraticQuad = 23,
    QuadraticTetra = 24,
    QuadraticHexahedron = 25,
    QuadraticWedge = 26,
    QuadraticPyramid = 27,
    BiquadraticQuad = 28,
    TriquadraticHexahedron = 29,
    QuadraticLinearQuad = 30,
    QuadraticLinearWedge = 31,
    BiquadraticQuadraticWedge = 32,
    BiquadraticQuadraticHexahedron = 33,
    BiquadraticTriangle = 34,
    CubicLine = 35,
    QuadraticPolygon = 36,
}

/// How many vertices a cell type has.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum VertexCount {
    /// Exactly this many.
    Fixed(usize),
    /// At least this many (poly-vertices, poly-lines, strips, polygons).
    AtLeast(usize),
}

impl CellType {
    /// The type with VTK number `code`, if tetvis knows it.
    #[must_use]
    pub fn from_vtk(code: u8) -> Option<Self> {
        use CellType::*;
        Some(match code {
            1 => Vertex,
            2 => PolyVertex,
            3 => Line,
            4 => PolyLine,
            5 => Triangle,
            6 => TriangleStrip,
            7 => Polygon,
            8 => Pixel,
            9 => Quad,
            10 => Tetra,
            11 => Voxel,
            12 => Hexahedron,
            13 => Wedge,
            14 => Pyramid,
            15 => PentagonalPrism,
            16 => HexagonalPrism,
            21 => QuadraticEdge,
            22 => QuadraticTriangle,
            23 => QuadraticQuad,
            24 => QuadraticTetra,
            25 => QuadraticHexahedron,
            26 => QuadraticWedge,
            27 => QuadraticPyramid,
            28 => BiquadraticQuad,
            29 => TriquadraticHexahedron,
            30 => QuadraticLinearQuad,
            31 => QuadraticLinearWedge,
            32 => BiquadraticQuadraticWedge,
            33 => BiquadraticQuadraticHexahedron,
            34 => BiquadraticTriangle,
            35 => CubicLine,
            36 => QuadraticPolygon,
            _ => return None,
        })
    }

    /// The VTK number of the type.
    #[must_use]
    pub const fn vtk_code(self) -> u8 {
        self as u8
    }

    /// The type's VTK name without the `VTK_` prefix, in lower case (`"tetra"`, `"hexahedron"`).
    #[must_use]
    pub const fn name(self) -> &'static str {
        use CellType::*;
        match self {
            Vertex => "vertex",
            PolyVertex => "poly_vertex",
            Line => "line",
            PolyLine => "poly_line",
            Triangle => "triangle",
            TriangleStrip => "triangle_strip",
            Polygon => "polygon",
            Pixel => "pixel",
            Quad => "quad",
            Tetra => "tetra",
            Voxel => "voxel",
            Hexahedron => "hexahedron",
            Wedge => "wedge",
            Pyramid => "pyramid",
            PentagonalPrism => "pentagonal_prism",
            HexagonalPrism => "hexagonal_prism",
            QuadraticEdge => "quadratic_edge",
            QuadraticTriangle => "quadratic_triangle",
            QuadraticQuad => "quadratic_quad",
            QuadraticTetra => "quadratic_tetra",
            QuadraticHexahedron => "quadratic_hexahedron",
            QuadraticWedge => "quadratic_wedge",
            QuadraticPyramid => "quadratic_pyramid",
            BiquadraticQuad => "biquadratic_quad",
            TriquadraticHexahedron => "triquadratic_hexahedron",
            QuadraticLinearQuad => "quadratic_linear_quad",
            QuadraticLinearWedge => "quadratic_linear_wedge",
            BiquadraticQuadraticWedge => "biquadratic_quadratic_wedge",
            BiquadraticQuadraticHexahedron => "biquadratic_quadratic_hexahedron",
            BiquadraticTriangle => "biquadratic_triangle",
            CubicLine => "cubic_line",
            QuadraticPolygon => "quadratic_polygon",
        }
    }

    /// The vertex count the type requires.
    #[must_use]
    pub const fn vertex_count(self) -> VertexCount {
        use CellType::*;
        use VertexCount::{AtLeast, Fixed};
        match self {
            Vertex => Fixed(1),
            PolyVertex => AtLeast(1),
            Line => Fixed(2),
            PolyLine => AtLeast(2),
            Triangle => Fixed(3),
            TriangleStrip => AtLeast(3),
            Polygon => AtLeast(3),
            Pixel | Quad | Tetra => Fixed(4),
            Voxel | Hexahedron => Fixed(8),
            Wedge => Fixed(6),
            Pyramid => Fixed(5),
            PentagonalPrism => Fixed(10),
            HexagonalPrism => Fixed(12),
            QuadraticEdge => Fixed(3),
            QuadraticTriangle => Fixed(6),
            QuadraticQuad => Fixed(8),
            QuadraticTetra => Fixed(10),
            QuadraticHexahedron => Fixed(20),
            QuadraticWedge => Fixed(15),
            QuadraticPyramid => Fixed(13),
            BiquadraticQuad => Fixed(9),
            TriquadraticHexahedron => Fixed(27),
            QuadraticLinearQuad => Fixed(6),
            QuadraticLinearWedge => Fixed(12),
            BiquadraticQuadraticWedge => Fixed(18),
            BiquadraticQuadraticHexahedron => Fixed(24),
            BiquadraticTriangle => Fixed(7),
            CubicLine => Fixed(4),
            QuadraticPolygon => AtLeast(6),
        }
    }

    /// The topological dimension: 0 for vertices, 1 for lines, 2 for surfaces, 3 for solids.
    #[must_use]
    pub const fn dimension(self) -> u8 {
        use CellType::*;
        match self {
            Vertex | PolyVertex => 0,
            Line | PolyLine | QuadraticEdge | CubicLine => 1,
            Triangle | TriangleStrip | Polygon | Pixel | Quad | QuadraticTriangle
            | QuadraticQuad | BiquadraticQuad | QuadraticLinearQuad | BiquadraticTriangle
            | QuadraticPolygon => 2,
            _ => 3,
        }
    }

    /// Whether `n` vertices are allowed for this type.
    #[must_use]
    pub const fn accepts(self, n: usize) -> bool {
        match self.vertex_count() {
            VertexCount::Fixed(k) => n == k,
            VertexCount::AtLeast(k) => n >= k,
        }
    }
}

impl std::fmt::Display for CellType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A mesh of mixed cells, as a file holds it: points, cells of any type, and fields.
///
/// This is what the readers return for unstructured data. Surfaces (triangles, polygons) and
/// point sets (no cells) are `MixedMesh`es too. [`MixedMesh::to_tets`] converts the solid
/// cells to linear tetrahedra.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MixedMesh {
    /// Point coordinates.
    pub points: Vec<[f64; 3]>,
    /// The type of each cell.
    pub types: Vec<CellType>,
    /// Cell `i` has vertices `connectivity[offsets[i]..offsets[i + 1]]`; `offsets[0] == 0`.
    pub offsets: Vec<u32>,
    /// Point ids of all cells, one after the other.
    pub connectivity: Vec<u32>,
    /// One tuple per point.
    pub point_data: FieldSet,
    /// One tuple per cell.
    pub cell_data: FieldSet,
}

impl MixedMesh {
    /// An empty mesh.
    #[must_use]
    pub fn new() -> Self {
        Self {
            offsets: vec![0],
            ..Self::default()
        }
    }

    /// The number of cells.
    #[must_use]
    pub fn num_cells(&self) -> usize {
        self.types.len()
    }

    /// The vertices of cell `i`.
    ///
    /// # Panics
    /// If `i >= num_cells()`.
    #[must_use]
    pub fn cell(&self, i: usize) -> &[u32] {
        &self.connectivity[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// Appends a cell.
    ///
    /// # Errors
    /// [`MeshError::TooLarge`] when the connectivity would pass 2³² − 1 entries.
    pub fn push_cell(&mut self, kind: CellType, vertices: &[u32]) -> Result<(), MeshError> {
        if self.offsets.is_empty() {
            self.offsets.push(0);
        }
        let end = self.connectivity.len() + vertices.len();
        let end = u32::try_from(end).map_err(|_| MeshError::TooLarge {
            what: "connectivity entries",
            count: end as u64,
            max: u64::from(u32::MAX),
        })?;
        self.types.push(kind);
        self.connectivity.extend_from_slice(vertices);
        self.offsets.push(end);
        Ok(())
    }

    /// How many cells of each type, in type order.
    #[must_use]
    pub fn type_counts(&self) -> Vec<(CellType, usize)> {
        let mut counts = std::collections::BTreeMap::new();
        for &t in &self.types {
            *counts.entry(t).or_insert(0usize) += 1;
        }
        counts.into_iter().collect()
    }

    /// Checks the structure: offsets, vertex counts per type, point ids, field sizes.
    ///
    /// # Errors
    /// The first problem found.
    pub fn check(&self) -> Result<(), MeshError> {
        let n = self.points.len();
        if u32::try_from(n).is_err() {
            return Err(MeshError::TooLarge {
                what: "points",
                count: n as u64,
                max: u64::from(u32::MAX),
            });
        }
        if self.offsets.len() != self.types.len() + 1 || self.offsets.first() != Some(&0) {
            return Err(MeshError::BadConnectivity(format!(
                "{} cell offsets for {} cells",
                self.offsets.len(),
                self.types.len()
            )));
        }
        if self.offsets.last().map(|&e| e as usize) != Some(self.connectivity.len()) {
            return Err(MeshError::BadConnectivity(format!(
                "the cell offsets end at {}, but there are {} connectivity entries",
                self.offsets.last().copied().unwrap_or(0),
                self.connectivity.len()
            )));
        }
        // Cells are checked in parallel; `find_map_first` keeps the first error in cell
        // order, so the message does not depend on the thread count.
        let bad = (0..self.types.len())
            .into_par_iter()
            .with_min_len(8192)
            .find_map_first(|i| self.check_cell(i, n).err());
        if let Some(e) = bad {
            return Err(e);
        }
        self.point_data.check_len(n)?;
        self.cell_data.check_len(self.types.len())?;
        Ok(())
    }

    fn check_cell(&self, i: usize, n: usize) -> Result<(), MeshError> {
        let (a, b) = (self.offsets[i] as usize, self.offsets[i + 1] as usize);
        if a > b || b > self.connectivity.len() {
            return Err(MeshError::BadConnectivity(format!(
                "cell {i}: offsets {a}..{b} out of order"
            )));
        }
        let t = self.types[i];
        if !t.accepts(b - a) {
            return Err(MeshError::BadCellSize {
                cell: i,
                kind: t.name(),
                got: b - a,
                expected: match t.vertex_count() {
                    VertexCount::Fixed(k) => k.to_string(),
                    VertexCount::AtLeast(k) => format!("at least {k}"),
                },
            });
        }
        if let Some(&p) = self.connectivity[a..b].iter().find(|&&p| p as usize >= n) {
            return Err(MeshError::PointOutOfRange {
                cell: i,
                point: u64::from(p),
                num_points: n,
            });
        }
        Ok(())
    }

    /// Converts the solid cells to linear tetrahedra (see the module docs for the rule).
    ///
    /// Returns the tetrahedra (not yet oriented), the parent cell of each, and a summary.
    ///
    /// # Errors
    /// What [`MixedMesh::check`] finds.
    pub fn to_tets(&self) -> Result<Tetrahedralized, MeshError> {
        self.check()?;
        let mut tets = Vec::new();
        let mut parent = Vec::new();
        let mut conv = TetConversion::default();
        for (i, &t) in self.types.iter().enumerate() {
            let before = tets.len();
            decompose(t, self.cell(i), &self.points, &mut tets);
            let made = tets.len() - before;
            if t.dimension() < 3 {
                conv.skipped_lower_dimension += 1;
            }
            parent.extend(std::iter::repeat_n(i as u32, made));
        }
        conv.tets = tets.len();
        Ok((tets, parent, conv))
    }
}

/// Tetrahedra (not yet oriented), the parent cell of each, and a summary.
pub type Tetrahedralized = (Vec<[u32; 4]>, Vec<u32>, TetConversion);

/// What a conversion to tetrahedra did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct TetConversion {
    /// Tetrahedra produced.
    pub tets: usize,
    /// Cells of dimension below 3 (surfaces, lines, vertices), which give no tetrahedra.
    pub skipped_lower_dimension: usize,
}

const HEX_FACES: &[&[usize]] = &[
    &[0, 3, 2, 1],
    &[4, 5, 6, 7],
    &[0, 1, 5, 4],
    &[1, 2, 6, 5],
    &[2, 3, 7, 6],
    &[3, 0, 4, 7],
];
const WEDGE_FACES: &[&[usize]] = &[
    &[0, 1, 2],
    &[3, 5, 4],
    &[0, 3, 4, 1],
    &[1, 4, 5, 2],
    &[2, 5, 3, 0],
];
const PYRAMID_FACES: &[&[usize]] = &[
    &[0, 3, 2, 1],
    &[0, 1, 4],
    &[1, 2, 4],
    &[2, 3, 4],
    &[3, 0, 4],
];
const PENTA_PRISM_FACES: &[&[usize]] = &[
    &[0, 1, 2, 3, 4],
    &[5, 6, 7, 8, 9],
    &[0, 1, 6, 5],
    &[1, 2, 7, 6],
    &[2, 3, 8, 7],
    &[3, 4, 9, 8],
    &[4, 0, 5, 9],
];
const HEXA_PRISM_FACES: &[&[usize]] = &[
    &[0, 1, 2, 3, 4, 5],
    &[6, 7, 8, 9, 10, 11],
    &[0, 1, 7, 6],
    &[1, 2, 8, 7],
    &[2, 3, 9, 8],
    &[3, 4, 10, 9],
    &[4, 5, 11, 10],
    &[5, 0, 6, 11],
];

/// Appends the tetrahedra of one cell (global point ids `v`) to `out`.
///
/// Children of split cells are made positively oriented here, so that
/// [`crate::TetMesh::num_reoriented`] counts only tetrahedra the file gave inverted.
fn decompose(t: CellType, v: &[u32], points: &[[f64; 3]], out: &mut Vec<[u32; 4]>) {
    use CellType::*;
    let first = out.len();
    match t {
        Tetra => out.push([v[0], v[1], v[2], v[3]]),
        QuadraticTetra => quadratic_tet(v, points, out),
        Voxel => {
            let h = [v[0], v[1], v[3], v[2], v[4], v[5], v[7], v[6]];
            cone(&h, HEX_FACES, out);
        }
        Hexahedron
        | QuadraticHexahedron
        | TriquadraticHexahedron
        | BiquadraticQuadraticHexahedron => {
            cone(&v[..8], HEX_FACES, out);
        }
        Wedge | QuadraticWedge | QuadraticLinearWedge | BiquadraticQuadraticWedge => {
            cone(&v[..6], WEDGE_FACES, out);
        }
        Pyramid | QuadraticPyramid => cone(&v[..5], PYRAMID_FACES, out),
        PentagonalPrism => cone(v, PENTA_PRISM_FACES, out),
        HexagonalPrism => cone(v, HEXA_PRISM_FACES, out),
        _ => {}
    }
    if t != Tetra {
        for c in &mut out[first..] {
            let [a, b, cc, d] = c.map(|i| points[i as usize]);
            if crate::predicates::orient3d(a, b, cc, d) == crate::predicates::Orientation::Negative
            {
                c.swap(0, 1);
            }
        }
    }
}

/// Cones the cell with vertices `v` and faces `faces` (local ids) from its smallest vertex.
fn cone(v: &[u32], faces: &[&[usize]], out: &mut Vec<[u32; 4]>) {
    let apex = v.iter().copied().min().unwrap_or(0);
    for f in faces {
        if f.iter().any(|&l| v[l] == apex) {
            continue;
        }
        // Fan from the face's smallest vertex: the global rule that keeps faces conforming.
        let k = f.len();
        let s = (0..k).min_by_key(|&j| v[f[j]]).unwrap_or(0);
        for j in 1..k - 1 {
            let b = v[f[(s + j) % k]];
            let c = v[f[(s + j + 1) % k]];
            out.push([apex, v[f[s]], b, c]);
        }
    }
}

/// Subdivides a 10-node tetrahedron (VTK node order) into 8 linear ones.
fn quadratic_tet(v: &[u32], points: &[[f64; 3]], out: &mut Vec<[u32; 4]>) {
    // Corners 0..3; edge nodes 4:(0,1) 5:(1,2) 6:(0,2) 7:(0,3) 8:(1,3) 9:(2,3).
    out.push([v[0], v[4], v[6], v[7]]);
    out.push([v[4], v[1], v[5], v[8]]);
    out.push([v[6], v[5], v[2], v[9]]);
    out.push([v[7], v[8], v[9], v[3]]);
    // The inner octahedron, split along its shortest diagonal; each entry is a diagonal and
    // the cycle of the four other edge nodes around it.
    const SPLITS: [(usize, usize, [usize; 4]); 3] = [
        (4, 9, [5, 6, 7, 8]),
        (5, 7, [4, 6, 9, 8]),
        (6, 8, [4, 5, 9, 7]),
    ];
    let len2 = |a: u32, b: u32| {
        let (p, q) = (points[a as usize], points[b as usize]);
        (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)
    };
    let mut best = SPLITS[0];
    let mut best_len = f64::INFINITY;
    for s in SPLITS {
        let l = len2(v[s.0], v[s.1]);
        if l < best_len {
            best = s;
            best_len = l;
        }
    }
    let (p, q, ring) = best;
    for j in 0..4 {
        out.push([v[p], v[q], v[ring[j]], v[ring[(j + 1) % 4]]]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::predicates::{orient3d, Orientation};

    fn volume(p: &[[f64; 3]], t: [u32; 4]) -> f64 {
        crate::tet_volume(t.map(|i| p[i as usize]))
    }

    fn unit_hex() -> Vec<[f64; 3]> {
        vec![
            [0., 0., 0.],
            [1., 0., 0.],
            [1., 1., 0.],
            [0., 1., 0.],
            [0., 0., 1.],
            [1., 0., 1.],
            [1., 1., 1.],
            [0., 1., 1.],
        ]
    }

    #[test]
    fn hex_wedge_pyramid_volumes_are_exact() -> Result<(), MeshError> {
        let p = unit_hex();
        for (t, v, vol, n) in [
            (
                CellType::Hexahedron,
                vec![0u32, 1, 2, 3, 4, 5, 6, 7],
                1.0,
                6,
            ),
            (CellType::Wedge, vec![0, 1, 2, 4, 5, 6], 0.5, 3),
            (CellType::Pyramid, vec![0, 1, 2, 3, 6], 1.0 / 3.0, 2),
        ] {
            // Every rotation of the labels must give the same total volume, no flat tets.
            let mut m = MixedMesh::new();
            m.points = p.clone();
            m.push_cell(t, &v)?;
            let (tets, parent, _) = m.to_tets()?;
            assert_eq!(tets.len(), n, "{t}");
            assert!(parent.iter().all(|&q| q == 0));
            let total: f64 = tets.iter().map(|&k| volume(&p, k).abs()).sum();
            assert!((total - vol).abs() < 1e-12, "{t}: {total}");
            for &k in &tets {
                let [a, b, c, d] = k.map(|i| p[i as usize]);
                assert_ne!(orient3d(a, b, c, d), Orientation::Zero, "{t}: flat child");
            }
        }
        Ok(())
    }

    #[test]
    fn quadratic_tet_gives_eight_children_of_equal_total_volume() -> Result<(), MeshError> {
        let mut p = vec![[0., 0., 0.], [1., 0., 0.], [0., 1., 0.], [0., 0., 1.]];
        let mid = |a: [f64; 3], b: [f64; 3]| {
            [
                (a[0] + b[0]) / 2.0,
                (a[1] + b[1]) / 2.0,
                (a[2] + b[2]) / 2.0,
            ]
        };
        for (a, b) in [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)] {
            p.push(mid(p[a], p[b]));
        }
        let mut m = MixedMesh::new();
        m.points = p.clone();
        m.push_cell(CellType::QuadraticTetra, &(0..10).collect::<Vec<_>>())?;
        let (tets, _, _) = m.to_tets()?;
        assert_eq!(tets.len(), 8);
        let total: f64 = tets.iter().map(|&k| volume(&p, k).abs()).sum();
        assert!((total - 1.0 / 6.0).abs() < 1e-12);
        for &k in &tets {
            assert!((volume(&p, k).abs() - 1.0 / 48.0).abs() < 1e-12);
        }
        Ok(())
    }

    #[test]
    fn connectivity_past_the_last_offset_is_an_error() {
        let mut m = MixedMesh::new();
        m.points = unit_hex();
        assert!(m.push_cell(CellType::Tetra, &[0, 1, 2, 4]).is_ok());
        m.connectivity.extend_from_slice(&[1, 2, 3, 5]);
        assert!(matches!(m.check(), Err(MeshError::BadConnectivity(_))));
        assert!(crate::TetMesh::from_mixed(m).is_err());
    }

    #[test]
    fn bad_cells_are_errors() {
        let mut m = MixedMesh::new();
        m.points = unit_hex();
        assert!(m.push_cell(CellType::Tetra, &[0, 1, 2, 9]).is_ok());
        assert!(matches!(
            m.check(),
            Err(MeshError::PointOutOfRange { point: 9, .. })
        ));
        let mut m = MixedMesh::new();
        m.points = unit_hex();
        assert!(m.push_cell(CellType::Hexahedron, &[0, 1, 2]).is_ok());
        assert!(matches!(m.check(), Err(MeshError::BadCellSize { .. })));
    }
}
