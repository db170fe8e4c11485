//! TetGen `.node` / `.ele` pairs.
//!
//! - `.node`: `<#points> <dim 3|2> <#attributes> <#boundary markers 0|1>`, then
//!   `index x y [z] [attributes…] [marker]` per point. The first index sets the base (0 or 1)
//!   for this file and its `.ele`; later indices are taken as positions (TetGen does the same).
//!   Attributes become the point fields `attribute_0`, `attribute_1`, …; the marker the point
//!   field `marker`. 2D files (Triangle's) get z = 0.
//! - `.ele`: `<#tetrahedra> <nodes per tet 4|10> <#attributes>`, then
//!   `index n1 … nk [attributes…]`. One attribute becomes the cell field `region` (TetGen's
//!   `-A` region number); several become `attribute_0`, `attribute_1`, ….
//! - 10-node tetrahedra: TetGen writes the six edge nodes for the edges (2,3), (0,3), (0,1),
//!   (1,2), (1,3), (0,2) (its `edge2ver` table); they are reordered to VTK's (0,1), (1,2),
//!   (0,2), (0,3), (1,3), (2,3). Where the coordinates show another assignment (each edge node
//!   nearest the midpoint of a different edge), that one is used instead, so files from other
//!   TetGen versions or other writers come out right too.
//! - `#` starts a comment anywhere.
use std::path::Path;

use crate::cells::{CellType, MixedMesh};
use crate::error::{ImportError, Location};
use crate::field::Field;
use crate::io::text::{parse_i64, parse_u64, show, Cursor};
use crate::io::{read_file_bytes, Dataset};

/// For each VTK edge node 4..9, the TetGen node it is.
const TETGEN_TET10: [usize; 6] = [6, 7, 9, 5, 8, 4];
/// VTK's quadratic-tetra edges for nodes 4..9.
const VTK_EDGES: [(usize, usize); 6] = [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)];

/// Reads a `.node`/`.ele` pair given either name (`x.node` or `x.ele`); the partner is the file
/// with the other extension next to it. A `.node` without an `.ele` is read as a point set.
///
/// # Errors
/// [`ImportError::Io`] when a file cannot be read (an `.ele` always needs its `.node`),
/// [`ImportError::Malformed`] naming the file and line of a problem, [`ImportError::Mesh`]
/// when the result is not a valid mesh.
pub fn read_files(path: &Path) -> Result<Dataset, ImportError> {
    let node_path = path.with_extension("node");
    let ele_path = path.with_extension("ele");
    let given_ele = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("ele"));
    let node_bytes = read_file_bytes(&node_path)?;
    let mut nodes = parse_node(&node_path, &node_bytes)?;
    if given_ele || ele_path.is_file() {
        let ele_bytes = read_file_bytes(&ele_path)?;
        parse_ele(&ele_path, &ele_bytes, &mut nodes)?;
    }
    finish(path, nodes.mesh)
}

/// Reads a `.node` file's bytes alone, as a point set.
///
/// # Errors
/// [`ImportError::Malformed`] naming the file and line of a problem.
pub fn read_node_only(path: &Path, bytes: &[u8]) -> Result<Dataset, ImportError> {
    let nodes = parse_node(path, bytes)?;
    finish(path, nodes.mesh)
}

/// Reads an `.ele` file's bytes against `num_points` points at the origin, whose first index
/// is `first_index` (0 or 1): the cells and cell fields of the result are what the file says.
/// Meant for tests and fuzzing of the `.ele` parser alone.
///
/// # Errors
/// [`ImportError::Malformed`] naming the file and line of a problem, [`ImportError::Mesh`]
/// when the result is not a valid mesh.
pub fn read_ele(
    path: &Path,
    bytes: &[u8],
    num_points: usize,
    first_index: u64,
) -> Result<Dataset, ImportError> {
    let n = crate::io::check_count(
        path,
        Location::File,
        "points",
        num_points as u64,
        1,
        bytes.len().saturating_mul(8).saturating_add(1 << 16),
    )?;
    let mut mesh = MixedMesh::new();
    mesh.points = vec![[0.0; 3]; n];
    let mut nodes = Nodes {
        mesh,
        base: first_index,
    };
    parse_ele(path, bytes, &mut nodes)?;
    finish(path, nodes.mesh)
}

/// What a `.node` file gave.
struct Nodes {
    mesh: MixedMesh,
    base: u64,
}

