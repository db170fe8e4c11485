//! Geomview OFF (`.off`): polygonal surfaces.
//!
//! The header keyword is `[ST][C][N][n]OFF`: vertex lines hold `x y z`, then the normal
//! (`N`), the colour (`C`, any number of components) and the texture coordinates (`ST`), which
//! become the point fields `normals`, `colors` and `texcoords`. `nOFF` takes a dimension,
//! which must be 3. The keyword is optional (a file may start with the counts). Then comes
//! `nv nf [ne]`, `nv` vertex lines and `nf` face lines `k i1 … ik [colour]`; a colour given on
//! every face with the same number of components becomes the cell field `colors`.
//!
//! `#` starts a comment anywhere, also before the keyword (CGAL writes such blocks), and blank
//! lines are skipped. Vertices and faces are read one per line, as every writer writes them.
//! Degenerate faces (repeated or collinear vertices) are kept as they are. Faces of 3 vertices
//! become triangles, 4 quads, more polygons (1 and 2: vertex and line cells); empty faces are
//! dropped with a warning.
//!
//! Not read: `4OFF` and `nOFF` with a dimension other than 3, and binary OFF
//! (`OFF BINARY`).
use std::path::Path;

use crate::cells::{CellType, MixedMesh};
use crate::error::{ImportError, Location};
use crate::field::Field;
use crate::io::{check_count, Dataset};

/// The cell type of a polygon with `k` vertices: vertex, line, triangle, quad, polygon;
/// `None` for `k == 0`.
#[must_use]
pub(crate) fn polygon_type(k: usize) -> Option<CellType> {
    Some(match k {
        0 => return None,
        1 => CellType::Vertex,
        2 => CellType::Line,
        3 => CellType::Triangle,
        4 => CellType::Quad,
        _ => CellType::Polygon,
    })
}

/// The significant lines of a text file: comments (`#` to the end of the line) removed,
/// trimmed, blank ones skipped.
pub(crate) struct TextLines<'a> {
    path: &'a Path,
    bytes: &'a [u8],
    pos: usize,
    line: u64,
}

impl<'a> TextLines<'a> {
    pub(crate) fn new(path: &'a Path, bytes: &'a [u8]) -> Self {
        Self {
            path,
            bytes,
            pos: 0,
            line: 0,
        }
    }

    /// Bytes not yet read.
    pub(crate) fn remaining(&self) -> usize {
        self.bytes.len() - self.pos
    }

    /// The number of the last line read.
    pub(crate) fn line(&self) -> u64 {
        self.line
    }

    /// The next significant line and its number.
    ///
    /// # Errors
    /// When the line is not UTF-8.
    pub(crate) fn next_line(&mut self) -> Result<Option<(u64, &'a str)>, ImportError> {
        let b: &'a [u8] = self.bytes;
        while self.pos < b.len() {
            let end = b[self.pos..]
                .iter()
                .position(|&c| c == b'\n')
                .map_or(b.len(), |i| self.pos + i);
            let raw = &b[self.pos..end];
            self.pos = (end + 1).min(b.len());
            self.line += 1;
            let raw = match raw.iter().position(|&c| c == b'#') {
                Some(i) => &raw[..i],
                None => raw,
            };
            let text = std::str::from_utf8(raw).map_err(|_| {
                ImportError::malformed(self.path, Location::Line(self.line), "not UTF-8 text")
            })?;
            let text = text.trim();
            if !text.is_empty() {
                return Ok(Some((self.line, text)));
            }
        }
        Ok(None)
    }
}

fn bad(path: &Path, line: u64, reason: impl Into<String>) -> ImportError {
    ImportError::malformed(path, Location::Line(line), reason)
}

struct Keyword {
    normals: bool,
    colors: bool,
    texcoords: bool,
    /// `nOFF`: a dimension follows the keyword.
    ndim: bool,
    /// `4OFF`: four coordinates per vertex.
    four: bool,
}

