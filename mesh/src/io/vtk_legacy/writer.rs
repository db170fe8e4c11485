//! The legacy writer: version 4.2 `UNSTRUCTURED_GRID` of tetrahedra, and grids as
//! `STRUCTURED_POINTS`, `RECTILINEAR_GRID` or `STRUCTURED_GRID`.

use std::fmt::Write as _;
use std::io::{self, Write};

use crate::field::FieldSet;
use crate::grid::{Grid, GridGeometry};
use crate::io::WriteOptions;
use crate::tetmesh::TetMesh;

/// Buffers output and hands it to the writer in large pieces.
struct Out<'w> {
    w: &'w mut dyn Write,
    buf: Vec<u8>,
    ascii: bool,
}

impl Out<'_> {
    fn flush_if_full(&mut self) -> io::Result<()> {
        if self.buf.len() >= 1 << 20 {
            self.w.write_all(&self.buf)?;
            self.buf.clear();
        }
        Ok(())
    }

    fn text(&mut self, s: &str) -> io::Result<()> {
        self.buf.extend_from_slice(s.as_bytes());
        self.flush_if_full()
    }

    fn finish(mut self) -> io::Result<()> {
        self.w.write_all(&self.buf)?;
        self.buf.clear();
        Ok(())
    }

    /// Writes values, `per_line` to a line in ASCII, big-endian in binary; ends the block
    /// with a line end.
    fn values<T: Copy>(
        &mut self,
        vals: impl Iterator<Item = T>,
        per_line: usize,
        be: impl Fn(T, &mut Vec<u8>),
        txt: impl Fn(T, &mut String),
    ) -> io::Result<()> {
        let mut line = String::new();
        for (i, v) in vals.enumerate() {
            if self.ascii {
                if i % per_line != 0 {
                    line.push(' ');
                }
                txt(v, &mut line);
                if i % per_line == per_line - 1 {
                    line.push('\n');
                    self.buf.extend_from_slice(line.as_bytes());
                    line.clear();
                }
            } else {
                be(v, &mut self.buf);
            }
            self.flush_if_full()?;
        }
        if !line.is_empty() {
            line.push('\n');
            self.buf.extend_from_slice(line.as_bytes());
        } else if !self.ascii {
            self.buf.push(b'\n');
        }
        self.flush_if_full()
    }

    fn f64s(&mut self, vals: impl Iterator<Item = f64>, per_line: usize) -> io::Result<()> {
        self.values(
            vals,
            per_line,
            |v, b| b.extend_from_slice(&v.to_be_bytes()),
            fmt_f64,
        )
    }

    fn f32s(&mut self, vals: impl Iterator<Item = f32>, per_line: usize) -> io::Result<()> {
        self.values(
            vals,
            per_line,
            |v, b| b.extend_from_slice(&v.to_be_bytes()),
            fmt_f32,
        )
    }

    fn u8s(&mut self, vals: impl Iterator<Item = u8>, per_line: usize) -> io::Result<()> {
        self.values(
            vals,
            per_line,
            |v, b| b.push(v),
            |v, s| {
                let _ = write!(s, "{v}");
            },
        )
    }

    fn i32s(&mut self, vals: impl Iterator<Item = i32>, per_line: usize) -> io::Result<()> {
        self.values(
            vals,
            per_line,
            |v, b| b.extend_from_slice(&v.to_be_bytes()),
            |v, s| {
                let _ = write!(s, "{v}");
            },
        )
    }
}

/// The shortest text that reads back as the same `f64`.
fn fmt_f64(v: f64, s: &mut String) {
    let a = v.abs();
    let _ = if v.is_nan() {
        write!(s, "nan")
    } else if a == 0.0 || (1e-4..1e15).contains(&a) || a.is_infinite() {
        write!(s, "{v}")
    } else {
        write!(s, "{v:e}")
    };
}

/// The shortest text that reads back as the same `f32`.
fn fmt_f32(v: f32, s: &mut String) {
    let a = v.abs();
    let _ = if v.is_nan() {
        write!(s, "nan")
    } else if a == 0.0 || (1e-4..1e15).contains(&a) || a.is_infinite() {
        write!(s, "{v}")
    } else {
        write!(s, "{v:e}")
    };
}

