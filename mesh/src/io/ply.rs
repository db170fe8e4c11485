//! Stanford PLY (`.ply`): surfaces and point sets, `ascii`, `binary_little_endian` and
//! `binary_big_endian`.
//!
//! - `element vertex` needs the scalar properties `x`, `y`, `z` (any numeric type). Its other
//!   scalar properties become point fields: `nx ny nz` together as the vector `normals`,
//!   `red green blue [alpha]` together as `colors`, every other one as a scalar of its own
//!   name. List properties of vertices are skipped.
//! - `element face` needs a list property `vertex_indices` (or `vertex_index`): faces of 3
//!   vertices become triangles, 4 quads, more polygons (1 and 2: vertex and line cells;
//!   empty faces are dropped with a warning). Its other scalar properties become cell fields,
//!   grouped the same way.
//! - Every other element (`edge`, `material`, …) is read past and dropped.
//!
//! Values of integer types become f32 in fields, like everything else.
use std::path::Path;

use crate::cells::MixedMesh;
use crate::error::{ImportError, Location, MeshError};
use crate::field::{Field, FieldSet};
use crate::io::{check_count, Dataset};

#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "char" | "int8" => Self::I8,
            "uchar" | "uint8" => Self::U8,
            "short" | "int16" => Self::I16,
            "ushort" | "uint16" => Self::U16,
            "int" | "int32" => Self::I32,
            "uint" | "uint32" => Self::U32,
            "float" | "float32" => Self::F32,
            "double" | "float64" => Self::F64,
            _ => return None,
        })
    }

    const fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }

    const fn is_int(self) -> bool {
        !matches!(self, Self::F32 | Self::F64)
    }
}

#[derive(Clone, Debug)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Clone, Debug)]
struct Property {
    name: String,
    kind: Kind,
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: u64,
    props: Vec<Property>,
    line: u64,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Little,
    Big,
}

struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    /// Where the body starts.
    body: usize,
    /// Lines in the header (so the body's first line is `lines + 1`).
    lines: u64,
}

fn bad(path: &Path, line: u64, reason: impl Into<String>) -> ImportError {
    ImportError::malformed(path, Location::Line(line), reason)
}

fn parse_header(path: &Path, bytes: &[u8]) -> Result<Header, ImportError> {
    let mut pos = 0usize;
    let mut line_no = 0u64;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        if pos >= bytes.len() {
            return Err(bad(
                path,
                line_no,
                "end of file inside the PLY header (no `end_header`)",
            ));
        }
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |i| pos + i);
        let raw = &bytes[pos..end];
        pos = (end + 1).min(bytes.len());
        line_no += 1;
        let text = std::str::from_utf8(raw)
            .map_err(|_| bad(path, line_no, "the PLY header is not text"))?
            .trim_end_matches('\r');
        let mut words = text.split_whitespace();
        let Some(key) = words.next() else {
            if line_no == 1 {
                return Err(bad(path, 1, "not a PLY file: the first line must be `ply`"));
            }
            continue;
        };
        if line_no == 1 {
            if key != "ply" || words.next().is_some() {
                return Err(bad(path, 1, "not a PLY file: the first line must be `ply`"));
            }
            continue;
        }
        match key {
            "format" => {
                let f = words.next().unwrap_or("");
                encoding = Some(match f {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::Little,
                    "binary_big_endian" => Encoding::Big,
                    _ => return Err(bad(path, line_no, format!("unknown PLY format `{f}`"))),
                });
            }
            "comment" | "obj_info" => {}
            "element" => {
                let (Some(name), Some(count)) = (words.next(), words.next()) else {
                    return Err(bad(path, line_no, "`element` needs a name and a count"));
                };
                let count = count
                    .parse::<u64>()
                    .map_err(|_| bad(path, line_no, format!("bad element count `{count}`")))?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    props: Vec::new(),
                    line: line_no,
                });
            }
            "property" => {
                let Some(el) = elements.last_mut() else {
                    return Err(bad(path, line_no, "`property` before any `element`"));
                };
                let w: Vec<&str> = words.collect();
                let ty = |s: &str| {
                    Scalar::parse(s)
                        .ok_or_else(|| bad(path, line_no, format!("unknown PLY type `{s}`")))
                };
                let prop = match w.as_slice() {
                    ["list", c, i, name] => {
                        let count = ty(c)?;
                        if !count.is_int() {
                            return Err(bad(
                                path,
                                line_no,
                                format!("list count type `{c}` is not an integer type"),
                            ));
                        }
                        Property {
                            name: (*name).to_string(),
                            kind: Kind::List {
                                count,
                                item: ty(i)?,
                            },
                        }
                    }
                    [t, name] => Property {
                        name: (*name).to_string(),
                        kind: Kind::Scalar(ty(t)?),
                    },
                    _ => return Err(bad(path, line_no, format!("bad property line `{text}`"))),
                };
                el.props.push(prop);
            }
            "end_header" => break,
            _ => {
                return Err(bad(
                    path,
                    line_no,
                    format!("unknown PLY header keyword `{key}`"),
                ))
            }
        }
    }
    let encoding =
        encoding.ok_or_else(|| bad(path, line_no, "the PLY header has no `format` line"))?;
    Ok(Header {
        encoding,
        elements,
        body: pos,
        lines: line_no,
    })
}