fn keyword(k: &str) -> Option<Keyword> {
    let mut k = k;
    let mut strip = |p: &str| match k.strip_prefix(p) {
        Some(r) => {
            k = r;
            true
        }
        None => false,
    };
    let texcoords = strip("ST");
    let colors = strip("C");
    let normals = strip("N");
    let four = strip("4");
    let ndim = strip("n");
    (k == "OFF").then_some(Keyword {
        normals,
        colors,
        texcoords,
        ndim,
        four,
    })
}

fn parse_num<T: std::str::FromStr>(
    path: &Path,
    line: u64,
    tok: &str,
    what: &str,
) -> Result<T, ImportError> {
    tok.parse::<T>()
        .map_err(|_| bad(path, line, format!("bad {what} `{tok}`")))
}

/// Reads an OFF file's bytes.
///
/// # Errors
/// [`ImportError::Malformed`] naming the line for a bad keyword, count, number or index,
/// or a file that ends early; [`ImportError::Unsupported`] for `4OFF`, other dimensions and
/// binary OFF; [`ImportError::Mesh`] when a face refers to a missing vertex.
pub fn read(path: &Path, bytes: &[u8]) -> Result<Dataset, ImportError> {
    let mut lines = TextLines::new(path, bytes);
    let eof = |l: &TextLines<'_>, what: &str| {
        bad(path, l.line(), format!("unexpected end of file: {what}"))
    };
    let (first_no, first) = lines
        .next_line()?
        .ok_or_else(|| bad(path, 1, "empty OFF file"))?;
    let mut toks: Vec<&str> = first.split_whitespace().collect();
    let mut tok_line = first_no;
    let kw_text = toks.first().copied().unwrap_or("");
    let kw = match keyword(kw_text) {
        Some(kw) => {
            toks.remove(0);
            kw
        }
        None if toks.iter().all(|t| t.parse::<u64>().is_ok()) && (2..=3).contains(&toks.len()) => {
            log::debug!("{}: OFF file without the OFF keyword", path.display());
            Keyword {
                normals: false,
                colors: false,
                texcoords: false,
                ndim: false,
                four: false,
            }
        }
        None => {
            return Err(bad(
                path,
                first_no,
                format!(
                "not an OFF file: expected the keyword OFF (or COFF, NOFF, …), found `{kw_text}`"
            ),
            ))
        }
    };
    let four = kw.four;
    if toks
        .first()
        .is_some_and(|t| t.eq_ignore_ascii_case("BINARY"))
    {
        return Err(ImportError::unsupported(
            path,
            Location::Line(first_no),
            "binary OFF",
        ));
    }
    if four {
        return Err(ImportError::unsupported(
            path,
            Location::Line(first_no),
            "4OFF (four-dimensional vertices)",
        ));
    }
    // Header numbers: [dimension] nv nf [ne], on the keyword line or the following ones.
    let need = if kw.ndim { 3 } else { 2 };
    while toks.len() < need {
        let (no, l) = lines
            .next_line()?
            .ok_or_else(|| eof(&lines, "the OFF counts are missing"))?;
        toks.extend(l.split_whitespace());
        tok_line = no;
    }
    let mut it = toks.into_iter();
    if kw.ndim {
        let d: u64 = parse_num(path, tok_line, it.next().unwrap_or(""), "dimension")?;
        if d != 3 {
            return Err(ImportError::unsupported(
                path,
                Location::Line(tok_line),
                format!("nOFF with dimension {d} (only 3 is read)"),
            ));
        }
    }
    let nv: u64 = parse_num(path, tok_line, it.next().unwrap_or(""), "vertex count")?;
    let nf: u64 = parse_num(path, tok_line, it.next().unwrap_or(""), "face count")?;
    if let Some(ne) = it.next() {
        parse_num::<u64>(path, tok_line, ne, "edge count")?;
    }
    if it.next().is_some() {
        return Err(bad(
            path,
            tok_line,
            "too many numbers on the OFF counts line",
        ));
    }
    let rem = lines.remaining() + 1;
    let nv = check_count(path, Location::Line(tok_line), "vertices", nv, 6, rem)?;
    let nf = check_count(path, Location::Line(tok_line), "faces", nf, 2, rem)?;

    let mut mesh = MixedMesh::new();
    mesh.points.reserve(nv);
    let base = 3 + if kw.normals { 3 } else { 0 } + if kw.texcoords { 2 } else { 0 };
    let mut normals = Vec::new();
    let mut colors = Vec::new();
    let mut color_n: Option<usize> = None;
    let mut colors_ok = kw.colors;
    let mut texcoords = Vec::new();
    let mut extra_warned = false;
    let mut vals: Vec<f64> = Vec::new();
    for _ in 0..nv {
        let (no, l) = lines
            .next_line()?
            .ok_or_else(|| eof(&lines, "fewer vertex lines than the count says"))?;
        vals.clear();
        for t in l.split_whitespace() {
            vals.push(parse_num(path, no, t, "number")?);
        }
        if vals.len() < base {
            return Err(bad(
                path,
                no,
                format!("a vertex needs {base} numbers here, found {}", vals.len()),
            ));
        }
        mesh.points.push([vals[0], vals[1], vals[2]]);
        let mut at = 3;
        if kw.normals {
            normals.extend(vals[3..6].iter().map(|&v| v as f32));
            at = 6;
        }
        let nc = vals.len() - base;
        if kw.colors {
            if *color_n.get_or_insert(nc) != nc || nc == 0 {
                colors_ok = false;
            }
            if colors_ok {
                colors.extend(vals[at..at + nc].iter().map(|&v| v as f32));
            }
            at += nc;
        } else if nc > 0 && !extra_warned {
            log::warn!(
                "{}, line {no}: {nc} numbers after the vertex data ignored",
                path.display()
            );
            extra_warned = true;
        }
        if kw.texcoords {
            texcoords.extend(vals[at..at + 2].iter().map(|&v| v as f32));
        }
    }
    mesh.types.reserve(nf);
    let mut face = Vec::new();
    let mut face_colors: Vec<f32> = Vec::new();
    let mut face_color_n: Option<usize> = None;
    let mut face_colors_ok = true;
    let mut empty = 0usize;
    for _ in 0..nf {
        let (no, l) = lines
            .next_line()?
            .ok_or_else(|| eof(&lines, "fewer face lines than the count says"))?;
        let mut t = l.split_whitespace();
        let k: usize = parse_num(path, no, t.next().unwrap_or(""), "face vertex count")?;
        face.clear();
        for _ in 0..k {
            let tok = t.next().ok_or_else(|| {
                bad(
                    path,
                    no,
                    format!("the face has fewer than the {k} vertex indices it claims"),
                )
            })?;
            face.push(parse_num::<u32>(path, no, tok, "vertex index")?);
        }
        let Some(ty) = polygon_type(k) else {
            empty += 1;
            continue;
        };
        mesh.push_cell(ty, &face)
            .map_err(|source| ImportError::Mesh {
                path: path.to_path_buf(),
                source,
            })?;
        let start = face_colors.len();
        for tok in t {
            face_colors.push(parse_num(path, no, tok, "face colour")?);
        }
        let nc = face_colors.len() - start;
        if *face_color_n.get_or_insert(nc) != nc {
            face_colors_ok = false;
        }
    }
    if empty > 0 {
        log::warn!("{}: {empty} empty faces dropped", path.display());
    }
    let mesh_err = |source| ImportError::Mesh {
        path: path.to_path_buf(),
        source,
    };
    if kw.normals {
        mesh.point_data
            .insert(Field::new("normals", 3, normals).map_err(mesh_err)?);
    }
    if kw.colors {
        match color_n {
            Some(n) if colors_ok => mesh
                .point_data
                .insert(Field::new("colors", n, colors).map_err(mesh_err)?),
            _ => log::warn!(
                "{}: vertex colours missing or of varying sizes; dropped",
                path.display()
            ),
        }
    }
    if kw.texcoords {
        mesh.point_data
            .insert(Field::new("texcoords", 2, texcoords).map_err(mesh_err)?);
    }
    match face_color_n {
        Some(n) if n > 0 && face_colors_ok => mesh
            .cell_data
            .insert(Field::new("colors", n, face_colors).map_err(mesh_err)?),
        Some(n) if n > 0 || !face_colors_ok => {
            log::warn!("{}: face colours of varying sizes; dropped", path.display())
        }
        _ => {}
    }
    mesh.check().map_err(mesh_err)?;
    Ok(Dataset::Unstructured(mesh))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mesh(bytes: &str) -> Result<MixedMesh, String> {
        match read(Path::new("t.off"), bytes.as_bytes()) {
            Ok(Dataset::Unstructured(m)) => Ok(m),
            Ok(_) => Err("grid".into()),
            Err(e) => Err(e.to_string()),
        }
    }

    #[test]
    fn keywords() {
        assert!(keyword("OFF").is_some());
        let k = keyword("STCNOFF");
        assert!(k
            .as_ref()
            .is_some_and(|k| k.texcoords && k.colors && k.normals && !k.ndim));
        assert!(keyword("nOFF").is_some_and(|k| k.ndim));
        assert!(keyword("OFFX").is_none());
        assert!(keyword("off").is_none());
    }

    #[test]
    fn colours_normals_and_comments() -> Result<(), String> {
        let m = mesh(
            "# lead\n\nCNOFF # the keyword\n3 1 0\n0 0 0  0 0 1  1 0 0 1\n1 0 0 0 0 1 0 1 0 1\n\
             0 1 0 0 0 1 0 0 1 1 # last\n3 0 1 2 0.5 0.5 0.5\n",
        )?;
        assert_eq!(m.points[2], [0.0, 1.0, 0.0]);
        assert_eq!(m.point_data.get("colors").map(Field::components), Some(4));
        assert_eq!(
            m.point_data.get("normals").map(|f| f.tuple(1).to_vec()),
            Some(vec![0.0, 0.0, 1.0])
        );
        assert_eq!(
            m.cell_data.get("colors").map(|f| f.tuple(0).to_vec()),
            Some(vec![0.5; 3])
        );
        Ok(())
    }

    #[test]
    fn counts_on_keyword_line_and_no_keyword() -> Result<(), String> {
        let a = mesh("OFF 3 1 3\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")?;
        let b = mesh("3 1\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")?;
        assert_eq!(a, b);
        let c = mesh("nOFF\n3\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2 2\n")?;
        assert_eq!(c.types, vec![CellType::Quad]);
        Ok(())
    }

    #[test]
    fn malformed() {
        let e = |s: &str| mesh(s).err().unwrap_or_default();
        assert!(e("").contains("t.off"));
        assert!(e("PFF\n1 0 0\n0 0 0\n").contains("line 1"));
        assert!(e("OFF\n1000000000000 1 0\n0 0 0\n").contains("line 2"));
        assert!(e("OFF\n2 0 0\n0.000 0.000 0.000\n").contains("line 3"));
        assert!(e("OFF\n1 0 0\n0 0 x\n").contains("line 3"));
        assert!(e("OFF\n1 0 0\n0.0 0.0\n").contains("line 3"));
        assert!(e("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n").contains("line 6"));
        assert!(e("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 -2\n").contains("line 6"));
        assert!(e("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n").contains("point 3"));
        assert!(e("4OFF\n1 0 0\n0 0 0 0\n").contains("unsupported"));
        assert!(e("nOFF 2\n1 0 0\n0 0\n").contains("unsupported"));
        assert!(e("OFF BINARY\n").contains("unsupported"));
        assert!(e("OFF\n1 0 0 7\n0 0 0\n").contains("line 2"));
        assert!(e("OFF\n\u{0}\u{ff}\n").contains("t.off"));
    }
}
