//! Gmsh `.msh`: reads versions 2.2 and 4.1, ASCII and binary (either endianness); writes 4.1.
//!
//! # What the reader keeps
//! - Nodes, whose tags may be sparse and unordered: they are numbered densely in file order.
//! - Elements of the types below, as VTK cells in VTK node order, in file order (surfaces,
//!   lines and points too). The physical and elementary (geometrical) tag of each element
//!   become the cell fields `gmsh:physical` and `gmsh:geometrical` (meshio's names). In 4.1
//!   files the physical tag is the first physical tag of the element's entity (from
//!   `$Entities`, or `$PartitionedEntities` and then its parent entity); 0 where there is none.
//! - `$NodeData` and `$ElementData` views as point and cell fields, named by their first string
//!   tag, with the component count of their integer tags. Blocks of the same name and time step
//!   are merged (partitioned data); a new time step of a name already seen becomes a field of
//!   its own, `name_1`, `name_2`, … in file order. Values the blocks do not give are NaN.
//! - `$ElementNodeData` is skipped with a warning. `$PhysicalNames`, `$Periodic`,
//!   `$GhostElements`, `$Parametrizations` and unknown sections are skipped.
//!
//! # Element types
//! | gmsh | VTK | gmsh | VTK |
//! |---|---|---|---|
//! | 1 line | line | 11 tet10 | quadratic tetra |
//! | 2 triangle | triangle | 12 hex27 | triquadratic hexahedron |
//! | 3 quad | quad | 13 prism18 | biquadratic-quadratic wedge |
//! | 4 tetrahedron | tetra | 14 pyramid14 | quadratic pyramid (base centre dropped) |
//! | 5 hexahedron | hexahedron | 15 point | vertex |
//! | 6 prism | wedge | 16 quad8 | quadratic quad |
//! | 7 pyramid | pyramid | 17 hex20 | quadratic hexahedron |
//! | 8 line3 | quadratic edge | 18 prism15 | quadratic wedge |
//! | 9 triangle6 | quadratic triangle | 19 pyramid13 | quadratic pyramid |
//! | 10 quad9 | biquadratic quad | 26 line4 | cubic line |
//!
//! The node permutations were derived by matching gmsh's reference-element node coordinates
//! (`gmsh.model.mesh.getElementProperties`) to VTK's (`GetParametricCoords`). Other element
//! types are reported as unsupported.
//!
//! # The writer
//! [`write()`] writes 4.1 (binary unless [`WriteOptions::ascii`]): `$MeshFormat`, one volume
//! entity in `$Entities`, `$Nodes`, `$Elements` (type 4, tags from 1), and one `$NodeData` /
//! `$ElementData` view per field (time 0, step 0). Reading such a file back gives the same
//! points, cells and fields, plus `gmsh:geometrical` (1 everywhere) unless the mesh had a cell
//! field of that name, which then overrides it.
use std::collections::HashMap;
use std::io::Write;
use std::path::Path;

use crate::cells::{CellType, MixedMesh};
use crate::error::ImportError;
use crate::field::Field;
use crate::io::text::{f64_at, i32_at, is_space, parse_f64, show, u64_at, Cursor};
use crate::io::{Dataset, WriteOptions};
use crate::tetmesh::TetMesh;

// ---------------------------------------------------------------------------------------------
// Tags to dense indices.
// ---------------------------------------------------------------------------------------------

const NO_INDEX: u32 = u32::MAX;

/// Maps node or element tags to dense indices: a table when the tags are compact, a hash map
/// when they are sparse.
enum TagMap {
    Dense { min: u64, idx: Vec<u32> },
    Sparse(HashMap<u64, u32>),
}

impl TagMap {
    /// Maps `tags[i]` to `i`; a repeated tag keeps its first index. Returns the map and how
    /// many tags were repeated.
    fn build(tags: &[u64]) -> (Self, usize) {
        let n = tags.len() as u64;
        let (min, max) = tags
            .iter()
            .fold((u64::MAX, 0u64), |(lo, hi), &t| (lo.min(t), hi.max(t)));
        let mut dup = 0;
        if tags.is_empty() {
            return (
                Self::Dense {
                    min: 0,
                    idx: Vec::new(),
                },
                0,
            );
        }
        let span = (max - min).saturating_add(1);
        if span <= n.saturating_mul(4).saturating_add(1024) {
            let mut idx = vec![NO_INDEX; span as usize];
            for (i, &t) in tags.iter().enumerate() {
                if let Some(slot) = idx.get_mut((t - min) as usize) {
                    if *slot == NO_INDEX {
                        *slot = i as u32;
                    } else {
                        dup += 1;
                    }
                }
            }
            (Self::Dense { min, idx }, dup)
        } else {
            let mut map = HashMap::with_capacity(tags.len());
            for (i, &t) in tags.iter().enumerate() {
                match map.entry(t) {
                    std::collections::hash_map::Entry::Occupied(_) => dup += 1,
                    std::collections::hash_map::Entry::Vacant(e) => {
                        e.insert(i as u32);
                    }
                }
            }
            (Self::Sparse(map), dup)
        }
    }

