//! Plain point lists (`.xyz`, `.pts`): one point per line, numbers separated by whitespace
//! (or commas).
//!
//! What the column count means:
//! - 3: `x y z`, a point set (no cells);
//! - 6: `x y z nx ny nz`, a point set with the vector point field `normals`;
//! - 9: three points per line, a triangle soup: each line is one triangle cell over three
//!   new points (points are not merged, so a degenerate line of three equal points stays a
//!   degenerate triangle);
//! - any other count of at least 3: `x y z` and the rest as one point field `values` with
//!   that many components (4 columns: a scalar; 7 columns, as in Leica `.pts` with intensity
//!   and colour: 4 components).
//!
//! A first line holding a single whole number is a point count (as in CGAL's and Leica's
//! `.pts`); the file must then have exactly that many lines of points. `#` starts a comment
//! and blank lines are skipped. Every line must have the same number of columns.
use std::path::Path;

use crate::cells::{CellType, MixedMesh};
use crate::error::{ImportError, Location};
use crate::field::Field;
use crate::io::off::TextLines;
use crate::io::{check_count, Dataset};

fn bad(path: &Path, line: u64, reason: impl Into<String>) -> ImportError {
    ImportError::malformed(path, Location::Line(line), reason)
}

fn tokens(l: &str) -> impl Iterator<Item = &str> {
    l.split(|c: char| c.is_whitespace() || c == ',')
        .filter(|t| !t.is_empty())
}

/// Reads a point list's bytes.
///
/// # Errors
/// [`ImportError::Malformed`] naming the line for a bad number, a line with another column
/// count than the first, fewer than 3 columns, a count line that does not match, or a file
/// without data.
pub fn read(path: &Path, bytes: &[u8]) -> Result<Dataset, ImportError> {
    let mut lines = TextLines::new(path, bytes);
    let mut declared: Option<(u64, usize)> = None;
    let mut ncols = 0usize;
    let mut values: Vec<f64> = Vec::new();
    let mut rows = 0usize;
    let mut first = true;
    while let Some((no, l)) = lines.next_line()? {
        if first {
            first = false;
            let mut t = tokens(l);
            if let (Some(one), None) = (t.next(), t.next()) {
                if let Ok(n) = one.parse::<u64>() {
                    let n = check_count(
                        path,
                        Location::Line(no),
                        "points",
                        n,
                        6,
                        lines.remaining() + 1,
                    )?;
                    declared = Some((no, n));
                    continue;
                }
            }
        }
        let start = values.len();
        for t in tokens(l) {
            let v = t
                .parse::<f64>()
                .map_err(|_| bad(path, no, format!("bad number `{t}`")))?;
            values.push(v);
        }
        let n = values.len() - start;
        if ncols == 0 {
            if n < 3 {
                return Err(bad(
                    path,
                    no,
                    format!("a point needs at least 3 numbers (x y z), found {n}"),
                ));
            }
            ncols = n;
            if let Some((cno, d)) = declared {
                // The count was checked for 3-column points; the other d - 1 lines of n
                // numbers need at least 2n bytes each (a digit and a separator per number),
                // which must fit before d × n values are reserved.
                let more = check_count(
                    path,
                    Location::Line(cno),
                    &format!("points of {n} numbers"),
                    d.saturating_sub(1) as u64,
                    2 * n as u64,
                    lines.remaining() + 1,
                )?;
                values.reserve(more.saturating_mul(n));
            }
        } else if n != ncols {
            return Err(bad(
                path,
                no,
                format!("{n} numbers where the first line of points has {ncols}"),
            ));
        }
        rows += 1;
    }
    if let Some((no, d)) = declared {
        if d != rows {
            return Err(bad(
                path,
                no,
                format!("the count line says {d} points, the file has {rows}"),
            ));
        }
    } else if rows == 0 {
        return Err(bad(path, lines.line(), "no points in the file"));
    }
    let mesh_err = |source| ImportError::Mesh {
        path: path.to_path_buf(),
        source,
    };
    let mut mesh = MixedMesh::new();
    if ncols == 9 {
        mesh.points = values.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        mesh.types.reserve(rows);
        for r in 0..rows {
            let b = u32::try_from(3 * r).map_err(|_| {
                bad(
                    path,
                    lines.line(),
                    "too many triangles for 32-bit point ids",
                )
            })?;
            mesh.push_cell(CellType::Triangle, &[b, b + 1, b + 2])
                .map_err(mesh_err)?;
        }
    } else if ncols > 0 {
        mesh.points = values
            .chunks_exact(ncols)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        if ncols > 3 {
            let rest: Vec<f32> = values
                .chunks_exact(ncols)
                .flat_map(|c| c[3..].iter().map(|&v| v as f32))
                .collect();
            let name = if ncols == 6 { "normals" } else { "values" };
            mesh.point_data
                .insert(Field::new(name, ncols - 3, rest).map_err(mesh_err)?);
        }
    }
    mesh.check().map_err(mesh_err)?;
    Ok(Dataset::Unstructured(mesh))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mesh(s: &str) -> Result<MixedMesh, String> {
        match read(Path::new("p.xyz"), s.as_bytes()) {
            Ok(Dataset::Unstructured(m)) => Ok(m),
            Ok(_) => Err("grid".into()),
            Err(e) => Err(e.to_string()),
        }
    }

    #[test]
    fn columns() -> Result<(), String> {
        let m = mesh("# c\n1 2 3\n\n4,5,6 # x\n")?;
        assert_eq!(m.points, vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
        assert_eq!(m.num_cells(), 0);
        let m = mesh("2\n1 2 3 0 0 1\n4 5 6 0 1 0\n")?;
        assert_eq!(
            m.point_data.get("normals").map(|f| f.tuple(1).to_vec()),
            Some(vec![0.0, 1.0, 0.0])
        );
        let m = mesh("1 1 1 1 1 1 1 1 1\n0 0 0 1 0 0 0 1 0\n")?;
        assert_eq!(m.points.len(), 6);
        assert_eq!(m.cell(1), &[3, 4, 5]);
        let m = mesh("1 2 3 7 8 9 10\n")?;
        let v = m.point_data.get("values").ok_or("no values")?;
        assert_eq!(
            (v.components(), v.tuple(0).to_vec()),
            (4, vec![7.0, 8.0, 9.0, 10.0])
        );
        let m = mesh("0\n")?;
        assert!(m.points.is_empty());
        Ok(())
    }

    #[test]
    fn malformed() {
        let e = |s: &str| mesh(s).err().unwrap_or_default();
        assert!(e("").contains("p.xyz"));
        assert!(e("1 2\n").contains("line 1"));
        assert!(e("1 2 3\n1 2 x\n").contains("line 2"));
        assert!(e("1 2 3\n1 2 3 4\n").contains("line 2"));
        assert!(e("3\n1 2 3\n").contains("line 1"));
        assert!(e("1000000000000\n1 2 3\n").contains("line 1"));
        assert!(e("2\n1 2 3\n1 2 3\n1 2 3\n").contains("says 2"));
    }
}