/// A name as a legacy file can hold it: one word, with `%XX` for white space, `%`, `"` and
/// anything outside printable ASCII.
pub(super) fn encode_name(name: &str) -> String {
    if name.is_empty() {
        return "unnamed".to_owned();
    }
    let mut out = String::with_capacity(name.len());
    for &c in name.as_bytes() {
        if c.is_ascii_graphic() && c != b'%' && c != b'"' {
            out.push(char::from(c));
        } else {
            let _ = write!(out, "%{c:02X}");
        }
    }
    out
}

fn too_large(what: &str, n: usize) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidInput,
        format!("{n} {what} is more than a legacy .vtk file can index (2^31 - 1)"),
    )
}

/// Writes `mesh` as version 4.2 `UNSTRUCTURED_GRID`.
pub(super) fn write(mesh: &TetMesh, w: &mut dyn Write, opts: &WriteOptions) -> io::Result<()> {
    let np = mesh.num_points();
    let nc = mesh.num_cells();
    if i32::try_from(np).is_err() {
        return Err(too_large("points", np));
    }
    let size = nc
        .checked_mul(5)
        .filter(|&s| i32::try_from(s).is_ok())
        .ok_or_else(|| too_large("cell entries", nc.saturating_mul(5)))?;
    let mut o = Out {
        w,
        buf: Vec::with_capacity(1 << 20),
        ascii: opts.ascii,
    };
    o.text("# vtk DataFile Version 4.2\nwritten by tetvis\n")?;
    o.text(if opts.ascii { "ASCII\n" } else { "BINARY\n" })?;
    o.text(&format!("DATASET UNSTRUCTURED_GRID\nPOINTS {np} double\n"))?;
    o.f64s(mesh.points().iter().flat_map(|p| p.iter().copied()), 3)?;
    o.text(&format!("CELLS {nc} {size}\n"))?;
    // Point ids are below 2^31 (checked above), so the casts are exact.
    o.i32s(
        mesh.cells()
            .iter()
            .flat_map(|c| std::iter::once(4).chain(c.iter().map(|&v| v as i32))),
        5,
    )?;
    o.text(&format!("CELL_TYPES {nc}\n"))?;
    o.i32s(std::iter::repeat_n(10, nc), 1)?;
    write_fields(&mut o, "POINT_DATA", np, mesh.point_data(), None)?;
    write_fields(&mut o, "CELL_DATA", nc, mesh.cell_data(), None)?;
    o.finish()
}

/// The text of three numbers that read back exactly.
fn triple(v: [f64; 3]) -> String {
    let mut s = String::new();
    for (i, x) in v.into_iter().enumerate() {
        if i > 0 {
            s.push(' ');
        }
        fmt_f64(x, &mut s);
    }
    s
}

/// Writes `grid` as version 4.2 `STRUCTURED_POINTS` (uniform), `RECTILINEAR_GRID` or
/// `STRUCTURED_GRID` (curvilinear), with its point and cell data; hidden points become an
/// `unsigned_char` point scalar `vtkGhostType` (2 where hidden), VTK's blanking.
pub(super) fn write_grid(grid: &Grid, w: &mut dyn Write, opts: &WriteOptions) -> io::Result<()> {
    let np = grid.num_points();
    if i32::try_from(np).is_err() {
        return Err(too_large("points", np));
    }
    let mut o = Out {
        w,
        buf: Vec::with_capacity(1 << 20),
        ascii: opts.ascii,
    };
    let [nx, ny, nz] = grid.dims();
    o.text("# vtk DataFile Version 4.2\nwritten by tetvis\n")?;
    o.text(if opts.ascii { "ASCII\n" } else { "BINARY\n" })?;
    match grid.geometry() {
        GridGeometry::Uniform { origin, spacing } => {
            o.text(&format!(
                "DATASET STRUCTURED_POINTS\nDIMENSIONS {nx} {ny} {nz}\nORIGIN {}\nSPACING {}\n",
                triple(*origin),
                triple(*spacing)
            ))?;
        }
        GridGeometry::Rectilinear { x, y, z } => {
            o.text(&format!(
                "DATASET RECTILINEAR_GRID\nDIMENSIONS {nx} {ny} {nz}\n"
            ))?;
            for (axis, v) in [("X", x), ("Y", y), ("Z", z)] {
                o.text(&format!("{axis}_COORDINATES {} double\n", v.len()))?;
                o.f64s(v.iter().copied(), 9)?;
            }
        }
        GridGeometry::Curvilinear { points } => {
            o.text(&format!(
                "DATASET STRUCTURED_GRID\nDIMENSIONS {nx} {ny} {nz}\nPOINTS {np} double\n"
            ))?;
            o.f64s(points.iter().flat_map(|p| p.iter().copied()), 3)?;
        }
    }
    let ghost = crate::io::vti::ghost_values(grid);
    write_fields(&mut o, "POINT_DATA", np, &grid.point_data, ghost.as_deref())?;
    write_fields(&mut o, "CELL_DATA", grid.num_cells(), &grid.cell_data, None)?;
    o.finish()
}

