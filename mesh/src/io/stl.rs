//! STL (`.stl`): triangle soups, ASCII or binary.
//!
//! Binary files are an 80-byte header, a little-endian `u32` triangle count and 50 bytes per
//! triangle (normal, three vertices as `f32`, a 16-bit attribute). A file is binary when its
//! size is exactly `84 + 50·count`, whatever its header says (many binary files start with
//! `solid` too); otherwise it is read as ASCII: `solid`, then `facet normal nx ny nz`,
//! `outer loop`, three `vertex x y z`, `endloop`, `endfacet`, …, `endsolid`, several solids
//! one after the other allowed.
//!
//! Vertices with bitwise equal coordinates are merged, so a closed STL surface comes out
//! connected (what surface tetrahedralization needs). The facet normals become the cell field
//! `normals`.
use std::collections::HashMap;
use std::path::Path;

use crate::cells::{CellType, MixedMesh};
use crate::error::{ImportError, Location};
use crate::field::Field;
use crate::io::{check_count, Dataset};

/// Reads an STL file's bytes, ASCII or binary.
///
/// # Errors
/// [`ImportError::Malformed`] naming the line (ASCII) or byte (binary) of the problem.
pub fn read(path: &Path, bytes: &[u8]) -> Result<Dataset, ImportError> {
    let binary_count = bytes
        .get(80..84)
        .map(|c| u64::from(u32::from_le_bytes([c[0], c[1], c[2], c[3]])))
        .filter(|&n| 84 + 50 * n == bytes.len() as u64);
    let mut soup = Soup::default();
    match binary_count {
        Some(n) => read_binary(path, bytes, n, &mut soup)?,
        None => read_ascii(path, bytes, &mut soup)?,
    }
    soup.finish(path)
}

/// Triangles as they are read, with vertices merged.
#[derive(Default)]
struct Soup {
    mesh: MixedMesh,
    index: HashMap<[u64; 3], u32>,
    normals: Vec<f32>,
}

impl Soup {
    fn vertex(&mut self, path: &Path, at: Location, p: [f32; 3]) -> Result<u32, ImportError> {
        if !p.iter().all(|c| c.is_finite()) {
            return Err(ImportError::malformed(
                path,
                at,
                "vertex with a non-finite coordinate",
            ));
        }
        // +0 and -0 are one point.
        let key = p.map(|c| f64::from(if c == 0.0 { 0.0 } else { c }).to_bits());
        if let Some(&i) = self.index.get(&key) {
            return Ok(i);
        }
        let i = u32::try_from(self.mesh.points.len())
            .map_err(|_| ImportError::unsupported(path, at, "more than 2^32 vertices"))?;
        self.mesh.points.push(p.map(f64::from));
        self.index.insert(key, i);
        Ok(i)
    }

    fn triangle(
        &mut self,
        path: &Path,
        at: Location,
        n: [f32; 3],
        v: [[f32; 3]; 3],
    ) -> Result<(), ImportError> {
        let ids = [
            self.vertex(path, at, v[0])?,
            self.vertex(path, at, v[1])?,
            self.vertex(path, at, v[2])?,
        ];
        self.mesh
            .push_cell(CellType::Triangle, &ids)
            .map_err(|e| ImportError::mesh(path, e))?;
        self.normals.extend_from_slice(&n);
        Ok(())
    }

    fn finish(mut self, path: &Path) -> Result<Dataset, ImportError> {
        if self.mesh.num_cells() > 0 {
            let f =
                Field::new("normals", 3, self.normals).map_err(|e| ImportError::mesh(path, e))?;
            self.mesh.cell_data.insert(f);
        }
        self.mesh.check().map_err(|e| ImportError::mesh(path, e))?;
        Ok(Dataset::Unstructured(self.mesh))
    }
}