    #[inline]
    fn get(&self, tag: u64) -> Option<u32> {
        match self {
            Self::Dense { min, idx } => {
                let i = tag.checked_sub(*min)?;
                let v = *idx.get(usize::try_from(i).ok()?)?;
                (v != NO_INDEX).then_some(v)
            }
            Self::Sparse(m) => m.get(&tag).copied(),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Element types.
// ---------------------------------------------------------------------------------------------

const ID: [u8; 27] = [
    0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25,
    26,
];
const TET10: [u8; 10] = [0, 1, 2, 3, 4, 5, 6, 7, 9, 8];
const HEX20: [u8; 20] = [
    0, 1, 2, 3, 4, 5, 6, 7, 8, 11, 13, 9, 16, 18, 19, 17, 10, 12, 14, 15,
];
const HEX27: [u8; 27] = [
    0, 1, 2, 3, 4, 5, 6, 7, 8, 11, 13, 9, 16, 18, 19, 17, 10, 12, 14, 15, 22, 23, 21, 24, 20, 25,
    26,
];
const PRISM15: [u8; 15] = [0, 1, 2, 3, 4, 5, 6, 9, 7, 12, 14, 13, 8, 10, 11];
const PRISM18: [u8; 18] = [0, 1, 2, 3, 4, 5, 6, 9, 7, 12, 14, 13, 8, 10, 11, 15, 17, 16];
const PYRAMID13: [u8; 13] = [0, 1, 2, 3, 4, 5, 8, 10, 6, 7, 9, 11, 12];

/// A gmsh element type: its node count in the file, its VTK type, and for each VTK node the
/// gmsh node it is.
#[derive(Clone, Copy)]
struct Kind {
    nodes: usize,
    vtk: CellType,
    perm: &'static [u8],
}

fn kind(gmsh_type: i64) -> Option<Kind> {
    use CellType::*;
    let (nodes, vtk, perm): (usize, CellType, &'static [u8]) = match gmsh_type {
        1 => (2, Line, &ID[..2]),
        2 => (3, Triangle, &ID[..3]),
        3 => (4, Quad, &ID[..4]),
        4 => (4, Tetra, &ID[..4]),
        5 => (8, Hexahedron, &ID[..8]),
        6 => (6, Wedge, &ID[..6]),
        7 => (5, Pyramid, &ID[..5]),
        8 => (3, QuadraticEdge, &ID[..3]),
        9 => (6, QuadraticTriangle, &ID[..6]),
        10 => (9, BiquadraticQuad, &ID[..9]),
        11 => (10, QuadraticTetra, &TET10),
        12 => (27, TriquadraticHexahedron, &HEX27),
        13 => (18, BiquadraticQuadraticWedge, &PRISM18),
        14 => (14, QuadraticPyramid, &PYRAMID13),
        15 => (1, Vertex, &ID[..1]),
        16 => (8, QuadraticQuad, &ID[..8]),
        17 => (20, QuadraticHexahedron, &HEX20),
        18 => (15, QuadraticWedge, &PRISM15),
        19 => (13, QuadraticPyramid, &PYRAMID13),
        26 => (4, CubicLine, &ID[..4]),
        _ => return None,
    };
    Some(Kind { nodes, vtk, perm })
}

// ---------------------------------------------------------------------------------------------
// The reader.
// ---------------------------------------------------------------------------------------------

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Version {
    V2,
    V4,
}

/// An entity's first physical tag and, for partitioned entities, its parent.
#[derive(Clone, Copy)]
struct Entity {
    physical: Option<i64>,
    parent: Option<(i64, i64)>,
}

/// A view being assembled from `$NodeData`/`$ElementData` blocks.
struct DataField {
    cell: bool,
    name: String,
    components: usize,
    values: Vec<f32>,
}

struct Reader<'a> {
    c: Cursor<'a>,
    version: Version,
    binary: bool,
    le: bool,
    nodes_seen: bool,
    points: Vec<[f64; 3]>,
    node_map: TagMap,
    elements_seen: bool,
    mesh: MixedMesh,
    elem_tags: Vec<u64>,
    elem_map: Option<TagMap>,
    physical: Vec<f32>,
    geometrical: Vec<f32>,
    has_physical: bool,
    has_geometrical: bool,
    entities: HashMap<(i64, i64), Entity>,
    data: Vec<DataField>,
    data_index: HashMap<(bool, String, i64, usize), usize>,
    data_names: std::collections::HashSet<(bool, String)>,
    data_bytes: usize,
}

/// Reads a `.msh` file's bytes (versions 2.2 and 4.1, ASCII or binary).
///
/// # Errors
/// [`ImportError::Malformed`] with the line (ASCII) or byte offset (binary) of the problem,
/// [`ImportError::Unsupported`] for other versions and element types, and
/// [`ImportError::Mesh`] when the result is not a valid mesh.
pub fn read(path: &Path, bytes: &[u8]) -> Result<Dataset, ImportError> {
    let mut r = Reader {
        c: Cursor::new(path, bytes),
        version: Version::V2,
        binary: false,
        le: true,
        nodes_seen: false,
        points: Vec::new(),
        node_map: TagMap::Dense {
            min: 0,
            idx: Vec::new(),
        },
        elements_seen: false,
        mesh: MixedMesh::new(),
        elem_tags: Vec::new(),
        elem_map: None,
        physical: Vec::new(),
        geometrical: Vec::new(),
        has_physical: false,
        has_geometrical: false,
        entities: HashMap::new(),
        data: Vec::new(),
        data_index: HashMap::new(),
        data_names: std::collections::HashSet::new(),
        data_bytes: 0,
    };
    r.header()?;
    r.sections()?;
    r.finish()
}

impl Reader<'_> {
    fn header(&mut self) -> Result<(), ImportError> {
        let (at, t) = self.c.next("$MeshFormat")?;
        if t != b"$MeshFormat" {
            return Err(self.c.err(
                at,
                format!(
                    "not a Gmsh .msh file: expected $MeshFormat, found '{}'",
                    show(t)
                ),
            ));
        }
        let (vat, vt) = self.c.next("the format version")?;
        let v = parse_f64(vt).ok_or_else(|| {
            self.c
                .err(vat, format!("bad format version '{}'", show(vt)))
        })?;
        self.version = if (2.0..3.0).contains(&v) {
            Version::V2
        } else if (4.05..4.15).contains(&v) {
            Version::V4
        } else if (4.0..4.05).contains(&v) {
            return Err(self.c.unsupported(
                vat,
                "MSH 4.0 (re-save it as 4.1 or 2.2, e.g. gmsh -save -format msh41)",
            ));
        } else {
            return Err(self.c.unsupported(
                vat,
                format!("MSH version {} (tetvis reads 2.2 and 4.1)", show(vt)),
            ));
        };
        let (fat, ft) = self.c.next("the file type")?;
        self.binary = match ft {
            b"0" => false,
            b"1" => true,
            _ => {
                return Err(self.c.err(
                    fat,
                    format!(
                        "file type must be 0 (ASCII) or 1 (binary), found '{}'",
                        show(ft)
                    ),
                ))
            }
        };
        let dat = self.c.pos;
        let ds = self.c.u64("the data size")?;
        if ds != 8 {
            return Err(self.c.unsupported(
                dat,
                format!("data size {ds} (only 8-byte doubles are read)"),
            ));
        }
        if self.binary {
            self.c.end_line("the format line")?;
            let at = self.c.pos;
            let one = self.c.take(4, "the endianness marker")?;
            self.le = match one {
                [1, 0, 0, 0] => true,
                [0, 0, 0, 1] => false,
                _ => {
                    return Err(self.c.err(
                        at,
                        format!("bad endianness marker {one:?} (expected the integer 1)"),
                    ))
                }
            };
        }
        self.expect_end("$MeshFormat")?;
        self.c.byte_locations = self.binary;
        Ok(())
    }

    /// Reads the `$End…` line of section `name` (`"$Nodes"` → `$EndNodes`).
    fn expect_end(&mut self, name: &str) -> Result<(), ImportError> {
        let want = format!("$End{}", name.get(1..).unwrap_or(""));
        match self.c.token() {
            Some((_, t)) if t == want.as_bytes() => Ok(()),
            Some((at, t)) => Err(self.c.err(
                at,
                format!("expected {want} to close {name}, found '{}'", show(t)),
            )),
            None => Err(self.c.err(
                self.c.pos,
                format!("unexpected end of file: missing {want}"),
            )),
        }
    }

    /// Moves past the `$End…` line that closes the section `name` opened at byte `at`.
    fn skip_section(&mut self, at: usize, name: &[u8]) -> Result<(), ImportError> {
        let mut needle = b"$End".to_vec();
        needle.extend_from_slice(name.get(1..).unwrap_or(b""));
        let b = self.c.b;
        let mut p = self.c.pos;
        while let Some(k) = b.get(p..).and_then(|r| r.iter().position(|&c| c == b'$')) {
            let s = p + k;
            let line_start = s == 0 || b.get(s - 1) == Some(&b'\n');
            let after = s + needle.len();
            if line_start
                && b.get(s..after) == Some(needle.as_slice())
                && b.get(after).is_none_or(|&c| is_space(c))
            {
                self.c.pos = after;
                return Ok(());
            }
            p = s + 1;
        }
        Err(self.c.err(
            at,
            format!("section {} is not closed by {}", show(name), show(&needle)),
        ))
    }

    fn sections(&mut self) -> Result<(), ImportError> {
        while let Some((at, name)) = self.c.token() {
            if !name.starts_with(b"$") || name.starts_with(b"$End") {
                return Err(self.c.err(
                    at,
                    format!("expected a section such as $Nodes, found '{}'", show(name)),
                ));
            }
            match name {
                b"$Nodes" => {
                    self.nodes(at)?;
                    self.expect_end("$Nodes")?;
                }
                b"$Elements" => {
                    self.elements(at)?;
                    self.expect_end("$Elements")?;
                }
                b"$Entities" if self.version == Version::V4 => {
                    self.entities(false)?;
                    self.expect_end("$Entities")?;
                }
                b"$PartitionedEntities" if self.version == Version::V4 => {
                    self.entities(true)?;
                    self.expect_end("$PartitionedEntities")?;
                }
                b"$NodeData" => {
                    self.data_section(at, false)?;
                    self.expect_end("$NodeData")?;
                }
                b"$ElementData" => {
                    self.data_section(at, true)?;
                    self.expect_end("$ElementData")?;
                }
                b"$MeshFormat" => {
                    return Err(self.c.err(at, "a second $MeshFormat section"));
                }
                _ => {
                    if name == b"$ElementNodeData" {
                        log::warn!(
                            "{}: skipping $ElementNodeData (tetvis keeps node and element data only)",
                            self.c.path.display()
                        );
                    }
                    self.c.end_line_lenient();
                    self.skip_section(at, name)?;
                }
            }
        }
        Ok(())
    }

    /// The offset of the next token (text files) or byte (binary files), for messages.
    fn here(&mut self) -> usize {
        if !self.binary {
            self.c.skip_ws();
        }
        self.c.pos
    }

    // -- numbers that are text in ASCII files and binary in binary 4.1 files -----------------

    #[inline]
    fn int(&mut self, what: &str) -> Result<i64, ImportError> {
        if self.binary {
            self.c.bin_i32(self.le, what).map(i64::from)
        } else {
            self.c.i64(what)
        }
    }

    #[inline]
    fn size(&mut self, what: &str) -> Result<u64, ImportError> {
        if self.binary {
            self.c.bin_u64(self.le, what)
        } else {
            self.c.u64(what)
        }
    }

    #[inline]
    fn real(&mut self, what: &str) -> Result<f64, ImportError> {
        if self.binary {
            self.c.bin_f64(self.le, what)
        } else {
            self.c.f64(what)
        }
    }

    /// A count that is a text line in ASCII files and in binary 2.2 files.
    fn text_count(&mut self, what: &str) -> Result<u64, ImportError> {
        let n = self.c.u64(what)?;
        if self.binary {
            self.c.end_line(what)?;
        }
        Ok(n)
    }

    /// After a section name in a binary 4.1 file, the binary data starts on the next line.
    fn start_binary_block(&mut self, what: &str) -> Result<(), ImportError> {
        if self.binary && self.version == Version::V4 {
            self.c.end_line(what)?;
        }
        Ok(())
    }

    // -- $Entities / $PartitionedEntities -----------------------------------------------------

    fn entities(&mut self, partitioned: bool) -> Result<(), ImportError> {
        let what = if partitioned {
            "$PartitionedEntities"
        } else {
            "$Entities"
        };
        self.start_binary_block(what)?;
        if partitioned {
            let _num_partitions = self.size("the number of partitions")?;
            let at = self.here();
            let ghosts = self.size("the number of ghost entities")?;
            let ghosts = self.c.check(at, "ghost entities", ghosts, 4)?;
            for _ in 0..ghosts {
                self.int("a ghost entity tag")?;
                self.int("a ghost entity partition")?;
            }
        }
        let mut counts = [0u64; 4];
        for c in &mut counts {
            *c = self.size("an entity count")?;
        }
        for (dim, &n) in counts.iter().enumerate() {
            let at = self.here();
            let n = self.c.check(at, "entities", n, 4)?;
            for _ in 0..n {
                let tag = self.int("an entity tag")?;
                let mut parent = None;
                if partitioned {
                    let pd = self.int("a parent entity dimension")?;
                    let pt = self.int("a parent entity tag")?;
                    parent = Some((pd, pt));
                    let at = self.here();
                    let np = self.size("a number of partitions")?;
                    let np = self.c.check(at, "partition tags", np, 2)?;
                    for _ in 0..np {
                        self.int("a partition tag")?;
                    }
                }
                for _ in 0..(if dim == 0 { 3 } else { 6 }) {
                    self.real("an entity coordinate")?;
                }
                let at = self.here();
                let np = self.size("a number of physical tags")?;
                let np = self.c.check(at, "physical tags", np, 2)?;
                let mut physical = None;
                for k in 0..np {
                    let p = self.int("a physical tag")?;
                    if k == 0 {
                        physical = Some(p);
                    }
                }
                if dim > 0 {
                    let at = self.here();
                    let nb = self.size("a number of bounding entities")?;
                    let nb = self.c.check(at, "bounding entities", nb, 2)?;
                    for _ in 0..nb {
                        self.int("a bounding entity tag")?;
                    }
                }
                self.entities
                    .insert((dim as i64, tag), Entity { physical, parent });
            }
        }
        Ok(())
    }

    fn entity_physical(&self, dim: i64, tag: i64) -> Option<i64> {
        let e = self.entities.get(&(dim, tag))?;
        e.physical.or_else(|| {
            e.parent
                .and_then(|p| self.entities.get(&p))
                .and_then(|p| p.physical)
        })
    }

    // -- $Nodes -------------------------------------------------------------------------------

    fn nodes(&mut self, at: usize) -> Result<(), ImportError> {
        if self.nodes_seen {
            return Err(self.c.unsupported(at, "a second $Nodes section"));
        }
        self.nodes_seen = true;
        let mut tags: Vec<u64> = Vec::new();
        match self.version {
            Version::V2 => self.nodes_v2(&mut tags)?,
            Version::V4 => self.nodes_v4(&mut tags)?,
        }
        if u32::try_from(self.points.len()).map_or(true, |n| n == u32::MAX) {
            return Err(self.c.unsupported(
                at,
                format!("{} nodes (at most 2^32 - 2)", self.points.len()),
            ));
        }
        let (map, dup) = TagMap::build(&tags);
        if dup > 0 {
            log::warn!(
                "{}: {dup} node tags appear more than once; the first of each is used",
                self.c.path.display()
            );
        }
        self.node_map = map;
        Ok(())
    }

    fn nodes_v2(&mut self, tags: &mut Vec<u64>) -> Result<(), ImportError> {
        let at = self.here();
        let n = self.text_count("the number of nodes")?;
        let le = self.le;
        if self.binary {
            let n = self.c.check(at, "nodes", n, 28)?;
            let s = self.c.take(n * 28, "the nodes")?;
            tags.reserve_exact(n);
            self.points.reserve_exact(n);
            for ch in s.chunks_exact(28) {
                let id = i32_at(ch, le);
                let id = u64::try_from(id)
                    .map_err(|_| self.c.err(at, format!("negative node tag {id}")))?;
                tags.push(id);
                let p = ch.get(4..).unwrap_or(&[]);
                self.points.push([
                    f64_at(p, le),
                    f64_at(p.get(8..).unwrap_or(&[]), le),
                    f64_at(p.get(16..).unwrap_or(&[]), le),
                ]);
            }
        } else {
            let n = self.c.check(at, "nodes", n, 8)?;
            tags.reserve_exact(n);
            self.points.reserve_exact(n);
            for _ in 0..n {
                tags.push(self.c.u64("a node tag")?);
                let x = self.c.f64("a node coordinate")?;
                let y = self.c.f64("a node coordinate")?;
                let z = self.c.f64("a node coordinate")?;
                self.points.push([x, y, z]);
            }
        }
        Ok(())
    }

    fn nodes_v4(&mut self, tags: &mut Vec<u64>) -> Result<(), ImportError> {
        self.start_binary_block("$Nodes")?;
        let at = self.here();
        let blocks = self.size("the number of node blocks")?;
        let total = self.size("the number of nodes")?;
        let _min = self.size("the smallest node tag")?;
        let _max = self.size("the largest node tag")?;
        let bin = self.binary;
        let total = self.c.check(at, "nodes", total, if bin { 32 } else { 8 })?;
        let blocks = self
            .c
            .check(at, "node blocks", blocks, if bin { 20 } else { 8 })?;
        tags.reserve_exact(total);
        self.points.reserve_exact(total);
        let le = self.le;
        for _ in 0..blocks {
            let bat = self.here();
            let dim = self.int("an entity dimension")?;
            let _entity = self.int("an entity tag")?;
            let parametric = self.int("the parametric flag")?;
            let count = self.size("the number of nodes in the block")?;
            if !(0..=3).contains(&dim) {
                return Err(self
                    .c
                    .err(bat, format!("entity dimension {dim} is not 0 to 3")));
            }
            let extra = if parametric != 0 { dim as usize } else { 0 };
            let per = 3 + extra;
            if bin {
                let count = self.c.check(bat, "nodes", count, 8 + 8 * per as u64)?;
                let s = self.c.take(count * 8, "node tags")?;
                tags.extend(s.chunks_exact(8).map(|ch| u64_at(ch, le)));
                let s = self.c.take(count * per * 8, "node coordinates")?;
                self.points.extend(s.chunks_exact(per * 8).map(|ch| {
                    [
                        f64_at(ch, le),
                        f64_at(ch.get(8..).unwrap_or(&[]), le),
                        f64_at(ch.get(16..).unwrap_or(&[]), le),
                    ]
                }));
            } else {
                let count = self.c.check(bat, "nodes", count, 2 + 2 * per as u64)?;
                for _ in 0..count {
                    tags.push(self.c.u64("a node tag")?);
                }
                for _ in 0..count {
                    let x = self.c.f64("a node coordinate")?;
                    let y = self.c.f64("a node coordinate")?;
                    let z = self.c.f64("a node coordinate")?;
                    for _ in 0..extra {
                        self.c.f64("a parametric coordinate")?;
                    }
                    self.points.push([x, y, z]);
                }
            }
        }
        if self.points.len() != total {
            log::warn!(
                "{}: $Nodes announces {total} nodes but its blocks hold {}",
                self.c.path.display(),
                self.points.len()
            );
        }
        Ok(())
    }

    // -- $Elements ----------------------------------------------------------------------------

    /// Appends one element given its gmsh node tags.
    #[inline]
    fn push_element(
        &mut self,
        k: Kind,
        node_tags: &[u64],
        elem_tag: u64,
        at: usize,
    ) -> Result<(), ImportError> {
        let mut v = [0u32; 27];
        for (slot, &g) in v.iter_mut().zip(k.perm) {
            let tag = node_tags.get(g as usize).copied().unwrap_or(0);
            *slot = self.node_map.get(tag).ok_or_else(|| {
                self.c.err(
                    at,
                    format!(
                        "element {elem_tag} refers to node tag {tag}, which $Nodes does not define"
                    ),
                )
            })?;
        }
        self.mesh
            .push_cell(k.vtk, v.get(..k.perm.len()).unwrap_or(&[]))
            .map_err(|source| ImportError::Mesh {
                path: self.c.path.to_path_buf(),
                source,
            })?;
        self.elem_tags.push(elem_tag);
        Ok(())
    }

    fn element_kind(&self, at: usize, t: i64) -> Result<Kind, ImportError> {
        kind(t).ok_or_else(|| {
            self.c.unsupported(
                at,
                format!("gmsh element type {t} (tetvis reads types 1 to 19 and 26)"),
            )
        })
    }

    fn elements(&mut self, at: usize) -> Result<(), ImportError> {
        if self.elements_seen {
            return Err(self.c.unsupported(at, "a second $Elements section"));
        }
        if !self.nodes_seen {
            return Err(self.c.unsupported(at, "$Elements before $Nodes"));
        }
        self.elements_seen = true;
        match self.version {
            Version::V2 => self.elements_v2(),
            Version::V4 => self.elements_v4(),
        }
    }

    fn reserve_elements(&mut self, n: usize) {
        self.mesh.types.reserve_exact(n);
        self.mesh.offsets.reserve_exact(n);
        self.mesh.connectivity.reserve(n.saturating_mul(4));
        self.elem_tags.reserve_exact(n);
        self.geometrical.reserve_exact(n);
        self.physical.reserve_exact(n);
    }

    fn elements_v2(&mut self) -> Result<(), ImportError> {
        let at = self.here();
        let n = self.text_count("the number of elements")?;
        let le = self.le;
        let mut node_tags = [0u64; 27];
        if self.binary {
            let n = self.c.check(at, "elements", n, 16)?;
            self.reserve_elements(n);
            let mut done = 0usize;
            while done < n {
                let bat = self.here();
                let t = self.c.bin_i32(le, "an element type")?;
                let count = self.c.bin_i32(le, "an element count")?;
                let ntags = self.c.bin_i32(le, "a tag count")?;
                let k = self.element_kind(bat, i64::from(t))?;
                let count = usize::try_from(count)
                    .ok()
                    .filter(|&c| c <= n - done)
                    .ok_or_else(|| {
                        self.c.err(
                            bat,
                            format!(
                                "element block of {count} elements, but only {} of the {n} remain",
                                n - done
                            ),
                        )
                    })?;
                let ntags = usize::try_from(ntags)
                    .map_err(|_| self.c.err(bat, format!("negative tag count {ntags}")))?;
                let per_ints = 1 + ntags + k.nodes;
                let count = self
                    .c
                    .check(bat, "elements", count as u64, 4 * per_ints as u64)?;
                let s = self.c.take(count * per_ints * 4, "elements")?;
                for (j, ch) in s.chunks_exact(per_ints * 4).enumerate() {
                    let eat = bat + 12 + j * per_ints * 4;
                    let id = i32_at(ch, le);
                    let int = |i: usize| i32_at(ch.get(4 * i..).unwrap_or(&[]), le);
                    let phys = if ntags >= 1 { int(1) } else { 0 };
                    let geom = if ntags >= 2 { int(2) } else { 0 };
                    for (slot, i) in node_tags.iter_mut().zip(0..k.nodes) {
                        let t = int(1 + ntags + i);
                        *slot = u64::try_from(t).map_err(|_| {
                            self.c
                                .err(eat, format!("element {id}: negative node tag {t}"))
                        })?;
                    }
                    let id = u64::try_from(id)
                        .map_err(|_| self.c.err(eat, format!("negative element tag {id}")))?;
                    self.push_element(k, &node_tags[..k.nodes], id, eat)?;
                    self.physical.push(phys as f32);
                    self.geometrical.push(geom as f32);
                }
                self.has_physical |= ntags >= 1 && count > 0;
                self.has_geometrical |= ntags >= 2 && count > 0;
                done += count;
            }
        } else {
            let n = self.c.check(at, "elements", n, 8)?;
            self.reserve_elements(n);
            for _ in 0..n {
                let eat = self.here();
                let id = self.c.u64("an element tag")?;
                let tat = self.here();
                let t = self.c.i64("an element type")?;
                let k = self.element_kind(tat, t)?;
                let gat = self.here();
                let ntags = self.c.u64("a tag count")?;
                let ntags = self.c.check(gat, "element tags", ntags, 2)?;
                let mut phys = 0;
                let mut geom = 0;
                for i in 0..ntags {
                    let v = self.c.i64("an element tag")?;
                    match i {
                        0 => phys = v,
                        1 => geom = v,
                        _ => {}
                    }
                }
                for slot in node_tags.iter_mut().take(k.nodes) {
                    *slot = self.c.u64("a node tag")?;
                }
                self.push_element(k, &node_tags[..k.nodes], id, eat)?;
                self.physical.push(phys as f32);
                self.geometrical.push(geom as f32);
                self.has_physical |= ntags >= 1;
                self.has_geometrical |= ntags >= 2;
            }
        }
        Ok(())
    }

    fn elements_v4(&mut self) -> Result<(), ImportError> {
        self.start_binary_block("$Elements")?;
        let at = self.here();
        let blocks = self.size("the number of element blocks")?;
        let total = self.size("the number of elements")?;
        let _min = self.size("the smallest element tag")?;
        let _max = self.size("the largest element tag")?;
        let bin = self.binary;
        let total = self
            .c
            .check(at, "elements", total, if bin { 16 } else { 4 })?;
        let blocks = self
            .c
            .check(at, "element blocks", blocks, if bin { 20 } else { 8 })?;
        self.reserve_elements(total);
        let le = self.le;
        let mut node_tags = [0u64; 27];
        for _ in 0..blocks {
            let bat = self.here();
            let dim = self.int("an entity dimension")?;
            let entity = self.int("an entity tag")?;
            let tat = self.here();
            let t = self.int("an element type")?;
            let k = self.element_kind(tat, t)?;
            let count = self.size("the number of elements in the block")?;
            let per = 1 + k.nodes;
            let count = self.c.check(
                bat,
                "elements",
                count,
                if bin { 8 * per as u64 } else { 2 * per as u64 },
            )?;
            let phys = self.entity_physical(dim, entity);
            if bin {
                let s = self.c.take(count * per * 8, "elements")?;
                let start = self.c.pos - s.len();
                for (j, ch) in s.chunks_exact(per * 8).enumerate() {
                    let id = u64_at(ch, le);
                    for (i, slot) in node_tags.iter_mut().take(k.nodes).enumerate() {
                        *slot = u64_at(ch.get(8 * (i + 1)..).unwrap_or(&[]), le);
                    }
                    self.push_element(k, &node_tags[..k.nodes], id, start + j * per * 8)?;
                }
            } else {
                for _ in 0..count {
                    let eat = self.here();
                    let id = self.c.u64("an element tag")?;
                    for slot in node_tags.iter_mut().take(k.nodes) {
                        *slot = self.c.u64("a node tag")?;
                    }
                    self.push_element(k, &node_tags[..k.nodes], id, eat)?;
                }
            }
            self.geometrical
                .extend(std::iter::repeat_n(entity as f32, count));
            self.physical
                .extend(std::iter::repeat_n(phys.unwrap_or(0) as f32, count));
            self.has_geometrical = true;
            self.has_physical |= phys.is_some() && count > 0;
        }
        Ok(())
    }

    // -- $NodeData / $ElementData -------------------------------------------------------------

    /// A string tag: a quoted string, or the rest of the line.
    fn string_tag(&mut self) -> Result<String, ImportError> {
        self.c.skip_ws();
        let b = self.c.b;
        let start = self.c.pos;
        let rest = b.get(start..).unwrap_or(&[]);
        let line_len = rest.iter().position(|&c| c == b'\n').unwrap_or(rest.len());
        let line = rest.get(..line_len).unwrap_or(&[]);
        if line.is_empty() {
            return Err(self
                .c
                .err(start, "unexpected end of file: expected a string tag"));
        }
        let s = if let Some(inner) = line.strip_prefix(b"\"") {
            match inner.iter().position(|&c| c == b'"') {
                Some(q) => inner.get(..q).unwrap_or(&[]),
                None => return Err(self.c.err(start, "unterminated string tag")),
            }
        } else {
            line.trim_ascii()
        };
        self.c.pos = start + line_len;
        Ok(String::from_utf8_lossy(s).into_owned())
    }

    fn data_section(&mut self, at: usize, cell: bool) -> Result<(), ImportError> {
        let section = if cell { "$ElementData" } else { "$NodeData" };
        let (seen, target) = if cell {
            (self.elements_seen, self.mesh.num_cells())
        } else {
            (self.nodes_seen, self.points.len())
        };
        if !seen {
            return Err(self.c.unsupported(
                at,
                format!(
                    "{section} before {}",
                    if cell { "$Elements" } else { "$Nodes" }
                ),
            ));
        }
        let sat = self.here();
        let ns = self.c.u64("the number of string tags")?;
        let ns = self.c.check(sat, "string tags", ns, 2)?;
        let mut base = String::new();
        for i in 0..ns {
            let s = self.string_tag()?;
            if i == 0 {
                base = s;
            }
        }
        if base.is_empty() {
            base = if cell { "element_data" } else { "node_data" }.to_string();
        }
        let rat = self.here();
        let nr = self.c.u64("the number of real tags")?;
        let nr = self.c.check(rat, "real tags", nr, 2)?;
        for _ in 0..nr {
            self.c.f64("a real tag")?;
        }
        let iat = self.here();
        let ni = self.c.u64("the number of integer tags")?;
        let ni = self.c.check(iat, "integer tags", ni, 2)?;
        let mut ints = [0i64, 1, -1];
        for i in 0..ni {
            let v = self.c.i64("an integer tag")?;
            if let Some(slot) = ints.get_mut(i) {
                *slot = v;
            }
        }
        let [step, ncomp, count] = ints;
        if ni < 3 {
            return Err(self.c.err(
                iat,
                format!(
                    "{section} needs 3 integer tags (time step, components, count), found {ni}"
                ),
            ));
        }
        let components = usize::try_from(ncomp)
            .ok()
            .filter(|&c| (1..=4096).contains(&c))
            .ok_or_else(|| {
                self.c
                    .err(iat, format!("{section}: bad component count {ncomp}"))
            })?;
        let count = u64::try_from(count).map_err(|_| {
            self.c
                .err(iat, format!("{section}: negative count {count}"))
        })?;
        if self.binary {
            self.c.end_line("the integer tags")?;
        }
        let dat = self.here();
        let per_bin = 4 + 8 * components;
        let count = self.c.check(
            dat,
            "data values",
            count,
            if self.binary {
                per_bin as u64
            } else {
                2 * (1 + components as u64)
            },
        )?;
        // Find the field this block continues, or start one.
        let key = (cell, base.clone(), step, components);
        let idx = match self.data_index.get(&key) {
            Some(&i) => i,
            None => {
                let need = target
                    .checked_mul(components)
                    .and_then(|v| v.checked_mul(4));
                let limit = self.c.b.len().saturating_mul(4).saturating_add(64 << 20);
                let total = need.and_then(|v| v.checked_add(self.data_bytes));
                match total {
                    Some(t) if t <= limit => self.data_bytes = t,
                    _ => {
                        return Err(self.c.err(
                            dat,
                            format!(
                                "{section} '{base}': {components} components for {target} entities need more memory than a file of this size can justify"
                            ),
                        ))
                    }
                }
                // The first block of a name keeps it; later time steps get _1, _2, ….
                let mut k = 0usize;
                let mut name = base.clone();
                while self.data_names.contains(&(cell, name.clone())) {
                    k += 1;
                    name = format!("{base}_{k}");
                }
                self.data_names.insert((cell, name.clone()));
                self.data.push(DataField {
                    cell,
                    name,
                    components,
                    values: vec![f32::NAN; target * components],
                });
                self.data_index.insert(key, self.data.len() - 1);
                self.data.len() - 1
            }
        };
        if cell && self.elem_map.is_none() {
            let (m, dup) = TagMap::build(&self.elem_tags);
            if dup > 0 {
                log::warn!(
                    "{}: {dup} element tags appear more than once; $ElementData uses the first of each",
                    self.c.path.display()
                );
            }
            self.elem_map = Some(m);
        }
        let le = self.le;
        let mut vals = [0f64; 16];
        for j in 0..count {
            let eat = self.here();
            let tag: u64 = if self.binary {
                let t = self.c.bin_i32(le, "a data tag")?;
                u64::try_from(t)
                    .map_err(|_| self.c.err(eat, format!("negative tag {t} in {section}")))?
            } else {
                self.c.u64("a data tag")?
            };
            let map = if cell {
                self.elem_map.as_ref()
            } else {
                Some(&self.node_map)
            };
            let i = map.and_then(|m| m.get(tag)).ok_or_else(|| {
                self.c.err(
                    eat,
                    format!(
                        "{section} '{base}' entry {j}: tag {tag} is not {}",
                        if cell { "an element" } else { "a node" }
                    ),
                )
            })? as usize;
            let bin = self.binary;
            let mut c0 = 0;
            while c0 < components {
                let n = (components - c0).min(vals.len());
                if bin {
                    let s = self.c.take(8 * n, "data values")?;
                    for (v, ch) in vals.iter_mut().zip(s.chunks_exact(8)) {
                        *v = f64_at(ch, le);
                    }
                } else {
                    for v in vals.iter_mut().take(n) {
                        *v = self.c.f64("a data value")?;
                    }
                }
                if let Some(dst) = self.data.get_mut(idx).and_then(|f| {
                    f.values
                        .get_mut(i * components + c0..i * components + c0 + n)
                }) {
                    for (d, &v) in dst.iter_mut().zip(&vals) {
                        *d = v as f32;
                    }
                }
                c0 += n;
            }
        }
        Ok(())
    }

    fn finish(self) -> Result<Dataset, ImportError> {
        let path = self.c.path;
        let wrap = |source| ImportError::Mesh {
            path: path.to_path_buf(),
            source,
        };
        let mut mesh = self.mesh;
        mesh.points = self.points;
        let n = mesh.num_cells();
        if self.has_physical && self.physical.len() == n {
            mesh.cell_data
                .insert(Field::scalar("gmsh:physical", self.physical).map_err(wrap)?);
        }
        if self.has_geometrical && self.geometrical.len() == n {
            mesh.cell_data
                .insert(Field::scalar("gmsh:geometrical", self.geometrical).map_err(wrap)?);
        }
        for f in self.data {
            let field = Field::new(f.name, f.components, f.values).map_err(wrap)?;
            if f.cell {
                mesh.cell_data.insert(field);
            } else {
                mesh.point_data.insert(field);
            }
        }
        mesh.check().map_err(wrap)?;
        Ok(Dataset::Unstructured(mesh))
    }
}

impl Cursor<'_> {
    /// Skips spaces, tabs, `\r` and one `\n` if they come next.
    fn end_line_lenient(&mut self) {
        while let Some(&c) = self.b.get(self.pos) {
            match c {
                b' ' | b'\t' | b'\r' => self.pos += 1,
                b'\n' => {
                    self.pos += 1;
                    return;
                }
                _ => return,
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The writer.
// ---------------------------------------------------------------------------------------------

/// Output buffered in blocks, flushed to the writer when large.
struct Out<'w> {
    w: &'w mut dyn Write,
    buf: Vec<u8>,
}

impl Out<'_> {
    fn bytes(&mut self, b: &[u8]) -> std::io::Result<()> {
        self.buf.extend_from_slice(b);
        self.maybe_flush()
    }

    #[inline]
    fn maybe_flush(&mut self) -> std::io::Result<()> {
        if self.buf.len() >= 1 << 20 {
            self.w.write_all(&self.buf)?;
            self.buf.clear();
        }
        Ok(())
    }

    #[inline]
    fn u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    #[inline]
    fn i32(&mut self, v: i32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    #[inline]
    fn f64(&mut self, v: f64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// Text: an integer.
    #[inline]
    fn int(&mut self, v: u64) {
        let _ = write!(self.buf, "{v}");
    }

    /// Text: a double, in a form that reads back to the same bits.
    fn real(&mut self, x: f64) {
        let a = x.abs();
        let _ = if x == 0.0 || !x.is_finite() || (1e-5..1e16).contains(&a) {
            write!(self.buf, "{x}")
        } else {
            write!(self.buf, "{x:e}")
        };
    }

    /// Text: an `f32` value, as short as reads back (through f64) to the same value.
    fn real32(&mut self, v: f32) {
        let start = self.buf.len();
        let short = if v.is_finite() && v != 0.0 {
            let a = v.abs();
            if (1e-5..1e16).contains(&a) {
                write!(self.buf, "{v}")
            } else {
                write!(self.buf, "{v:e}")
            }
        } else {
            write!(self.buf, "{v}")
        };
        let ok = short.is_ok()
            && parse_f64(self.buf.get(start..).unwrap_or(&[]))
                .is_some_and(|x| (x as f32).to_bits() == v.to_bits() || (v.is_nan() && x.is_nan()));
        if !ok {
            self.buf.truncate(start);
            self.real(f64::from(v));
        }
    }

    fn sp(&mut self) {
        self.buf.push(b' ');
    }

    fn nl(&mut self) {
        self.buf.push(b'\n');
    }

    fn finish(mut self) -> std::io::Result<()> {
        self.w.write_all(&self.buf)?;
        self.buf.clear();
        Ok(())
    }
}

/// A view name for a string tag: no quotes or line breaks.
fn quoted(name: &str) -> String {
    let clean: String = name
        .chars()
        .map(|c| match c {
            '"' => '\'',
            '\n' | '\r' => ' ',
            c => c,
        })
        .collect();
    format!("\"{clean}\"")
}

fn too_many(what: &str, n: usize) -> std::io::Error {
    std::io::Error::new(
        std::io::ErrorKind::InvalidInput,
        format!("{n} {what} is more than a .msh file's 32-bit data tags can number"),
    )
}

/// Writes `mesh` as `.msh` 4.1: binary by default, ASCII with [`WriteOptions::ascii`]. See the
/// module documentation for what is written.
///
/// # Errors
/// Whatever the writer reports, and [`std::io::ErrorKind::InvalidInput`] for meshes with 2³¹
/// or more points or cells (data sections number them with 32-bit integers).
pub fn write(mesh: &TetMesh, w: &mut dyn Write, opts: &WriteOptions) -> std::io::Result<()> {
    let ascii = opts.ascii;
    let points = mesh.points();
    let cells = mesh.cells();
    let (n, m) = (points.len(), cells.len());
    if i32::try_from(n).is_err() {
        return Err(too_many("points", n));
    }
    if i32::try_from(m).is_err() {
        return Err(too_many("cells", m));
    }
    let mut o = Out {
        w,
        buf: Vec::with_capacity(1 << 20),
    };
    // $MeshFormat
    if ascii {
        o.bytes(b"$MeshFormat\n4.1 0 8\n$EndMeshFormat\n")?;
    } else {
        o.bytes(b"$MeshFormat\n4.1 1 8\n")?;
        o.i32(1);
        o.bytes(b"\n$EndMeshFormat\n")?;
    }
    // $Entities: one volume, no physical tags, no bounding surfaces.
    // [xmin, ymin, zmin, xmax, ymax, zmax], as gmsh's entities give their bounding boxes.
    let bbox = mesh.bounds().map_or([0.0; 6], |b| b.to_array());
    o.bytes(b"$Entities\n")?;
    if ascii {
        o.bytes(b"0 0 0 1\n1")?;
        for v in bbox {
            o.sp();
            o.real(v);
        }
        o.bytes(b" 0 0\n")?;
    } else {
        for c in [0, 0, 0, 1] {
            o.u64(c);
        }
        o.i32(1);
        for v in bbox {
            o.f64(v);
        }
        o.u64(0);
        o.u64(0);
        o.nl();
    }
    o.bytes(b"$EndEntities\n")?;
    // $Nodes
    let (n64, m64) = (n as u64, m as u64);
    o.bytes(b"$Nodes\n")?;
    let blocks = u64::from(n > 0);
    let (lo, hi) = if n > 0 { (1, n64) } else { (0, 0) };
    if ascii {
        let _ = writeln!(o.buf, "{blocks} {n} {lo} {hi}");
        if n > 0 {
            let _ = writeln!(o.buf, "3 1 0 {n}");
            for i in 1..=n64 {
                o.int(i);
                o.nl();
                o.maybe_flush()?;
            }
            for p in points {
                o.real(p[0]);
                o.sp();
                o.real(p[1]);
                o.sp();
                o.real(p[2]);
                o.nl();
                o.maybe_flush()?;
            }
        }
    } else {
        for v in [blocks, n64, lo, hi] {
            o.u64(v);
        }
        if n > 0 {
            o.i32(3);
            o.i32(1);
            o.i32(0);
            o.u64(n64);
            for i in 1..=n64 {
                o.u64(i);
                o.maybe_flush()?;
            }
            for p in points {
                o.f64(p[0]);
                o.f64(p[1]);
                o.f64(p[2]);
                o.maybe_flush()?;
            }
        }
        o.nl();
    }
    o.bytes(b"$EndNodes\n")?;
    // $Elements
    o.bytes(b"$Elements\n")?;
    let blocks = u64::from(m > 0);
    let (lo, hi) = if m > 0 { (1, m64) } else { (0, 0) };
    if ascii {
        let _ = writeln!(o.buf, "{blocks} {m} {lo} {hi}");
        if m > 0 {
            let _ = writeln!(o.buf, "3 1 4 {m}");
            for (i, c) in cells.iter().enumerate() {
                o.int(i as u64 + 1);
                for &v in c {
                    o.sp();
                    o.int(u64::from(v) + 1);
                }
                o.nl();
                o.maybe_flush()?;
            }
        }
    } else {
        for v in [blocks, m64, lo, hi] {
            o.u64(v);
        }
        if m > 0 {
            o.i32(3);
            o.i32(1);
            o.i32(4);
            o.u64(m64);
            for (i, c) in cells.iter().enumerate() {
                o.u64(i as u64 + 1);
                for &v in c {
                    o.u64(u64::from(v) + 1);
                }
                o.maybe_flush()?;
            }
        }
        o.nl();
    }
    o.bytes(b"$EndElements\n")?;
    // Views.
    for (section, fields, count) in [
        ("NodeData", mesh.point_data(), n),
        ("ElementData", mesh.cell_data(), m),
    ] {
        for f in fields {
            let nc = f.components();
            let _ = write!(
                o.buf,
                "${section}\n1\n{}\n1\n0\n3\n0\n{nc}\n{count}\n",
                quoted(f.name())
            );
            for (i, t) in f.values().chunks_exact(nc).enumerate().take(count) {
                if ascii {
                    o.int(i as u64 + 1);
                    for &v in t {
                        o.sp();
                        o.real32(v);
                    }
                    o.nl();
                } else {
                    o.i32(i as i32 + 1);
                    for &v in t {
                        o.f64(f64::from(v));
                    }
                }
                o.maybe_flush()?;
            }
            if !ascii {
                o.nl();
            }
            let _ = writeln!(o.buf, "$End{section}");
        }
    }
    o.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::text::{parse_i64, parse_u64};

    fn p() -> &'static Path {
        Path::new("t.msh")
    }

    fn mixed(d: Dataset) -> MixedMesh {
        match d {
            Dataset::Unstructured(m) => m,
            Dataset::Grid(_) => MixedMesh::new(),
        }
    }

    #[test]
    fn numbers() {
        assert_eq!(parse_u64(b"12"), Some(12));
        assert_eq!(parse_u64(b"+7"), Some(7));
        assert_eq!(parse_u64(b"-7"), None);
        assert_eq!(parse_u64(b"18446744073709551616"), None);
        assert_eq!(parse_i64(b"-9223372036854775808"), Some(i64::MIN));
        assert_eq!(parse_i64(b"-3"), Some(-3));
        assert_eq!(parse_i64(b"--3"), None);
        assert_eq!(parse_i64(b"-+3"), None);
        assert_eq!(parse_f64(b"-1.5e-3"), Some(-1.5e-3));
        assert!(parse_f64(b"-nan").is_some_and(f64::is_nan));
        assert_eq!(parse_f64(b"1,5"), None);
    }

    #[test]
    fn tag_maps() {
        let (m, d) = TagMap::build(&[5, 3, 9, 3]);
        assert_eq!(d, 1);
        assert_eq!(m.get(3), Some(1));
        assert_eq!(m.get(9), Some(2));
        assert_eq!(m.get(4), None);
        assert_eq!(m.get(2), None);
        assert!(matches!(m, TagMap::Dense { .. }));
        let (m, d) = TagMap::build(&[1 << 40, 7, 1 << 40]);
        assert_eq!(d, 1);
        assert!(matches!(m, TagMap::Sparse(_)));
        assert_eq!(m.get(1 << 40), Some(0));
        assert_eq!(m.get(7), Some(1));
    }

    const V2: &str = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n5\n10 0 0 0\n20 1 0 0\n30 0 1 0\n40 0 0 1\n50 1 1 1\n$EndNodes\n$Elements\n3\n1 4 2 7 3 10 20 30 40\n2 4 2 7 3 20 30 40 50\n9 2 2 1 2 10 20 30\n$EndElements\n$NodeData\n1\n\"T\"\n1\n0.0\n3\n0\n1\n2\n20 2.5\n50 -1\n$EndNodeData\n";

    #[test]
    fn ascii_v2() -> Result<(), ImportError> {
        let m = mixed(read(p(), V2.as_bytes())?);
        assert_eq!(m.points.len(), 5);
        assert_eq!(m.num_cells(), 3);
        assert_eq!(m.cell(1), &[1, 2, 3, 4]);
        assert_eq!(m.types[2], CellType::Triangle);
        let ph = m
            .cell_data
            .get("gmsh:physical")
            .map(|f| f.values().to_vec());
        assert_eq!(ph, Some(vec![7.0, 7.0, 1.0]));
        let t = m.point_data.get("T").map(|f| f.values().to_vec());
        let t = t.unwrap_or_default();
        assert!(t[0].is_nan() && t[2].is_nan());
        assert_eq!((t[1], t[4]), (2.5, -1.0));
        Ok(())
    }

    #[test]
    fn huge_sparse_tags() -> Result<(), ImportError> {
        let big = V2
            .replace("\n10 0 0 0", "\n100000000000000 0 0 0")
            .replace(" 10 20 30", " 100000000000000 20 30")
            .replace("\n9 2 2 1 2", "\n900000000000 2 2 1 2");
        let m = mixed(read(p(), big.as_bytes())?);
        assert_eq!(m.cell(0), &[0, 1, 2, 3]);
        assert_eq!(m.cell(2), &[0, 1, 2]);
        Ok(())
    }

    #[test]
    fn time_steps_and_names() -> Result<(), ImportError> {
        let step = |name: &str, k: u32, v: f32| {
            format!("$NodeData\n1\n\"{name}\"\n1\n0\n3\n{k}\n1\n1\n10 {v}\n$EndNodeData\n")
        };
        let s = format!(
            "{V2}{}{}{}{}",
            step("T", 1, 1.0),
            step("T_1", 0, 2.0),
            step("T", 1, 3.0),
            step("T", 2, 4.0)
        );
        let m = mixed(read(p(), s.as_bytes())?);
        let first = |n: &str| m.point_data.get(n).map(|f| f.values()[0]);
        // V2's own "T" is step 0; step 1 of T is T_1 (and a later block of the same step
        // fills it again); the view called T_1 becomes T_1_1; step 2 is T_2.
        assert_eq!(first("T_1"), Some(3.0));
        assert_eq!(first("T_1_1"), Some(2.0));
        assert_eq!(first("T_2"), Some(4.0));
        assert_eq!(m.point_data.len(), 4);
        Ok(())
    }

    #[test]
    fn errors_name_the_line() {
        let bad = V2.replace("20 30 40 50", "20 30 40 99");
        let e = read(p(), bad.as_bytes()).err().map(|e| e.to_string());
        let e = e.unwrap_or_default();
        assert!(
            e.contains("t.msh, line 15") && e.contains("node tag 99"),
            "{e}"
        );
        let bad = V2.replace("1 4 2 7 3 10", "1 99 2 7 3 10");
        let e = read(p(), bad.as_bytes()).err().map(|e| e.to_string());
        assert!(e.is_some_and(|e| e.contains("line 14") && e.contains("type 99")));
        let bad = V2.replace("$EndNodes", "$EndNode");
        let e = read(p(), bad.as_bytes()).err().map(|e| e.to_string());
        assert!(e.is_some_and(|e| e.contains("$EndNodes")));
        let bad = V2.replace("20 1 0 0", "20 1 x 0");
        let e = read(p(), bad.as_bytes()).err().map(|e| e.to_string());
        assert!(e.is_some_and(|e| e.contains("line 7") && e.contains("'x'")));
        let bad = V2.replace("$Elements\n3", "$Elements\n1000000000000");
        let e = read(p(), bad.as_bytes()).err().map(|e| e.to_string());
        assert!(e.is_some_and(|e| e.contains("1000000000000")));
    }

    #[test]
    fn truncations_never_panic() {
        let b = V2.as_bytes();
        for k in 0..b.len() {
            let _ = read(p(), &b[..k]);
        }
    }

    #[test]
    fn sections_are_skipped() -> Result<(), ImportError> {
        let s = V2.replace(
            "$Nodes",
            "$Comments\n$Nodes is not here\n$EndCommentsX\n$EndComments\n$Nodes",
        );
        let m = mixed(read(p(), s.as_bytes())?);
        assert_eq!(m.points.len(), 5);
        let s = V2.replace("$Nodes", "$Comments\nnever closed\n$Nodes");
        let e = read(p(), s.as_bytes()).err().map(|e| e.to_string());
        assert!(e.is_some_and(|e| e.contains("line 4") && e.contains("$EndComments")));
        Ok(())
    }
}