/// Reads the body's values one at a time, in either encoding.
struct Body<'a> {
    path: &'a Path,
    bytes: &'a [u8],
    pos: usize,
    encoding: Encoding,
    line: u64,
}

impl<'a> Body<'a> {
    fn remaining(&self) -> usize {
        self.bytes.len() - self.pos
    }

    fn loc(&self) -> Location {
        match self.encoding {
            Encoding::Ascii => Location::Line(self.line),
            _ => Location::Byte(self.pos as u64),
        }
    }

    /// The next whitespace-separated token (ASCII) and its line.
    fn next_token(&mut self) -> Option<(&'a str, u64)> {
        let b: &'a [u8] = self.bytes;
        while let Some(&c) = b.get(self.pos) {
            if c == b'\n' {
                self.line += 1;
            } else if !c.is_ascii_whitespace() {
                break;
            }
            self.pos += 1;
        }
        let start = self.pos;
        while b.get(self.pos).is_some_and(|c| !c.is_ascii_whitespace()) {
            self.pos += 1;
        }
        if start == self.pos {
            return None;
        }
        let tok = std::str::from_utf8(&b[start..self.pos]).unwrap_or("\u{fffd}");
        Some((tok, self.line))
    }

    fn value(&mut self, t: Scalar) -> Result<f64, ImportError> {
        self.value_at(t).map(|(v, _)| v)
    }

    /// The next value and where it was.
    fn value_at(&mut self, t: Scalar) -> Result<(f64, Location), ImportError> {
        match self.encoding {
            Encoding::Ascii => {
                let path = self.path;
                let last = self.line;
                let (tok, line) = self.next_token().ok_or_else(|| {
                    ImportError::malformed(path, Location::Line(last), "unexpected end of file")
                })?;
                let v = tok.parse::<f64>().map_err(|_| {
                    ImportError::malformed(
                        path,
                        Location::Line(line),
                        format!("bad number `{tok}`"),
                    )
                })?;
                if t.is_int() && v.fract() != 0.0 {
                    return Err(ImportError::malformed(
                        path,
                        Location::Line(line),
                        format!("`{tok}` is not an integer"),
                    ));
                }
                Ok((v, Location::Line(line)))
            }
            e => {
                let n = t.size();
                let at = self.pos;
                let s = self.bytes.get(at..at + n).ok_or_else(|| {
                    ImportError::malformed(
                        self.path,
                        Location::Byte(at as u64),
                        "unexpected end of file in the binary PLY body",
                    )
                })?;
                self.pos += n;
                let mut b = [0u8; 8];
                b[..n].copy_from_slice(s);
                if e == Encoding::Big {
                    b[..n].reverse();
                }
                let v = match t {
                    Scalar::I8 => f64::from(b[0] as i8),
                    Scalar::U8 => f64::from(b[0]),
                    Scalar::I16 => f64::from(i16::from_le_bytes([b[0], b[1]])),
                    Scalar::U16 => f64::from(u16::from_le_bytes([b[0], b[1]])),
                    Scalar::I32 => f64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                    Scalar::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                    Scalar::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                    Scalar::F64 => f64::from_le_bytes(b),
                };
                Ok((v, Location::Byte(at as u64)))
            }
        }
    }