fn read_binary(path: &Path, bytes: &[u8], n: u64, soup: &mut Soup) -> Result<(), ImportError> {
    let n = check_count(
        path,
        Location::Byte(80),
        "triangles",
        n,
        50,
        bytes.len().saturating_sub(84),
    )?;
    soup.mesh.types.reserve(n);
    let f = |b: &[u8], k: usize| {
        f32::from_le_bytes([b[4 * k], b[4 * k + 1], b[4 * k + 2], b[4 * k + 3]])
    };
    for t in 0..n {
        let off = 84 + 50 * t;
        let Some(r) = bytes.get(off..off + 48) else {
            return Err(ImportError::malformed(
                path,
                Location::Byte(off as u64),
                "truncated triangle",
            ));
        };
        let v = |k: usize| [f(r, k), f(r, k + 1), f(r, k + 2)];
        soup.triangle(path, Location::Byte(off as u64), v(0), [v(3), v(6), v(9)])?;
    }
    Ok(())
}

fn read_ascii(path: &Path, bytes: &[u8], soup: &mut Soup) -> Result<(), ImportError> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        ImportError::malformed(
            path,
            Location::Byte(e.valid_up_to() as u64),
            "not UTF-8 text, and not a binary STL (its size does not match its triangle count)",
        )
    })?;
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i as u64 + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty());
    let mut last_line;
    let expect = |lines: &mut dyn Iterator<Item = (u64, &'_ str)>, last: &mut u64, what: &str| {
        let (no, l) = lines.next().ok_or_else(|| {
            ImportError::malformed(
                path,
                Location::Line(*last + 1),
                format!("file ends where `{what}` was expected"),
            )
        })?;
        *last = no;
        Ok::<_, ImportError>((no, l.to_string()))
    };
    let mut seen_solid = false;
    while let Some((no, l)) = lines.next() {
        last_line = no;
        let mut w = l.split_ascii_whitespace();
        match w.next() {
            Some("solid") => seen_solid = true,
            Some("endsolid") => {}
            Some("facet") if seen_solid => {
                let n = numbers(path, no, &mut w, "facet normal", true)?;
                let (no2, l2) = expect(&mut lines, &mut last_line, "outer loop")?;
                if l2.split_ascii_whitespace().collect::<Vec<_>>() != ["outer", "loop"] {
                    return Err(ImportError::malformed(
                        path,
                        Location::Line(no2),
                        format!("expected `outer loop`, found `{l2}`"),
                    ));
                }
                let mut v = [[0f32; 3]; 3];
                for vk in &mut v {
                    let (nv, lv) = expect(&mut lines, &mut last_line, "vertex")?;
                    let mut wv = lv.split_ascii_whitespace();
                    if wv.next() != Some("vertex") {
                        return Err(ImportError::malformed(
                            path,
                            Location::Line(nv),
                            format!("expected `vertex x y z`, found `{lv}`"),
                        ));
                    }
                    *vk = numbers(path, nv, &mut wv, "vertex", false)?;
                }
                for what in ["endloop", "endfacet"] {
                    let (ne, le) = expect(&mut lines, &mut last_line, what)?;
                    if le != what {
                        return Err(ImportError::malformed(
                            path,
                            Location::Line(ne),
                            format!("expected `{what}`, found `{le}`"),
                        ));
                    }
                }
                soup.triangle(path, Location::Line(no), n, v)?;
            }
            _ => {
                return Err(ImportError::malformed(
                    path,
                    Location::Line(no),
                    format!("expected `solid`, `facet normal …` or `endsolid`, found `{l}`"),
                ))
            }
        }
    }
    if !seen_solid {
        return Err(ImportError::malformed(
            path,
            Location::Line(1),
            "not an STL file: no `solid` line",
        ));
    }
    Ok(())
}