/// `POINT_DATA n` / `CELL_DATA n` with `SCALARS` for 1 component, `VECTORS` for 3 and one
/// `FIELD` with the rest; `ghost`, when given, as the `unsigned_char` scalar `vtkGhostType`
/// (in place of a field of that name).
fn write_fields(
    o: &mut Out<'_>,
    section: &str,
    n: usize,
    fields: &FieldSet,
    ghost: Option<&[u8]>,
) -> io::Result<()> {
    if fields.is_empty() && ghost.is_none() {
        return Ok(());
    }
    o.text(&format!("{section} {n}\n"))?;
    if let Some(g) = ghost {
        o.text("SCALARS vtkGhostType unsigned_char 1\nLOOKUP_TABLE default\n")?;
        o.u8s(g.iter().copied(), 9)?;
    }
    let keep = |name: &str| ghost.is_none() || name != "vtkGhostType";
    for f in fields.iter().filter(|f| keep(f.name())) {
        let name = encode_name(f.name());
        match f.components() {
            1 => {
                o.text(&format!("SCALARS {name} float 1\nLOOKUP_TABLE default\n"))?;
                o.f32s(f.values().iter().copied(), 9)?;
            }
            3 => {
                o.text(&format!("VECTORS {name} float\n"))?;
                o.f32s(f.values().iter().copied(), 9)?;
            }
            _ => {}
        }
    }
    let rest: Vec<_> = fields
        .iter()
        .filter(|f| keep(f.name()) && f.components() != 1 && f.components() != 3)
        .collect();
    if !rest.is_empty() {
        o.text(&format!("FIELD FieldData {}\n", rest.len()))?;
        for f in rest {
            o.text(&format!(
                "{} {} {} float\n",
                encode_name(f.name()),
                f.components(),
                f.num_tuples()
            ))?;
            o.f32s(f.values().iter().copied(), f.components().clamp(1, 9))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_print_shortest_and_read_back() {
        for v in [
            0.1f64,
            1e-300,
            -2.5e20,
            3.0,
            123456.789,
            f64::MIN_POSITIVE,
            0.0,
            -0.0,
        ] {
            let mut s = String::new();
            fmt_f64(v, &mut s);
            assert_eq!(
                s.parse::<f64>().ok().map(f64::to_bits),
                Some(v.to_bits()),
                "{s}"
            );
        }
        for v in [0.1f32, 1e-30, -2.5e20, 3.0, f32::MAX, 1e-45] {
            let mut s = String::new();
            fmt_f32(v, &mut s);
            assert_eq!(
                s.parse::<f32>().ok().map(f32::to_bits),
                Some(v.to_bits()),
                "{s}"
            );
        }
    }

    #[test]
    fn names_are_encoded() {
        assert_eq!(encode_name("a b%c"), "a%20b%25c");
        assert_eq!(encode_name(""), "unnamed");
        assert_eq!(
            super::super::cursor::decode_name(encode_name("é x").as_bytes()),
            "é x"
        );
    }
}