    /// A list length or an index: a whole number in `0..=u32::MAX`.
    fn index(&mut self, t: Scalar, what: &str) -> Result<u32, ImportError> {
        let (v, loc) = self.value_at(t)?;
        if v.fract() == 0.0 && (0.0..=f64::from(u32::MAX)).contains(&v) {
            Ok(v as u32)
        } else {
            Err(ImportError::malformed(
                self.path,
                loc,
                format!("bad {what} {v}"),
            ))
        }
    }

    /// Checks that `el.count` instances can fit in what is left.
    fn check(&self, el: &Element) -> Result<usize, ImportError> {
        let min_each: u64 = el
            .props
            .iter()
            .map(|p| match (self.encoding, &p.kind) {
                (Encoding::Ascii, _) => 2,
                (_, Kind::Scalar(t)) => t.size() as u64,
                (_, Kind::List { count, .. }) => count.size() as u64,
            })
            .sum();
        let slack = usize::from(self.encoding == Encoding::Ascii);
        check_count(
            self.path,
            Location::Line(el.line),
            &format!("element `{}`", el.name),
            el.count,
            min_each,
            self.remaining() + slack,
        )
    }
}

/// Groups the named scalar columns into fields: `nx ny nz` → `normals`, `red green blue
/// [alpha]` → `colors`, the rest one field each.
fn fields(path: &Path, mut cols: Vec<(String, Vec<f32>)>) -> Result<Vec<Field>, ImportError> {
    let mesh = |source: MeshError| ImportError::Mesh {
        path: path.to_path_buf(),
        source,
    };
    let mut out = Vec::new();
    for (name, group) in [
        ("normals", &["nx", "ny", "nz"][..]),
        ("colors", &["red", "green", "blue", "alpha"][..]),
    ] {
        let mut found: Vec<usize> = group
            .iter()
            .map_while(|g| cols.iter().position(|(n, _)| n == g))
            .collect();
        if found.len() < 3 {
            continue;
        }
        let n = cols[found[0]].1.len();
        let mut v = Vec::with_capacity(n * found.len());
        for i in 0..n {
            for &c in &found {
                v.push(cols[c].1[i]);
            }
        }
        out.push(Field::new(name, found.len(), v).map_err(mesh)?);
        found.sort_unstable();
        for c in found.into_iter().rev() {
            cols.remove(c);
        }
    }
    for (name, v) in cols {
        out.push(Field::scalar(name, v).map_err(mesh)?);
    }
    Ok(out)
}