/// Three numbers after a keyword (`normal` first, for a facet line).
fn numbers<'a>(
    path: &Path,
    line: u64,
    w: &mut impl Iterator<Item = &'a str>,
    what: &str,
    normal: bool,
) -> Result<[f32; 3], ImportError> {
    if normal && w.next() != Some("normal") {
        return Err(ImportError::malformed(
            path,
            Location::Line(line),
            "expected `facet normal nx ny nz`",
        ));
    }
    let mut out = [0f32; 3];
    for o in &mut out {
        let t = w.next().ok_or_else(|| {
            ImportError::malformed(
                path,
                Location::Line(line),
                format!("{what}: fewer than 3 numbers"),
            )
        })?;
        *o = t
            .parse()
            .ok()
            .filter(|v: &f32| v.is_finite())
            .ok_or_else(|| {
                ImportError::malformed(
                    path,
                    Location::Line(line),
                    format!("{what}: `{t}` is not a finite number"),
                )
            })?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const ASCII: &str = "solid t\nfacet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 1 0 0\n  vertex 0 1 0\n endloop\nendfacet\nfacet normal 0 0 -1\n outer loop\n  vertex 1 0 0\n  vertex 0 0 0\n  vertex 0 -1 -0\n endloop\nendfacet\nendsolid t\n";

    fn mesh(d: Dataset) -> MixedMesh {
        match d {
            Dataset::Unstructured(m) => m,
            Dataset::Grid(_) => MixedMesh::new(),
        }
    }

    fn binary_of(m: &MixedMesh, normals: &[f32]) -> Vec<u8> {
        let mut b = vec![b's'; 80];
        b.extend_from_slice(&(m.num_cells() as u32).to_le_bytes());
        for c in 0..m.num_cells() {
            for k in 0..3 {
                b.extend_from_slice(&normals[3 * c + k].to_le_bytes());
            }
            for &v in m.cell(c) {
                for x in m.points[v as usize] {
                    b.extend_from_slice(&(x as f32).to_le_bytes());
                }
            }
            b.extend_from_slice(&[0, 0]);
        }
        b
    }

    #[test]
    fn ascii_and_binary_agree_and_vertices_merge() -> Result<(), ImportError> {
        let a = mesh(read(Path::new("t.stl"), ASCII.as_bytes())?);
        assert_eq!(a.points.len(), 4, "shared and ±0 vertices merge");
        assert_eq!(a.num_cells(), 2);
        assert_eq!(a.cell(1), &[1, 0, 3]);
        let n = a
            .cell_data
            .get("normals")
            .map(|f| f.values().to_vec())
            .unwrap_or_default();
        assert_eq!(n, vec![0., 0., 1., 0., 0., -1.]);
        let b = mesh(read(Path::new("t.stl"), &binary_of(&a, &n))?);
        assert_eq!(a, b);
        Ok(())
    }

    #[test]
    fn the_fixtures_agree() -> Result<(), ImportError> {
        let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures/core"));
        let read_file = |n: &str| {
            let p = dir.join(n);
            let b = std::fs::read(&p).map_err(|e| ImportError::io(&p, e))?;
            read(&p, &b).map(mesh)
        };
        let (a, b) = (read_file("tet.stl")?, read_file("tet_binary.stl")?);
        assert_eq!((a.points.len(), a.num_cells()), (4, 4));
        assert_eq!((&a.points, &a.connectivity), (&b.points, &b.connectivity));
        // The ASCII file prints the normals with 6 digits.
        let n = |m: &MixedMesh| {
            m.cell_data
                .get("normals")
                .map(|f| f.values().to_vec())
                .unwrap_or_default()
        };
        assert!(n(&a).iter().zip(n(&b)).all(|(x, y)| (x - y).abs() < 1e-6));
        Ok(())
    }

    #[test]
    fn bad_files_name_the_line_or_byte() {
        let cases: [(&[u8], &str); 5] = [
            (b"solid x\nfacet normal 0 0\n", "line 2"),
            (b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 nan\n", "line 5"),
            (b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n", "line 5"),
            (b"hello\n", "line 1"),
            (b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nbogus\n", "line 9"),
        ];
        for (src, want) in cases {
            match read(Path::new("bad.stl"), src) {
                Err(e) => assert!(
                    e.to_string().contains(want) && e.to_string().contains("bad.stl"),
                    "{e}"
                ),
                Ok(_) => panic!("{src:?} read"),
            }
        }
        // A binary header that claims 10^9 triangles is neither binary (size) nor text.
        let mut b = vec![0u8; 80];
        b.extend_from_slice(&1_000_000_000u32.to_le_bytes());
        assert!(read(Path::new("big.stl"), &b).is_err());
    }
}