fn finish(path: &Path, mesh: MixedMesh) -> Result<Dataset, ImportError> {
    mesh.check().map_err(|source| ImportError::Mesh {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(Dataset::Unstructured(mesh))
}

/// The numbers on the first line that is not blank or a comment, up to `max` of them.
fn header(c: &mut Cursor<'_>, max: usize) -> Result<(usize, Vec<u64>), ImportError> {
    c.skip_ws();
    let at = c.pos;
    let rest = c.b.get(at..).unwrap_or(&[]);
    let len = rest
        .iter()
        .position(|&b| b == b'\n' || b == b'#')
        .unwrap_or(rest.len());
    let line = rest.get(..len).unwrap_or(&[]);
    let mut out = Vec::new();
    for t in line
        .split(|&b| crate::io::text::is_space(b))
        .filter(|t| !t.is_empty())
        .take(max)
    {
        let v = parse_u64(t).ok_or_else(|| {
            c.err(
                at,
                format!(
                    "expected a header of non-negative integers, found '{}'",
                    show(t)
                ),
            )
        })?;
        out.push(v);
    }
    if out.is_empty() {
        return Err(c.err(at, "the file is empty: expected a header line"));
    }
    c.pos = at + len;
    c.skip_line();
    Ok((at, out))
}

/// The offset of the next token, for messages.
fn here(c: &mut Cursor<'_>) -> usize {
    c.skip_ws();
    c.pos
}

fn parse_node(path: &Path, bytes: &[u8]) -> Result<Nodes, ImportError> {
    let mut c = Cursor::new(path, bytes);
    c.hash_comments = true;
    let (hat, h) = header(&mut c, 4)?;
    let n = h.first().copied().unwrap_or(0);
    let dim = h.get(1).copied().unwrap_or(3);
    let nattr = h.get(2).copied().unwrap_or(0);
    let nmark = h.get(3).copied().unwrap_or(0);
    if !(dim == 2 || dim == 3) {
        return Err(c.err(hat, format!("dimension {dim} (expected 3, or 2)")));
    }
    if nmark > 1 {
        return Err(c.err(hat, format!("{nmark} boundary markers (expected 0 or 1)")));
    }
    let nattr = c.check(hat, "point attributes", nattr, 2)?;
    let per = 1 + dim + nattr as u64 + nmark;
    let n = c.check(hat, "points", n, 2 * per - 1)?;
    let dim = dim as usize;
    let mut mesh = MixedMesh::new();
    mesh.points.reserve_exact(n);
    let mut attrs: Vec<Vec<f32>> = (0..nattr).map(|_| Vec::with_capacity(n)).collect();
    let mut markers: Vec<f32> = Vec::with_capacity(if nmark > 0 { n } else { 0 });
    let mut base = 0u64;
    let mut warned = false;
    for i in 0..n {
        let iat = here(&mut c);
        let idx = c.i64("a point index")?;
        if i == 0 {
            base = match idx {
                0 | 1 => idx as u64,
                _ => {
                    return Err(c.err(
                        iat,
                        format!("the first point index is {idx}; TetGen numbers from 0 or 1"),
                    ))
                }
            };
        } else if idx != (base + i as u64) as i64 && !warned {
            warned = true;
            log::warn!(
                "{}, line {}: point index {idx} out of sequence; points are numbered by position",
                path.display(),
                c.line_of(iat)
            );
        }
        let mut p = [0.0f64; 3];
        for x in p.iter_mut().take(dim) {
            *x = c.f64("a coordinate")?;
        }
        mesh.points.push(p);
        for a in &mut attrs {
            a.push(c.f64("a point attribute")? as f32);
        }
        if nmark > 0 {
            markers.push(c.i64("a boundary marker")? as f32);
        }
    }
    if u32::try_from(n).is_err() {
        return Err(c.unsupported(hat, format!("{n} points (at most 2^32 - 1)")));
    }
    let wrap = |source| ImportError::Mesh {
        path: path.to_path_buf(),
        source,
    };
    // The header may claim a field per 2 bytes of file: add them in linear time.
    let fields = attrs
        .into_iter()
        .enumerate()
        .map(|(k, a)| Field::scalar(format!("attribute_{k}"), a).map_err(wrap))
        .collect::<Result<Vec<_>, _>>()?;
    mesh.point_data.insert_all(fields);
    if nmark > 0 {
        mesh.point_data
            .insert(Field::scalar("marker", markers).map_err(wrap)?);
    }
    Ok(Nodes { mesh, base })
}

fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

/// The VTK order of a 10-node tetrahedron given in TetGen's order (see the module docs).
fn tet10_to_vtk(t: &[u32; 10], points: &[[f64; 3]]) -> [u32; 10] {
    let p = |i: u32| points.get(i as usize).copied().unwrap_or([0.0; 3]);
    let mut out = [t[0], t[1], t[2], t[3], 0, 0, 0, 0, 0, 0];
    // Nearest edge node to each VTK edge's midpoint, if that is a bijection.
    let mut pick = [usize::MAX; 6];
    let mut used = [false; 6];
    let mut ok = true;
    for (e, &(a, b)) in VTK_EDGES.iter().enumerate() {
        let (pa, pb) = (p(t[a]), p(t[b]));
        let mid = [
            0.5 * (pa[0] + pb[0]),
            0.5 * (pa[1] + pb[1]),
            0.5 * (pa[2] + pb[2]),
        ];
        let mut best = (f64::INFINITY, usize::MAX, false);
        for j in 0..6 {
            let d = dist2(p(t[4 + j]), mid);
            if d < best.0 {
                best = (d, j, false);
            } else if d == best.0 {
                best.2 = true; // a tie: no clear answer
            }
        }
        match best {
            (d, j, false) if d.is_finite() && j < 6 && !used[j] => {
                used[j] = true;
                pick[e] = 4 + j;
            }
            _ => ok = false,
        }
    }
    for e in 0..6 {
        let j = if ok { pick[e] } else { TETGEN_TET10[e] };
        out[4 + e] = t[j];
    }
    out
}

fn parse_ele(path: &Path, bytes: &[u8], nodes: &mut Nodes) -> Result<(), ImportError> {
    let mut c = Cursor::new(path, bytes);
    c.hash_comments = true;
    let (hat, h) = header(&mut c, 3)?;
    let n = h.first().copied().unwrap_or(0);
    let k = h.get(1).copied().unwrap_or(4);
    let nattr = h.get(2).copied().unwrap_or(0);
    let (k, kind) = match k {
        4 => (4usize, CellType::Tetra),
        10 => (10, CellType::QuadraticTetra),
        _ => return Err(c.err(hat, format!("{k} nodes per tetrahedron (expected 4 or 10)"))),
    };
    let nattr = c.check(hat, "tetrahedron attributes", nattr, 2)?;
    let per = 1 + k as u64 + nattr as u64;
    let n = c.check(hat, "tetrahedra", n, 2 * per - 1)?;
    let base = nodes.base;
    let mesh = &mut nodes.mesh;
    let np = mesh.points.len() as u64;
    mesh.types.reserve_exact(n);
    mesh.offsets.reserve_exact(n);
    mesh.connectivity.reserve_exact(n.saturating_mul(k));
    let mut attrs: Vec<Vec<f32>> = (0..nattr).map(|_| Vec::with_capacity(n)).collect();
    let mut v = [0u32; 10];
    for j in 0..n {
        c.i64("a tetrahedron index")?;
        for slot in v.iter_mut().take(k) {
            let vat = here(&mut c);
            let (_, t) = c.next("a point index")?;
            let i = parse_i64(t)
                .and_then(|i| u64::try_from(i).ok())
                .and_then(|i| i.checked_sub(base))
                .filter(|&i| i < np);
            *slot = match i {
                Some(i) => i as u32,
                None => {
                    return Err(c.err(
                        vat,
                        format!(
                            "tetrahedron {}: point index '{}' is not in {base}..{}",
                            j as u64 + base,
                            show(t),
                            np + base
                        ),
                    ))
                }
            };
        }
        let cell = if k == 10 {
            tet10_to_vtk(&v, &mesh.points)
        } else {
            v
        };
        mesh.push_cell(kind, cell.get(..k).unwrap_or(&[]))
            .map_err(|source| ImportError::Mesh {
                path: path.to_path_buf(),
                source,
            })?;
        for a in &mut attrs {
            a.push(c.f64("a tetrahedron attribute")? as f32);
        }
    }
    let wrap = |source| ImportError::Mesh {
        path: path.to_path_buf(),
        source,
    };
    let single = attrs.len() == 1;
    let fields = attrs
        .into_iter()
        .enumerate()
        .map(|(i, a)| {
            let name = if single {
                "region".to_string()
            } else {
                format!("attribute_{i}")
            };
            Field::scalar(name, a).map_err(wrap)
        })
        .collect::<Result<Vec<_>, _>>()?;
    mesh.cell_data.insert_all(fields);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mixed(d: Dataset) -> MixedMesh {
        match d {
            Dataset::Unstructured(m) => m,
            Dataset::Grid(_) => MixedMesh::new(),
        }
    }

    const NODE: &str =
        "# unit tet\n4 3 1 1\n1 0 0 0 0.5 1\n2 1 0 0 1.5 0\n3 0 1 0 2.5 0\n4 0 0 1 3.5 2 # apex\n";
    const ELE: &str = "1 4 1\n 1  1 2 3 4  -7\n";

    #[test]
    fn node_and_ele() -> Result<(), ImportError> {
        let m = mixed(read_node_only(Path::new("a.node"), NODE.as_bytes())?);
        assert_eq!(m.points.len(), 4);
        assert_eq!(m.num_cells(), 0);
        assert_eq!(m.points[3], [0.0, 0.0, 1.0]);
        assert_eq!(
            m.point_data.get("attribute_0").map(|f| f.values().to_vec()),
            Some(vec![0.5, 1.5, 2.5, 3.5])
        );
        assert_eq!(
            m.point_data.get("marker").map(|f| f.values().to_vec()),
            Some(vec![1.0, 0.0, 0.0, 2.0])
        );
        let m = mixed(read_ele(Path::new("a.ele"), ELE.as_bytes(), 4, 1)?);
        assert_eq!(m.cell(0), &[0, 1, 2, 3]);
        assert_eq!(
            m.cell_data.get("region").map(|f| f.values().to_vec()),
            Some(vec![-7.0])
        );
        Ok(())
    }

    #[test]
    fn tet10_order() {
        let pts = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            // TetGen's edge nodes: (2,3), (0,3), (0,1), (1,2), (1,3), (0,2).
            [0.0, 0.5, 0.5],
            [0.0, 0.0, 0.5],
            [0.5, 0.0, 0.0],
            [0.5, 0.5, 0.0],
            [0.5, 0.0, 0.5],
            [0.0, 0.5, 0.0],
        ];
        let t = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9];
        let want = [0, 1, 2, 3, 6, 7, 9, 5, 8, 4];
        assert_eq!(tet10_to_vtk(&t, &pts), want);
        // Without coordinates to go by, the table gives the same.
        assert_eq!(tet10_to_vtk(&t, &[[0.0; 3]; 10]), want);
        // Another writer's order (already VTK's) is recognised from the coordinates.
        let vtk: Vec<[f64; 3]> = want.iter().map(|&i| pts[i as usize]).collect();
        assert_eq!(tet10_to_vtk(&t, &vtk), t);
    }

    #[test]
    fn errors() {
        let p = Path::new("a.node");
        let e = |b: &str| {
            read_node_only(p, b.as_bytes())
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default()
        };
        let m = e(&NODE.replace("3 0 1 0", "3 0 q 0"));
        assert!(m.contains("a.node, line 5") && m.contains("'q'"), "{m}");
        let m = e(&NODE.replace("4 3 1 1", "1000000000000 3 1 1"));
        assert!(m.contains("line 2") && m.contains("1000000000000"), "{m}");
        let m = e(&NODE.replace("1 0 0 0 0.5", "7 0 0 0 0.5"));
        assert!(
            m.contains("line 3") && m.contains("first point index"),
            "{m}"
        );
        let m = e(&NODE.replace("4 0 0 1 3.5 2 # apex\n", ""));
        assert!(m.contains("claims 4") || m.contains("end of file"), "{m}");
        assert!(e("# nothing\n").contains("empty"));
        let ele = |b: &str, n| {
            read_ele(Path::new("a.ele"), b.as_bytes(), n, 1)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default()
        };
        let m = ele(ELE, 3);
        assert!(m.contains("a.ele, line 2") && m.contains("'4'"), "{m}");
        let m = ele(&ELE.replace("1 2 3 4", "0 2 3 4"), 4);
        assert!(m.contains("line 2") && m.contains("'0'"), "{m}");
        let m = ele(&ELE.replace("1 4 1", "1 6 1"), 4);
        assert!(m.contains("line 1") && m.contains("6 nodes"), "{m}");
        for k in 0..NODE.len() {
            let _ = read_node_only(p, &NODE.as_bytes()[..k]);
        }
        for k in 0..ELE.len() {
            let _ = read_ele(Path::new("a.ele"), &ELE.as_bytes()[..k], 4, 1);
        }
    }
}