/// Reads a PLY file's bytes.
///
/// # Errors
/// [`ImportError::Malformed`] naming the header line, or the body's line (ASCII) or byte
/// offset (binary), for anything that does not follow the format; [`ImportError::Mesh`] when
/// a face refers to a missing vertex.
pub fn read(path: &Path, bytes: &[u8]) -> Result<Dataset, ImportError> {
    let header = parse_header(path, bytes)?;
    let vi = header
        .elements
        .iter()
        .position(|e| e.name == "vertex")
        .ok_or_else(|| bad(path, header.lines, "the PLY header has no `element vertex`"))?;
    for axis in ["x", "y", "z"] {
        let ok = header.elements[vi]
            .props
            .iter()
            .any(|p| p.name == axis && matches!(p.kind, Kind::Scalar(_)));
        if !ok {
            return Err(bad(
                path,
                header.elements[vi].line,
                format!("`element vertex` has no scalar property `{axis}`"),
            ));
        }
    }
    let mut body = Body {
        path,
        bytes,
        pos: header.body,
        encoding: header.encoding,
        line: header.lines + 1,
    };
    let mut mesh = MixedMesh::new();
    let mut point_cols: Vec<(String, Vec<f32>)> = Vec::new();
    let mut cell_cols: Vec<(String, Vec<f32>)> = Vec::new();
    let mut seen_vertex = false;
    let mut seen_face = false;
    let mut list = Vec::new();
    let merr = |source| ImportError::Mesh {
        path: path.to_path_buf(),
        source,
    };
    for el in &header.elements {
        if el.props.is_empty() {
            continue;
        }
        let count = body.check(el)?;
        let is_vertex = el.name == "vertex" && !seen_vertex;
        let face_list = (el.name == "face" && !seen_face)
            .then(|| {
                el.props.iter().position(|p| {
                    matches!(p.kind, Kind::List { .. })
                        && (p.name == "vertex_indices" || p.name == "vertex_index")
                })
            })
            .flatten();
        if el.name == "face" && !seen_face && face_list.is_none() {
            log::warn!(
                "{}: `element face` has no `vertex_indices` list; faces skipped",
                path.display()
            );
        }
        // Scalar columns kept for this element: (property index, column index).
        let keep_scalars = is_vertex || face_list.is_some();
        let mut cols: Vec<(String, Vec<f32>)> = Vec::new();
        let mut col_of = vec![usize::MAX; el.props.len()];
        let mut xyz = [usize::MAX; 3];
        if keep_scalars {
            for (k, p) in el.props.iter().enumerate() {
                if let Kind::Scalar(_) = p.kind {
                    if is_vertex {
                        if let Some(a) = ["x", "y", "z"].iter().position(|&a| a == p.name) {
                            xyz[a] = k;
                            continue;
                        }
                    }
                    col_of[k] = cols.len();
                    cols.push((p.name.clone(), Vec::with_capacity(count)));
                }
            }
        }
        if is_vertex {
            mesh.points.reserve(count);
        }
        if face_list.is_some() {
            mesh.types.reserve(count);
            mesh.offsets.reserve(count);
        }
        for _ in 0..count {
            let mut p = [0.0f64; 3];
            let mut face_ok = true;
            for (k, prop) in el.props.iter().enumerate() {
                match prop.kind {
                    Kind::Scalar(t) => {
                        let v = body.value(t)?;
                        if let Some(a) = xyz.iter().position(|&x| x == k) {
                            p[a] = v;
                        } else if let Some(c) = cols.get_mut(col_of[k]) {
                            c.1.push(v as f32);
                        }
                    }
                    Kind::List { count: ct, item } => {
                        let n = body.index(ct, "list length")?;
                        if Some(k) == face_list {
                            list.clear();
                            for _ in 0..n {
                                list.push(body.index(item, "vertex index")?);
                            }
                            match crate::io::off::polygon_type(list.len()) {
                                Some(t) => mesh.push_cell(t, &list).map_err(merr)?,
                                None => face_ok = false,
                            }
                        } else {
                            for _ in 0..n {
                                body.value(item)?;
                            }
                        }
                    }
                }
            }
            if is_vertex {
                mesh.points.push(p);
            }
            if !face_ok {
                // Drop this face's scalar values too, so that cell fields stay aligned.
                for c in &mut cols {
                    c.1.truncate(mesh.types.len());
                }
            }
        }
        if is_vertex {
            seen_vertex = true;
            point_cols = cols;
        } else if face_list.is_some() {
            seen_face = true;
            let dropped = count - mesh.types.len();
            if dropped > 0 {
                log::warn!("{}: {dropped} empty faces dropped", path.display());
            }
            cell_cols = cols;
        } else {
            log::debug!("{}: element `{}` skipped", path.display(), el.name);
        }
    }
    let trailing = match header.encoding {
        Encoding::Ascii => body.next_token().is_some(),
        _ => body.remaining() > 0,
    };
    if trailing {
        log::warn!(
            "{}: data after the last PLY element ignored ({})",
            path.display(),
            body.loc()
        );
    }
    // A header may name thousands of properties: add their fields in linear time.
    let mut pd = FieldSet::new();
    pd.insert_all(fields(path, point_cols)?);
    let mut cd = FieldSet::new();
    cd.insert_all(fields(path, cell_cols)?);
    mesh.point_data = pd;
    mesh.cell_data = cd;
    mesh.check().map_err(merr)?;
    Ok(Dataset::Unstructured(mesh))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cells::CellType;

    fn mesh(r: Result<Dataset, ImportError>) -> Result<MixedMesh, String> {
        match r {
            Ok(Dataset::Unstructured(m)) => Ok(m),
            Ok(_) => Err("not unstructured".into()),
            Err(e) => Err(e.to_string()),
        }
    }

    const ASCII: &str = "ply\nformat ascii 1.0\ncomment hi\nelement vertex 4\n\
        property float x\nproperty float y\nproperty double z\nproperty uchar red\n\
        property uchar green\nproperty uchar blue\nproperty float quality\n\
        element edge 1\nproperty int vertex1\nproperty int vertex2\n\
        element face 2\nproperty list uchar int vertex_indices\nproperty int flags\n\
        end_header\n\
        0 0 0 255 0 0 0.5\n1 0 0 0 255 0 1.5\n0 1 0 0 0 255 2.5\n1 1 0.25 1 2 3 3.5\n\
        0 1\n3 0 1 2 7\n4 0 1 3 2 8\n";

    #[test]
    fn ascii_fields() -> Result<(), String> {
        let m = mesh(read(Path::new("a.ply"), ASCII.as_bytes()))?;
        assert_eq!(m.points.len(), 4);
        assert_eq!(m.points[3], [1.0, 1.0, 0.25]);
        assert_eq!(m.types, vec![CellType::Triangle, CellType::Quad]);
        assert_eq!(m.cell(1), &[0, 1, 3, 2]);
        let c = m.point_data.get("colors").ok_or("no colors")?;
        assert_eq!(c.components(), 3);
        assert_eq!(c.tuple(3), &[1.0, 2.0, 3.0]);
        assert_eq!(
            m.point_data.get("quality").map(|f| f.values()[2]),
            Some(2.5)
        );
        assert_eq!(
            m.cell_data.get("flags").map(|f| f.values().to_vec()),
            Some(vec![7.0, 8.0])
        );
        Ok(())
    }

    fn encode_binary(big: bool) -> Vec<u8> {
        let mut v =
            format!(
            "ply\r\nformat {} 1.0\r\nelement vertex 3\r\nproperty double x\r\nproperty float y\r\n\
             property short z\r\nproperty list uchar float junk\r\nelement material 2\r\n\
             property list ushort uchar name\r\nelement face 1\r\n\
             property list uchar uint vertex_index\r\nend_header\r\n",
            if big { "binary_big_endian" } else { "binary_little_endian" }
        )
            .into_bytes();
        macro_rules! put {
            ($x:expr) => {
                if big {
                    v.extend($x.to_be_bytes())
                } else {
                    v.extend($x.to_le_bytes())
                }
            };
        }
        for i in 0..3i16 {
            put!(f64::from(i) + 0.5);
            put!(f32::from(i) * 2.0);
            put!(-i);
            put!(1u8);
            put!(9.0f32);
        }
        for _ in 0..2 {
            put!(3u16);
            v.extend(b"abc");
        }
        put!(3u8);
        for i in [2u32, 1, 0] {
            put!(i);
        }
        v
    }

    #[test]
    fn binary_both_orders() -> Result<(), String> {
        for big in [false, true] {
            let m = mesh(read(Path::new("b.ply"), &encode_binary(big)))?;
            assert_eq!(
                m.points,
                vec![[0.5, 0.0, 0.0], [1.5, 2.0, -1.0], [2.5, 4.0, -2.0]]
            );
            assert_eq!(m.cell(0), &[2, 1, 0]);
            assert!(m.point_data.is_empty());
        }
        Ok(())
    }

    fn err(bytes: &[u8]) -> String {
        mesh(read(Path::new("bad.ply"), bytes))
            .err()
            .unwrap_or_default()
    }

    #[test]
    fn malformed() {
        let b = encode_binary(false);
        for cut in [0, 3, 40, b.len() - 30, b.len() - 1] {
            let e = err(&b[..cut]);
            assert!(e.contains("bad.ply"), "cut {cut}: {e}");
        }
        let huge = ASCII.replace("element vertex 4", "element vertex 1000000000000");
        assert!(err(huge.as_bytes()).contains("line 4"));
        let bad_num = ASCII.replace("1 0 0 0 255 0 1.5", "1 0 x 0 255 0 1.5");
        assert!(
            err(bad_num.as_bytes()).contains("line 20"),
            "{}",
            err(bad_num.as_bytes())
        );
        let bad_idx = ASCII.replace("3 0 1 2 7", "3 0 1 9 7");
        assert!(err(bad_idx.as_bytes()).contains("point 9"));
        let neg = ASCII.replace("3 0 1 2 7", "3 0 -1 2 7");
        assert!(
            err(neg.as_bytes()).contains("line 24"),
            "{}",
            err(neg.as_bytes())
        );
        assert!(err(b"plyx\n").contains("line 1"));
        assert!(
            err(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n")
                .contains("`y`")
        );
        assert!(
            err(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty flt x\n").contains("line 4")
        );
        let huge_list = ASCII.replace("3 0 1 2 7", "4000000000 0 1 2 7");
        assert!(err(huge_list.as_bytes()).contains("bad.ply"));
    }
}
