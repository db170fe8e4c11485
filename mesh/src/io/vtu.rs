//! VTK XML `.vtu` (unstructured grid) and `.vtp` (poly data): reader and `.vtu` writer.
//!
//! # Reading
//! Every encoding VTK writes is read: `format="ascii"`, `"binary"` (inline base64, the header
//! either encoded on its own or in one stream with the data) and `"appended"`, with
//! `<AppendedData encoding="raw">` (ParaView's default; the blob after the `_` marker is not
//! text, so only the XML before it is parsed) or `encoding="base64"`. Blocks compressed with
//! `vtkZLibDataCompressor` or `vtkLZ4DataCompressor` are decompressed in parallel, each block
//! straight into the output array; `vtkLZMADataCompressor` is refused with a clear error.
//! Headers are `UInt32` (also when `header_type` is absent) or `UInt64`, little- or big-endian.
//!
//! Pieces are concatenated. Poly data cells come out in VTK's cell order, verts, lines, polys,
//! strips, as vertex/poly-vertex, line/poly-line, triangle/quad/polygon and triangle-strip cells.
//! Point and cell arrays become [`Field`]s (any component count, integers as f32); string
//! arrays, `<FieldData>` and `<InformationKey>`s are skipped. Polyhedron cells (VTK type 42)
//! are refused, naming the cell.
//!
//! # Writing
//! [`write()`] writes one piece, appended raw binary with zlib-compressed blocks of 32 768 bytes
//! (`header_type="UInt64"`): Float64 points, Int64 connectivity and offsets, UInt8 types and
//! every point and cell field as Float32 with its `NumberOfComponents`. With
//! [`WriteOptions::ascii`] it writes `format="ascii"` instead, with numbers that read back
//! bit-exactly.

use std::borrow::Cow;
use std::io::Write;
use std::ops::Range;
use std::path::Path;

use base64::engine::general_purpose::{GeneralPurpose, GeneralPurposeConfig};
use base64::engine::DecodePaddingMode;
use base64::Engine as _;
use quick_xml::events::{BytesStart, Event};
use quick_xml::reader::Reader;
use rayon::iter::{IntoParallelIterator, ParallelIterator};

use crate::cells::{CellType, MixedMesh};
use crate::error::{ImportError, Location};
use crate::field::{Field, FieldSet};
use crate::io::{check_count, Dataset, WriteOptions};
use crate::tetmesh::TetMesh;

/// How much larger than its compressed size a block may claim to be (zlib's limit is about
/// 1032:1; LZ4's is lower).
const MAX_RATIO: u64 = 1032;

/// Uncompressed data is converted in chunks of this many bytes (a multiple of 3, for base64,
/// and of every element size), so that it is converted in parallel too.
const RAW_CHUNK: usize = 3 * 8 * 8192;

/// The block size the writer compresses with.
const WRITE_BLOCK: usize = 32_768;

/// The writer's zlib level: on the 1M-tet ball, level 3 gives files within 1 % of level 6's
/// size in under half the time.
const ZLIB_LEVEL: u32 = 3;

/// A lenient standard-alphabet base64 engine: padding optional, trailing bits allowed.
const B64: GeneralPurpose = GeneralPurpose::new(
    &base64::alphabet::STANDARD,
    GeneralPurposeConfig::new()
        .with_decode_padding_mode(DecodePaddingMode::Indifferent)
        .with_decode_allow_trailing_bits(true),
);

// ---------------------------------------------------------------------------------------------
// Context and messages

/// The file being read, for messages.
struct Ctx<'a> {
    path: &'a Path,
    bytes: &'a [u8],
}

impl Ctx<'_> {
    /// The 1-based line of byte `pos`.
    fn line_of(&self, pos: usize) -> u64 {
        let end = pos.min(self.bytes.len());
        let nl = self
            .bytes
            .get(..end)
            .map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count());
        nl as u64 + 1
    }

    fn at_line(&self, pos: usize, reason: impl Into<String>) -> ImportError {
        ImportError::malformed(self.path, Location::Line(self.line_of(pos)), reason)
    }

    fn unsupported_at(&self, pos: usize, what: impl Into<String>) -> ImportError {
        ImportError::unsupported(self.path, Location::Line(self.line_of(pos)), what)
    }

    fn at_byte(&self, pos: usize, reason: impl Into<String>) -> ImportError {
        ImportError::malformed(self.path, Location::Byte(pos as u64), reason)
    }

    fn mesh_err(&self, source: crate::error::MeshError) -> ImportError {
        ImportError::Mesh {
            path: self.path.to_path_buf(),
            source,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Data types and conversion

/// A DataArray's scalar type.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum DType {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
}

impl DType {
    /// The type named by a `type` attribute, with the old names VTK once wrote.
    fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "Int8" | "Char" | "SignedChar" => Self::I8,
            "UInt8" | "UnsignedChar" | "UChar" => Self::U8,
            "Int16" | "Short" => Self::I16,
            "UInt16" | "UnsignedShort" | "UShort" => Self::U16,
            "Int32" | "Int" => Self::I32,
            "UInt32" | "UnsignedInt" | "UInt" => Self::U32,
            "Int64" | "LongLong" | "IdType" => Self::I64,
            "UInt64" | "UnsignedLongLong" => Self::U64,
            "Float32" | "Float" => Self::F32,
            "Float64" | "Double" => Self::F64,
            _ => return None,
        })
    }

    const fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::I64 | Self::U64 | Self::F64 => 8,
        }
    }

    const fn is_float(self) -> bool {
        matches!(self, Self::F32 | Self::F64)
    }

    const fn is_signed(self) -> bool {
        matches!(self, Self::I8 | Self::I16 | Self::I32 | Self::I64)
    }
}

/// A type the reader converts into, with a validity flag for each conversion.
trait Elem: Copy + Default + Send + Sync {
    fn from_i64(v: i64) -> (Self, bool);
    fn from_u64(v: u64) -> (Self, bool);
    fn from_f64(v: f64) -> (Self, bool);
    fn from_f32(v: f32) -> (Self, bool) {
        Self::from_f64(f64::from(v))
    }
}

impl Elem for f64 {
    #[allow(clippy::cast_precision_loss)]
    fn from_i64(v: i64) -> (Self, bool) {
        (v as f64, true)
    }
    #[allow(clippy::cast_precision_loss)]
    fn from_u64(v: u64) -> (Self, bool) {
        (v as f64, true)
    }
    fn from_f64(v: f64) -> (Self, bool) {
        (v, true)
    }
}

impl Elem for f32 {
    #[allow(clippy::cast_precision_loss)]
    fn from_i64(v: i64) -> (Self, bool) {
        (v as f32, true)
    }
    #[allow(clippy::cast_precision_loss)]
    fn from_u64(v: u64) -> (Self, bool) {
        (v as f32, true)
    }
    #[allow(clippy::cast_possible_truncation)]
    fn from_f64(v: f64) -> (Self, bool) {
        (v as f32, true)
    }
    fn from_f32(v: f32) -> (Self, bool) {
        (v, true)
    }
}

macro_rules! int_elem {
    ($t:ty) => {
        impl Elem for $t {
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            fn from_i64(v: i64) -> (Self, bool) {
                (v as $t, v >= 0 && v <= <$t>::MAX as i64)
            }
            #[allow(clippy::cast_possible_truncation)]
            fn from_u64(v: u64) -> (Self, bool) {
                (v as $t, v <= <$t>::MAX as u64)
            }
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            fn from_f64(v: f64) -> (Self, bool) {
                (
                    v as $t,
                    v >= 0.0 && v <= f64::from(<$t>::MAX) && v.fract() == 0.0,
                )
            }
        }
    };
}
int_elem!(u32);
int_elem!(u8);

/// Converts `src` (values of `dt`, `out.len()` of them) into `out`. Returns whether every
/// value fitted the target type.
fn convert<T: Elem>(src: &[u8], dt: DType, be: bool, out: &mut [T]) -> bool {
    macro_rules! run {
        ($t:ty, $f:ident, $widen:expr) => {{
            const N: usize = std::mem::size_of::<$t>();
            let mut ok = true;
            if be {
                for (o, c) in out.iter_mut().zip(src.chunks_exact(N)) {
                    let mut a = [0u8; N];
                    a.copy_from_slice(c);
                    let (x, good) = T::$f($widen(<$t>::from_be_bytes(a)));
                    *o = x;
                    ok &= good;
                }
            } else {
                for (o, c) in out.iter_mut().zip(src.chunks_exact(N)) {
                    let mut a = [0u8; N];
                    a.copy_from_slice(c);
                    let (x, good) = T::$f($widen(<$t>::from_le_bytes(a)));
                    *o = x;
                    ok &= good;
                }
            }
            ok
        }};
    }
    match dt {
        DType::I8 => run!(i8, from_i64, i64::from),
        DType::U8 => run!(u8, from_u64, u64::from),
        DType::I16 => run!(i16, from_i64, i64::from),
        DType::U16 => run!(u16, from_u64, u64::from),
        DType::I32 => run!(i32, from_i64, i64::from),
        DType::U32 => run!(u32, from_u64, u64::from),
        DType::I64 => run!(i64, from_i64, std::convert::identity),
        DType::U64 => run!(u64, from_u64, std::convert::identity),
        DType::F32 => run!(f32, from_f32, std::convert::identity),
        DType::F64 => run!(f64, from_f64, std::convert::identity),
    }
}

// ---------------------------------------------------------------------------------------------
// The XML part

/// The kind of data set.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum Kind {
    Unstructured,
    Poly,
}

/// A compressor named by the `compressor` attribute.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Compressor {
    None,
    Zlib,
    Lz4,
    Lzma,
    Other(String),
}

/// Where a DataArray's values are.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Format {
    Ascii,
    Binary,
    Appended(usize),
}

/// A `<DataArray>` as the XML describes it.
#[derive(Debug)]
struct ArrayDesc<'a> {
    name: Option<String>,
    dtype: Option<DType>,
    type_name: String,
    is_string: bool,
    ncomp: usize,
    format: Format,
    /// Text children: (bytes, file offset).
    text: Vec<(&'a [u8], usize)>,
    /// File offset of the `<DataArray` tag.
    pos: usize,
}

/// The sections of a piece that hold arrays.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum Section {
    PointData,
    CellData,
    Points,
    Cells,
    Verts,
    Lines,
    Strips,
    Polys,
}

impl Section {
    fn from_name(n: &[u8]) -> Option<Self> {
        Some(match n {
            b"PointData" => Self::PointData,
            b"CellData" => Self::CellData,
            b"Points" => Self::Points,
            b"Cells" => Self::Cells,
            b"Verts" => Self::Verts,
            b"Lines" => Self::Lines,
            b"Strips" => Self::Strips,
            b"Polys" => Self::Polys,
            _ => return None,
        })
    }
}

/// A `<Piece>` as the XML describes it.
#[derive(Debug, Default)]
struct PieceDesc<'a> {
    pos: usize,
    npoints: u64,
    /// NumberOfCells, or for poly data [verts, lines, strips, polys].
    ncells: u64,
    npoly: [u64; 4],
    point_data: Vec<ArrayDesc<'a>>,
    cell_data: Vec<ArrayDesc<'a>>,
    points: Vec<ArrayDesc<'a>>,
    cells: Vec<ArrayDesc<'a>>,
    /// Verts, lines, strips, polys.
    poly: [Vec<ArrayDesc<'a>>; 4],
}

/// What the XML says.
struct Doc<'a> {
    kind: Kind,
    big_endian: bool,
    header_size: usize,
    compressor: Compressor,
    vtkfile_pos: usize,
    pieces: Vec<PieceDesc<'a>>,
    /// The appended blob (after the `_`), its file offset and whether it is base64.
    appended: Option<(&'a [u8], usize, bool)>,
}

/// The attributes of a tag, unescaped where they can be (VTK writes `&` unescaped in names).
fn attributes(
    ctx: &Ctx<'_>,
    e: &BytesStart<'_>,
    pos: usize,
) -> Result<Vec<(Vec<u8>, String)>, ImportError> {
    let mut out = Vec::new();
    for a in e.attributes() {
        let a = a.map_err(|err| ctx.at_line(pos, format!("bad XML attribute: {err}")))?;
        let v = match a.unescape_value() {
            Ok(v) => v.into_owned(),
            Err(_) => String::from_utf8_lossy(&a.value).into_owned(),
        };
        out.push((a.key.as_ref().to_vec(), v));
    }
    Ok(out)
}

fn attr<'v>(attrs: &'v [(Vec<u8>, String)], key: &str) -> Option<&'v str> {
    attrs
        .iter()
        .find(|(k, _)| k.as_slice() == key.as_bytes())
        .map(|(_, v)| v.trim())
}

fn attr_u64(
    ctx: &Ctx<'_>,
    attrs: &[(Vec<u8>, String)],
    key: &str,
    pos: usize,
) -> Result<Option<u64>, ImportError> {
    match attr(attrs, key) {
        None => Ok(None),
        Some(v) => v
            .parse::<u64>()
            .map(Some)
            .map_err(|_| ctx.at_line(pos, format!("{key}=\"{v}\" is not a non-negative integer"))),
    }
}

fn array_desc<'a>(
    ctx: &Ctx<'_>,
    attrs: &[(Vec<u8>, String)],
    pos: usize,
) -> Result<ArrayDesc<'a>, ImportError> {
    let type_name = attr(attrs, "type").unwrap_or("").to_string();
    let is_string = type_name == "String";
    let dtype = DType::parse(&type_name);
    let ncomp = attr_u64(ctx, attrs, "NumberOfComponents", pos)?.unwrap_or(1);
    if ncomp == 0 || ncomp > 1 << 20 {
        return Err(ctx.at_line(
            pos,
            format!("NumberOfComponents=\"{ncomp}\" is out of range"),
        ));
    }
    let format = match attr(attrs, "format").unwrap_or("ascii") {
        "ascii" => Format::Ascii,
        "binary" => Format::Binary,
        "appended" => {
            let off = attr_u64(ctx, attrs, "offset", pos)?
                .ok_or_else(|| ctx.at_line(pos, "appended DataArray without an offset"))?;
            Format::Appended(
                usize::try_from(off).map_err(|_| ctx.at_line(pos, "offset too large"))?,
            )
        }
        f => return Err(ctx.at_line(pos, format!("unknown DataArray format \"{f}\""))),
    };
    Ok(ArrayDesc {
        name: attr(attrs, "Name").map(str::to_string),
        dtype,
        type_name,
        is_string,
        ncomp: ncomp as usize,
        format,
        text: Vec::new(),
        pos,
    })
}

fn name_of(n: &[u8]) -> String {
    String::from_utf8_lossy(n).into_owned()
}

/// Parses the XML up to `<AppendedData>` (or the end).
#[allow(clippy::too_many_lines)]
fn parse_doc<'a>(ctx: &Ctx<'a>) -> Result<Doc<'a>, ImportError> {
    let bytes = ctx.bytes;
    let mut r = Reader::from_reader(bytes);
    r.config_mut().trim_text(false);
    let mut stack: Vec<Vec<u8>> = Vec::new();
    let mut doc = Doc {
        kind: Kind::Unstructured,
        big_endian: false,
        header_size: 4,
        compressor: Compressor::None,
        vtkfile_pos: 0,
        pieces: Vec::new(),
        appended: None,
    };
    let mut seen_root = false;
    let mut seen_dataset = false;
    let mut piece: Option<PieceDesc<'a>> = None;
    let mut section: Option<Section> = None;
    let mut array: Option<ArrayDesc<'a>> = None;
    loop {
        let pos = usize::try_from(r.buffer_position()).unwrap_or(usize::MAX);
        let ev = r.read_event().map_err(|e| {
            let at = usize::try_from(r.error_position()).unwrap_or(pos);
            ctx.at_line(at, format!("bad XML: {e}"))
        })?;
        let (start, empty) = match &ev {
            Event::Start(e) => (Some(e), false),
            Event::Empty(e) => (Some(e), true),
            _ => (None, false),
        };
        if let Some(e) = start {
            let name = e.name().as_ref().to_vec();
            let depth = stack.len();
            if name == b"AppendedData" {
                if depth != 1 {
                    return Err(ctx.at_line(pos, "<AppendedData> must be a child of <VTKFile>"));
                }
                let attrs = attributes(ctx, e, pos)?;
                let base64 = match attr(&attrs, "encoding").unwrap_or("raw") {
                    "raw" => false,
                    "base64" => true,
                    enc => {
                        return Err(
                            ctx.at_line(pos, format!("unknown AppendedData encoding \"{enc}\""))
                        )
                    }
                };
                if empty {
                    return Err(ctx.at_line(pos, "<AppendedData/> holds no data"));
                }
                let after = usize::try_from(r.buffer_position()).unwrap_or(usize::MAX);
                let rest = bytes.get(after..).unwrap_or(&[]);
                let skip = rest.iter().take_while(|b| b.is_ascii_whitespace()).count();
                if rest.get(skip) != Some(&b'_') {
                    return Err(
                        ctx.at_line(after, "<AppendedData> does not start with the '_' marker")
                    );
                }
                let blob_pos = after + skip + 1;
                let mut blob = bytes.get(blob_pos..).unwrap_or(&[]);
                if base64 {
                    let end = blob
                        .iter()
                        .position(|&b| b == b'<' || b.is_ascii_whitespace())
                        .unwrap_or(blob.len());
                    blob = blob.get(..end).unwrap_or(&[]);
                }
                doc.appended = Some((blob, blob_pos, base64));
                break;
            }
            match depth {
                0 => {
                    if name != b"VTKFile" {
                        return Err(ctx.at_line(
                            pos,
                            format!(
                                "not a VTK XML file: the root element is <{}>",
                                name_of(&name)
                            ),
                        ));
                    }
                    seen_root = true;
                    doc.vtkfile_pos = pos;
                    let attrs = attributes(ctx, e, pos)?;
                    match attr(&attrs, "type") {
                        Some("UnstructuredGrid") => doc.kind = Kind::Unstructured,
                        Some("PolyData") => doc.kind = Kind::Poly,
                        Some(t) => {
                            return Err(ctx.unsupported_at(
                                pos,
                                format!("VTK XML type \"{t}\" (tetvis reads UnstructuredGrid .vtu and PolyData .vtp)"),
                            ))
                        }
                        None => return Err(ctx.at_line(pos, "<VTKFile> has no type attribute")),
                    }
                    doc.big_endian = match attr(&attrs, "byte_order").unwrap_or("LittleEndian") {
                        "LittleEndian" => false,
                        "BigEndian" => true,
                        b => return Err(ctx.at_line(pos, format!("unknown byte_order \"{b}\""))),
                    };
                    doc.header_size = match attr(&attrs, "header_type").unwrap_or("UInt32") {
                        "UInt32" => 4,
                        "UInt64" => 8,
                        h => return Err(ctx.at_line(pos, format!("unknown header_type \"{h}\""))),
                    };
                    doc.compressor = match attr(&attrs, "compressor").unwrap_or("") {
                        "" => Compressor::None,
                        "vtkZLibDataCompressor" => Compressor::Zlib,
                        "vtkLZ4DataCompressor" => Compressor::Lz4,
                        "vtkLZMADataCompressor" => Compressor::Lzma,
                        c => Compressor::Other(c.to_string()),
                    };
                    if empty {
                        return Err(ctx.at_line(pos, "<VTKFile/> is empty"));
                    }
                }
                1 => {
                    let want: &[u8] = match doc.kind {
                        Kind::Unstructured => b"UnstructuredGrid",
                        Kind::Poly => b"PolyData",
                    };
                    if name == want {
                        seen_dataset = true;
                    }
                }
                2 if stack.get(1).map(Vec::as_slice)
                    == Some(match doc.kind {
                        Kind::Unstructured => b"UnstructuredGrid".as_slice(),
                        Kind::Poly => b"PolyData".as_slice(),
                    })
                    && name == b"Piece" =>
                {
                    let attrs = attributes(ctx, e, pos)?;
                    let mut p = PieceDesc {
                        pos,
                        npoints: attr_u64(ctx, &attrs, "NumberOfPoints", pos)?.unwrap_or(0),
                        ..PieceDesc::default()
                    };
                    match doc.kind {
                        Kind::Unstructured => {
                            p.ncells = attr_u64(ctx, &attrs, "NumberOfCells", pos)?.unwrap_or(0);
                        }
                        Kind::Poly => {
                            for (i, k) in [
                                "NumberOfVerts",
                                "NumberOfLines",
                                "NumberOfStrips",
                                "NumberOfPolys",
                            ]
                            .iter()
                            .enumerate()
                            {
                                let v = attr_u64(ctx, &attrs, k, pos)?.unwrap_or(0);
                                if let Some(slot) = p.npoly.get_mut(i) {
                                    *slot = v;
                                }
                            }
                        }
                    }
                    if empty {
                        doc.pieces.push(p);
                    } else {
                        piece = Some(p);
                    }
                }
                3 if !empty
                    && piece.is_some()
                    && stack.get(2).map(Vec::as_slice) == Some(b"Piece".as_slice()) =>
                {
                    section = Section::from_name(&name);
                }
                4 if section.is_some() && name == b"DataArray" => {
                    let attrs = attributes(ctx, e, pos)?;
                    let a = array_desc(ctx, &attrs, pos)?;
                    if empty {
                        if let (Some(p), Some(s)) = (piece.as_mut(), section) {
                            push_array(p, s, a);
                        }
                    } else {
                        array = Some(a);
                    }
                }
                _ => {}
            }
            if !empty {
                stack.push(name);
            }
            continue;
        }
        match ev {
            Event::End(e) => {
                let name = e.name().as_ref().to_vec();
                let depth = stack.len();
                stack.pop();
                match depth {
                    5 if name == b"DataArray" => {
                        if let (Some(p), Some(s), Some(a)) = (piece.as_mut(), section, array.take())
                        {
                            push_array(p, s, a);
                        }
                    }
                    4 => section = None,
                    3 if name == b"Piece" => {
                        if let Some(p) = piece.take() {
                            doc.pieces.push(p);
                        }
                    }
                    _ => {}
                }
            }
            Event::Text(t) if stack.len() == 5 => {
                if let (Some(a), Cow::Borrowed(b)) = (array.as_mut(), t.into_inner()) {
                    a.text.push((b, pos));
                }
            }
            Event::CData(t) if stack.len() == 5 => {
                if let (Some(a), Cow::Borrowed(b)) = (array.as_mut(), t.into_inner()) {
                    a.text.push((b, pos + 9));
                }
            }
            Event::Eof => {
                if !seen_root {
                    return Err(ctx.at_line(pos, "not a VTK XML file: no <VTKFile> element"));
                }
                if let Some(open) = stack.last() {
                    return Err(ctx.at_line(
                        pos,
                        format!("the file ends inside <{}> (truncated?)", name_of(open)),
                    ));
                }
                break;
            }
            _ => {}
        }
    }
    if !seen_dataset {
        return Err(ctx.at_line(
            doc.vtkfile_pos,
            format!(
                "no <{}> element inside <VTKFile>",
                match doc.kind {
                    Kind::Unstructured => "UnstructuredGrid",
                    Kind::Poly => "PolyData",
                }
            ),
        ));
    }
    Ok(doc)
}

fn push_array<'a>(p: &mut PieceDesc<'a>, s: Section, a: ArrayDesc<'a>) {
    match s {
        Section::PointData => p.point_data.push(a),
        Section::CellData => p.cell_data.push(a),
        Section::Points => p.points.push(a),
        Section::Cells => p.cells.push(a),
        Section::Verts => p.poly[0].push(a),
        Section::Lines => p.poly[1].push(a),
        Section::Strips => p.poly[2].push(a),
        Section::Polys => p.poly[3].push(a),
    }
}

// ---------------------------------------------------------------------------------------------
// Array plans: where each array's values are, and how many

/// A base64 text (starting at `start`, as one stream) or raw bytes.
enum Stream<'a> {
    Raw(&'a [u8]),
    B64(Cow<'a, [u8]>, usize),
}

/// One compressed (or stored) block of an array's data.
#[derive(Clone, Copy, Debug)]
struct Block {
    /// Byte range in the data stream (after `skip`).
    cstart: usize,
    clen: usize,
    /// Byte offset in the uncompressed data.
    ustart: usize,
    ulen: usize,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Codec {
    Stored,
    Zlib,
    Lz4,
}

/// A binary array ready to decode.
struct Binary<'a> {
    stream: Stream<'a>,
    /// The decoded-stream offset of the first data byte.
    skip: usize,
    codec: Codec,
    blocks: Vec<Block>,
    total: usize,
    /// File offset of the array's data, for messages.
    file_pos: usize,
    /// File offset of the first data byte when the stream is raw (exact positions).
    raw_data_pos: Option<usize>,
}

enum Source<'a> {
    Ascii(Vec<(&'a [u8], usize)>),
    Binary(Binary<'a>),
}

/// A planned array: its type, value count and where the values are.
struct Plan<'a> {
    what: String,
    dtype: DType,
    n: usize,
    source: Source<'a>,
    /// File offset of the `<DataArray` tag.
    pos: usize,
    big_endian: bool,
}

/// Reads `len` bytes at decoded offset `s` of a stream into `buf` (base64) or borrows them.
fn stream_bytes<'s>(
    stream: &'s Stream<'_>,
    s: usize,
    len: usize,
    buf: &'s mut Vec<u8>,
) -> Result<&'s [u8], &'static str> {
    let e = s.checked_add(len).ok_or("offset overflow")?;
    match stream {
        Stream::Raw(b) => b.get(s..e).ok_or("the data runs past the end of the file"),
        Stream::B64(text, start) => {
            let text = text
                .get(*start..)
                .ok_or("the data runs past the end of the file")?;
            let c0 = (s / 3) * 4;
            let c1 = e.div_ceil(3).saturating_mul(4).min(text.len());
            let chunk = text
                .get(c0..c1)
                .ok_or("the data runs past the end of the file")?;
            buf.clear();
            B64.decode_vec(chunk, buf)
                .map_err(|_| "invalid base64 data")?;
            let off = s - (s / 3) * 3;
            buf.get(off..off + len)
                .ok_or("the data runs past the end of the file")
        }
    }
}

/// An upper bound of the decoded bytes in a stream.
fn stream_len(stream: &Stream<'_>) -> usize {
    match stream {
        Stream::Raw(b) => b.len(),
        Stream::B64(t, start) => t.len().saturating_sub(*start).div_ceil(4) * 3,
    }
}

fn read_uint(b: &[u8], be: bool) -> u64 {
    match b.len() {
        4 => {
            let mut a = [0u8; 4];
            a.copy_from_slice(b);
            u64::from(if be {
                u32::from_be_bytes(a)
            } else {
                u32::from_le_bytes(a)
            })
        }
        8 => {
            let mut a = [0u8; 8];
            a.copy_from_slice(b);
            if be {
                u64::from_be_bytes(a)
            } else {
                u64::from_le_bytes(a)
            }
        }
        _ => 0,
    }
}

/// Whether text, trimmed, holds whitespace (then it must be compacted before decoding).
fn has_inner_space(t: &[u8]) -> bool {
    t.chunks(64)
        .any(|c| c.iter().fold(false, |acc, &b| acc | (b <= b' ')))
}

fn trim(t: &[u8]) -> (&[u8], usize) {
    let lead = t.iter().take_while(|b| b.is_ascii_whitespace()).count();
    let rest = t.get(lead..).unwrap_or(&[]);
    let tail = rest
        .iter()
        .rev()
        .take_while(|b| b.is_ascii_whitespace())
        .count();
    (rest.get(..rest.len() - tail).unwrap_or(&[]), lead)
}

impl<'a> Doc<'a> {
    /// Plans the array `a`: reads its header and checks its size against the bytes there.
    fn plan(&self, ctx: &Ctx<'_>, a: &ArrayDesc<'a>, what: &str) -> Result<Plan<'a>, ImportError> {
        let dtype = a.dtype.ok_or_else(|| {
            ctx.unsupported_at(a.pos, format!("{what}: data type \"{}\"", a.type_name))
        })?;
        let what = what.to_string();
        let es = dtype.size();
        let (stream, file_pos, raw_data_base) = match &a.format {
            Format::Ascii => {
                let n = count_tokens(&a.text);
                return Ok(Plan {
                    what,
                    dtype,
                    n,
                    source: Source::Ascii(a.text.clone()),
                    pos: a.pos,
                    big_endian: self.big_endian,
                });
            }
            Format::Binary => {
                let (text, pos): (Cow<'a, [u8]>, usize) = match a.text.as_slice() {
                    [] => (Cow::Borrowed(&[][..]), a.pos),
                    [(t, p)] => {
                        let (t, lead) = trim(t);
                        if has_inner_space(t) {
                            (
                                Cow::Owned(t.iter().copied().filter(|b| *b > b' ').collect()),
                                p + lead,
                            )
                        } else {
                            (Cow::Borrowed(t), p + lead)
                        }
                    }
                    many => {
                        let p = many.first().map_or(a.pos, |x| x.1);
                        let v: Vec<u8> = many
                            .iter()
                            .flat_map(|(t, _)| t.iter().copied())
                            .filter(|b| *b > b' ')
                            .collect();
                        (Cow::Owned(v), p)
                    }
                };
                (Stream::B64(text, 0), pos, None)
            }
            Format::Appended(off) => {
                let (blob, blob_pos, base64) = self.appended.ok_or_else(|| {
                    ctx.at_line(
                        a.pos,
                        format!("{what}: format=\"appended\" but the file has no <AppendedData>"),
                    )
                })?;
                if *off > blob.len() {
                    return Err(ctx.at_line(
                        a.pos,
                        format!(
                            "{what}: offset {off} is past the end of the appended data ({} bytes; truncated?)",
                            blob.len()
                        ),
                    ));
                }
                if base64 {
                    (Stream::B64(Cow::Borrowed(blob), *off), blob_pos + off, None)
                } else {
                    let b = blob.get(*off..).unwrap_or(&[]);
                    (Stream::Raw(b), blob_pos + off, Some(blob_pos + off))
                }
            }
        };
        if matches!(&stream, Stream::B64(t, 0) if t.is_empty()) {
            // An empty inline array (no header at all): no values.
            return Ok(Plan {
                what,
                dtype,
                n: 0,
                source: Source::Ascii(Vec::new()),
                pos: a.pos,
                big_endian: self.big_endian,
            });
        }
        let be = self.big_endian;
        let hs = self.header_size;
        let err = |reason: String| ctx.at_byte(file_pos, format!("{what}: {reason}"));
        let mut buf = Vec::new();
        let first = read_uint(
            stream_bytes(&stream, 0, hs, &mut buf).map_err(|e| err(format!("header: {e}")))?,
            be,
        );
        let codec = match &self.compressor {
            Compressor::None => Codec::Stored,
            Compressor::Zlib => Codec::Zlib,
            Compressor::Lz4 => Codec::Lz4,
            Compressor::Lzma => {
                return Err(ImportError::unsupported(
                    ctx.path,
                    Location::Byte(file_pos as u64),
                    format!("{what}: vtkLZMADataCompressor (LZMA-compressed data); re-save the file with zlib or no compression"),
                ))
            }
            Compressor::Other(c) => {
                return Err(ImportError::unsupported(
                    ctx.path,
                    Location::Byte(file_pos as u64),
                    format!("{what}: compressor \"{c}\""),
                ))
            }
        };
        let avail = stream_len(&stream);
        // Header: one integer, or [nblocks, blocksize, lastsize, csize...].
        let (hlen, header) = if codec == Codec::Stored {
            (hs, vec![first])
        } else {
            let nb = check_count(
                ctx.path,
                Location::Byte(file_pos as u64),
                &format!("{what}: compressed blocks"),
                first,
                hs as u64,
                avail,
            )?;
            let hlen = (nb + 3) * hs;
            let hb = stream_bytes(&stream, 0, hlen, &mut buf)
                .map_err(|e| err(format!("compression header: {e}")))?;
            (
                hlen,
                hb.chunks_exact(hs)
                    .map(|c| read_uint(c, be))
                    .collect::<Vec<u64>>(),
            )
        };
        // Data after the header: the same base64 stream, or a stream of its own.
        let (stream, skip) = match stream {
            Stream::Raw(b) => (Stream::Raw(b.get(hlen..).unwrap_or(&[])), 0),
            Stream::B64(text, start) => {
                let quads = hlen.div_ceil(3) * 4;
                let separate = hlen % 3 == 0 || text.get(start + quads - 1) == Some(&b'=');
                if separate {
                    (Stream::B64(text, start + quads), 0)
                } else {
                    (Stream::B64(text, start), hlen)
                }
            }
        };
        let avail = stream_len(&stream).saturating_sub(skip);
        let raw_data_pos = raw_data_base.map(|p| p + hlen);
        let mut blocks = Vec::new();
        let total;
        if codec == Codec::Stored {
            let n = header.first().copied().unwrap_or(0);
            total = check_count(
                ctx.path,
                Location::Byte(file_pos as u64),
                &format!("{what}: data bytes"),
                n,
                1,
                avail,
            )?;
            let mut u = 0;
            while u < total {
                let l = RAW_CHUNK.min(total - u);
                blocks.push(Block {
                    cstart: u,
                    clen: l,
                    ustart: u,
                    ulen: l,
                });
                u += l;
            }
        } else {
            let (nb, bs, last) = match header.as_slice() {
                [nb, bs, last, ..] => (*nb, *bs, *last),
                _ => return Err(err("compression header is cut short".into())),
            };
            if nb > 0 && (bs == 0 || last > bs) {
                return Err(err(format!(
                    "bad compression header: block size {bs}, last block size {last}"
                )));
            }
            let sizes = header.get(3..).unwrap_or(&[]);
            let mut c: usize = 0;
            let mut u: u64 = 0;
            let mut claimed: u64 = 0;
            blocks.reserve(sizes.len());
            for (i, &cs) in sizes.iter().enumerate() {
                let ul = if i + 1 == sizes.len() && last != 0 {
                    last
                } else {
                    bs
                };
                let cl = usize::try_from(cs)
                    .map_err(|_| err(format!("block {i}: size {cs} too large")))?;
                if ul > cs.saturating_mul(MAX_RATIO).saturating_add(64) {
                    return Err(err(format!(
                        "block {i} claims {ul} bytes from {cs} compressed bytes, more than compression allows"
                    )));
                }
                let ce = c.checked_add(cl).filter(|&e| e <= avail).ok_or_else(|| {
                    err(format!(
                        "block {i} runs past the end of the data ({avail} bytes; truncated?)"
                    ))
                })?;
                let ulen = usize::try_from(ul).map_err(|_| err("block too large".into()))?;
                let ustart = usize::try_from(u).map_err(|_| err("data too large".into()))?;
                blocks.push(Block {
                    cstart: c,
                    clen: cl,
                    ustart,
                    ulen,
                });
                c = ce;
                u = u.saturating_add(ul);
                claimed = claimed.saturating_add(cs);
            }
            let cap = usize::try_from(claimed.saturating_mul(MAX_RATIO).saturating_add(64 * nb))
                .unwrap_or(usize::MAX);
            total = check_count(
                ctx.path,
                Location::Byte(file_pos as u64),
                &format!("{what}: uncompressed bytes"),
                u,
                1,
                cap,
            )?;
        }
        if total % es != 0 {
            return Err(err(format!(
                "{total} data bytes are not a whole number of {}-byte values",
                es
            )));
        }
        Ok(Plan {
            what,
            dtype,
            n: total / es,
            source: Source::Binary(Binary {
                stream,
                skip,
                codec,
                blocks,
                total,
                file_pos,
                raw_data_pos,
            }),
            pos: a.pos,
            big_endian: be,
        })
    }
}

fn count_tokens(text: &[(&[u8], usize)]) -> usize {
    let mut n = 0;
    for (t, _) in text {
        let mut prev_space = true;
        for &b in *t {
            let space = b <= b' ';
            n += usize::from(prev_space && !space);
            prev_space = space;
        }
    }
    n
}

// ---------------------------------------------------------------------------------------------
// Decoding

/// Per-worker buffers.
struct Scratch {
    text: Vec<u8>,
    data: Vec<u8>,
    zlib: flate2::Decompress,
}

impl Scratch {
    fn new() -> Self {
        Self {
            text: Vec::new(),
            data: Vec::new(),
            zlib: flate2::Decompress::new(true),
        }
    }
}

/// Why a block failed.
enum BlockError {
    Stream(&'static str),
    Inflate(String),
    Value,
}

fn decode_block<T: Elem>(
    b: &Binary<'_>,
    blk: Block,
    dt: DType,
    be: bool,
    out: &mut [T],
    scr: &mut Scratch,
) -> Result<(), BlockError> {
    let Scratch { text, data, zlib } = scr;
    let input =
        stream_bytes(&b.stream, b.skip + blk.cstart, blk.clen, text).map_err(BlockError::Stream)?;
    let bytes: &[u8] = match b.codec {
        Codec::Stored => input,
        Codec::Zlib => {
            data.clear();
            data.resize(blk.ulen + 1, 0);
            zlib.reset(true);
            let st = zlib
                .decompress(input, data, flate2::FlushDecompress::Finish)
                .map_err(|e| BlockError::Inflate(format!("corrupt zlib data: {e}")))?;
            let got = usize::try_from(zlib.total_out()).unwrap_or(usize::MAX);
            if st != flate2::Status::StreamEnd || got != blk.ulen {
                return Err(BlockError::Inflate(if got > blk.ulen {
                    format!(
                        "a block inflates to more than the {} bytes its header says",
                        blk.ulen
                    )
                } else {
                    format!(
                        "a block inflates to {got} bytes, its header says {} (corrupt or cut short)",
                        blk.ulen
                    )
                }));
            }
            data.get(..blk.ulen).unwrap_or(&[])
        }
        Codec::Lz4 => {
            data.clear();
            data.resize(blk.ulen, 0);
            let got = lz4_flex::block::decompress_into(input, data)
                .map_err(|e| BlockError::Inflate(format!("corrupt LZ4 data: {e}")))?;
            if got != blk.ulen {
                return Err(BlockError::Inflate(format!(
                    "an LZ4 block gives {got} bytes, its header says {}",
                    blk.ulen
                )));
            }
            data.as_slice()
        }
    };
    if convert(bytes, dt, be, out) {
        Ok(())
    } else {
        Err(BlockError::Value)
    }
}

impl Plan<'_> {
    /// Decodes the values into `out` (`self.n` of them). `range` names the target type for
    /// messages about values that do not fit it.
    fn decode<T: Elem>(
        &self,
        ctx: &Ctx<'_>,
        out: &mut [T],
        range: &str,
    ) -> Result<(), ImportError> {
        if out.len() != self.n {
            return Err(ctx.at_line(
                self.pos,
                format!("{}: {} values, expected {}", self.what, self.n, out.len()),
            ));
        }
        match &self.source {
            Source::Ascii(text) => parse_ascii(ctx, self, text, out, range),
            Source::Binary(b) => self.decode_binary(ctx, b, out, range),
        }
    }

    fn decode_binary<T: Elem>(
        &self,
        ctx: &Ctx<'_>,
        b: &Binary<'_>,
        out: &mut [T],
        range: &str,
    ) -> Result<(), ImportError> {
        let es = self.dtype.size();
        let (dt, be) = (self.dtype, self.big_endian);
        let aligned = b
            .blocks
            .iter()
            .all(|k| k.ustart % es == 0 && k.ulen % es == 0);
        let result = if aligned {
            let mut jobs: Vec<(usize, Block, &mut [T])> = Vec::with_capacity(b.blocks.len());
            let mut rest = out;
            for (i, k) in b.blocks.iter().enumerate() {
                let (head, tail) = rest.split_at_mut_checked(k.ulen / es).ok_or_else(|| {
                    ctx.at_byte(
                        b.file_pos,
                        format!("{}: block sizes do not add up", self.what),
                    )
                })?;
                jobs.push((i, *k, head));
                rest = tail;
            }
            if jobs.len() == 1 {
                let mut scr = Scratch::new();
                jobs.into_iter().try_for_each(|(i, k, o)| {
                    decode_block(b, k, dt, be, o, &mut scr).map_err(|e| (i, e))
                })
            } else {
                jobs.into_par_iter()
                    .try_for_each_init(Scratch::new, |scr, (i, k, o)| {
                        decode_block(b, k, dt, be, o, scr).map_err(|e| (i, e))
                    })
            }
        } else {
            // Blocks that split values: inflate everything, then convert.
            let mut all = vec![0u8; b.total];
            let mut scr = Scratch::new();
            let mut r = Ok(());
            for (i, k) in b.blocks.iter().enumerate() {
                let dst = all.get_mut(k.ustart..k.ustart + k.ulen).unwrap_or(&mut []);
                if let Err(e) = decode_block(b, *k, DType::U8, false, dst, &mut scr) {
                    r = Err((i, e));
                    break;
                }
            }
            r.and_then(|()| {
                if convert(&all, dt, be, out) {
                    Ok(())
                } else {
                    Err((0, BlockError::Value))
                }
            })
        };
        result.map_err(|(i, e)| {
            let blk = b.blocks.get(i).copied();
            let pos = match (b.raw_data_pos, blk) {
                (Some(p), Some(k)) => p + k.cstart,
                _ => b.file_pos,
            };
            let n = b.blocks.len();
            match e {
                BlockError::Stream(s) => {
                    ctx.at_byte(pos, format!("{} (block {i} of {n}): {s}", self.what))
                }
                BlockError::Inflate(s) => {
                    ctx.at_byte(pos, format!("{} (block {i} of {n}): {s}", self.what))
                }
                BlockError::Value => ctx.at_byte(
                    pos,
                    format!(
                        "{}: a value does not fit {range} (block {i} of {n})",
                        self.what
                    ),
                ),
            }
        })
    }
}

fn parse_ascii<T: Elem>(
    ctx: &Ctx<'_>,
    plan: &Plan<'_>,
    text: &[(&[u8], usize)],
    out: &mut [T],
    range: &str,
) -> Result<(), ImportError> {
    let dt = plan.dtype;
    let mut k = 0usize;
    for (t, base) in text {
        let mut i = 0usize;
        let len = t.len();
        while i < len {
            while i < len && t.get(i).is_some_and(|&b| b <= b' ') {
                i += 1;
            }
            let s = i;
            while i < len && t.get(i).is_some_and(|&b| b > b' ') {
                i += 1;
            }
            if s == i {
                break;
            }
            let tok = t.get(s..i).unwrap_or(&[]);
            let bad = |why: &str| {
                ctx.at_line(
                    base + s,
                    format!(
                        "{}: value {} \"{}\" {why}",
                        plan.what,
                        k,
                        String::from_utf8_lossy(tok.get(..tok.len().min(40)).unwrap_or(&[]))
                    ),
                )
            };
            let st = std::str::from_utf8(tok).map_err(|_| bad("is not a number"))?;
            let (v, ok) = if dt.is_float() {
                if dt == DType::F32 {
                    T::from_f32(st.parse::<f32>().map_err(|_| bad("is not a number"))?)
                } else {
                    T::from_f64(st.parse::<f64>().map_err(|_| bad("is not a number"))?)
                }
            } else if dt.is_signed() {
                match st.parse::<i64>() {
                    Ok(v) => T::from_i64(v),
                    Err(_) => T::from_f64(st.parse::<f64>().map_err(|_| bad("is not an integer"))?),
                }
            } else {
                match st.parse::<u64>() {
                    Ok(v) => T::from_u64(v),
                    Err(_) => T::from_f64(st.parse::<f64>().map_err(|_| bad("is not an integer"))?),
                }
            };
            if !ok {
                return Err(bad(&format!("does not fit {range}")));
            }
            let slot = out.get_mut(k).ok_or_else(|| bad("is one too many"))?;
            *slot = v;
            k += 1;
        }
    }
    if k != out.len() {
        return Err(ctx.at_line(
            plan.pos,
            format!("{}: {k} values, expected {}", plan.what, out.len()),
        ));
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Assembling the mesh

/// A planned field of one piece.
struct FieldPlan<'a> {
    name: String,
    ncomp: usize,
    plan: Plan<'a>,
}

/// How a group of cells gets its types.
enum Types<'a> {
    Array(Plan<'a>),
    /// Poly data section: 0 verts, 1 lines, 2 strips, 3 polys.
    Poly(usize),
}

/// A group of cells: a `<Cells>` element or one poly data section.
struct Group<'a> {
    conn: Plan<'a>,
    offsets: Plan<'a>,
    types: Types<'a>,
    ncells: usize,
}

struct PiecePlan<'a> {
    npoints: usize,
    points: Option<Plan<'a>>,
    groups: Vec<Group<'a>>,
    ncells: usize,
    point_fields: Vec<FieldPlan<'a>>,
    cell_fields: Vec<FieldPlan<'a>>,
}

fn find<'x, 'a>(arrays: &'x [ArrayDesc<'a>], name: &str) -> Option<&'x ArrayDesc<'a>> {
    arrays.iter().find(|a| a.name.as_deref() == Some(name))
}

fn plan_fields<'a>(
    ctx: &Ctx<'_>,
    doc: &Doc<'a>,
    arrays: &[ArrayDesc<'a>],
    tuples: usize,
    assoc: &str,
) -> Result<Vec<FieldPlan<'a>>, ImportError> {
    let mut out = Vec::new();
    for (i, a) in arrays.iter().enumerate() {
        if a.is_string {
            continue;
        }
        let name = a
            .name
            .clone()
            .unwrap_or_else(|| format!("{assoc}_array_{i}"));
        let plan = doc.plan(ctx, a, &format!("{assoc} array \"{name}\""))?;
        let want = tuples.saturating_mul(a.ncomp);
        if plan.n != want {
            return Err(ctx.at_line(
                a.pos,
                format!(
                    "{assoc} array \"{name}\" has {} values, but {tuples} tuples of {} components need {want}",
                    plan.n, a.ncomp
                ),
            ));
        }
        out.push(FieldPlan {
            name,
            ncomp: a.ncomp,
            plan,
        });
    }
    Ok(out)
}

fn plan_piece<'a>(
    ctx: &Ctx<'_>,
    doc: &Doc<'a>,
    p: &PieceDesc<'a>,
) -> Result<PiecePlan<'a>, ImportError> {
    let npoints = usize::try_from(p.npoints)
        .map_err(|_| ctx.at_line(p.pos, "NumberOfPoints is too large"))?;
    let points = match p.points.first() {
        Some(a) => {
            if a.ncomp != 3 {
                return Err(ctx.at_line(
                    a.pos,
                    format!("Points have {} components, expected 3", a.ncomp),
                ));
            }
            let plan = doc.plan(ctx, a, "Points")?;
            if Some(plan.n) != npoints.checked_mul(3) {
                return Err(ctx.at_line(
                    a.pos,
                    format!(
                        "Points: {} values, but NumberOfPoints=\"{}\" needs {} × 3",
                        plan.n, p.npoints, p.npoints
                    ),
                ));
            }
            Some(plan)
        }
        None if npoints == 0 => None,
        None => {
            return Err(ctx.at_line(
                p.pos,
                format!("NumberOfPoints=\"{npoints}\" but the piece has no <Points> array"),
            ))
        }
    };
    let mut groups = Vec::new();
    let group = |arrays: &[ArrayDesc<'a>],
                 label: &str,
                 claimed: u64,
                 types: Option<()>|
     -> Result<Option<Group<'a>>, ImportError> {
        let conn = find(arrays, "connectivity");
        let offs = find(arrays, "offsets");
        let (conn, offs) = match (conn, offs) {
            (Some(c), Some(o)) => (c, o),
            _ if claimed == 0 => return Ok(None),
            _ => {
                return Err(ctx.at_line(
                    p.pos,
                    format!("{label}: {claimed} cells claimed but no connectivity/offsets arrays"),
                ))
            }
        };
        let conn = doc.plan(ctx, conn, &format!("{label} connectivity"))?;
        let offsets = doc.plan(ctx, offs, &format!("{label} offsets"))?;
        if offsets.n as u64 != claimed {
            return Err(ctx.at_line(
                offsets.pos,
                format!(
                    "{label} offsets: {} values, but the piece claims {claimed} cells",
                    offsets.n
                ),
            ));
        }
        let types = match types {
            Some(()) => {
                let t = find(arrays, "types")
                    .ok_or_else(|| ctx.at_line(p.pos, format!("{label}: no types array")))?;
                let t = doc.plan(ctx, t, &format!("{label} types"))?;
                if t.n != offsets.n {
                    return Err(ctx.at_line(
                        t.pos,
                        format!("{label} types: {} values for {} cells", t.n, offsets.n),
                    ));
                }
                Types::Array(t)
            }
            None => Types::Poly(0),
        };
        let ncells = offsets.n;
        Ok(Some(Group {
            conn,
            offsets,
            types,
            ncells,
        }))
    };
    match doc.kind {
        Kind::Unstructured => {
            if let Some(g) = group(&p.cells, "Cells", p.ncells, Some(()))? {
                groups.push(g);
            }
        }
        Kind::Poly => {
            // VTK's cell order: verts, lines, polys, strips.
            for (sec, label) in [(0usize, "Verts"), (1, "Lines"), (3, "Polys"), (2, "Strips")] {
                let arrays = p.poly.get(sec).map_or(&[][..], Vec::as_slice);
                let claimed = p.npoly.get(sec).copied().unwrap_or(0);
                if let Some(mut g) = group(arrays, label, claimed, None)? {
                    g.types = Types::Poly(sec);
                    groups.push(g);
                }
            }
        }
    }
    let ncells = groups.iter().map(|g| g.ncells).sum();
    let point_fields = plan_fields(ctx, doc, &p.point_data, npoints, "point")?;
    let cell_fields = plan_fields(ctx, doc, &p.cell_data, ncells, "cell")?;
    Ok(PiecePlan {
        npoints,
        points,
        groups,
        ncells,
        point_fields,
        cell_fields,
    })
}

/// The name of a VTK cell type tetvis does not read, for messages.
fn unknown_type_name(code: u8) -> String {
    match code {
        0 => "VTK_EMPTY_CELL (type 0)".into(),
        42 => "VTK_POLYHEDRON (type 42)".into(),
        41 => "VTK_CONVEX_POINT_SET (type 41)".into(),
        68..=74 => format!("a Lagrange cell (type {code})"),
        75..=81 => format!("a Bézier cell (type {code})"),
        c => format!("VTK cell type {c}"),
    }
}

/// Reads a `.vtu` or `.vtp` file's bytes.
///
/// # Errors
/// [`ImportError::Malformed`] naming the line (XML) or byte (binary data) and the reason;
/// [`ImportError::Unsupported`] for other VTK XML data set types, LZMA compression and
/// polyhedron cells; [`ImportError::Mesh`] when the cells do not make a valid mesh.
#[allow(clippy::too_many_lines)]
pub fn read(path: &Path, bytes: &[u8]) -> Result<Dataset, ImportError> {
    let ctx = Ctx { path, bytes };
    let doc = parse_doc(&ctx)?;
    let plans = doc
        .pieces
        .iter()
        .map(|p| plan_piece(&ctx, &doc, p))
        .collect::<Result<Vec<_>, _>>()?;

    let total_points: usize = plans.iter().map(|p| p.npoints).sum();
    let total_cells: usize = plans.iter().map(|p| p.ncells).sum();
    let total_conn: usize = plans
        .iter()
        .flat_map(|p| p.groups.iter())
        .map(|g| g.conn.n)
        .sum();
    if u32::try_from(total_conn).is_err() || u32::try_from(total_points).is_err() {
        return Err(ImportError::unsupported(
            path,
            Location::File,
            format!("{total_points} points and {total_conn} connectivity entries: more than 32-bit ids address"),
        ));
    }

    let mut mesh = MixedMesh {
        points: vec![[0.0; 3]; total_points],
        types: Vec::with_capacity(total_cells),
        offsets: vec![0u32; total_cells + 1],
        connectivity: vec![0u32; total_conn],
        point_data: FieldSet::new(),
        cell_data: FieldSet::new(),
    };
    let mut codes = Vec::new();
    let (mut pbase, mut cbase, mut kbase) = (0usize, 0usize, 0usize);
    for plan in &plans {
        if let Some(pp) = &plan.points {
            let dst = mesh
                .points
                .get_mut(pbase..pbase + plan.npoints)
                .unwrap_or(&mut [])
                .as_flattened_mut();
            pp.decode(&ctx, dst, "f64")?;
        }
        let np = u32::try_from(plan.npoints).unwrap_or(u32::MAX);
        let shift = u32::try_from(pbase).unwrap_or(u32::MAX);
        for g in &plan.groups {
            let kn = g.conn.n;
            let conn = mesh
                .connectivity
                .get_mut(kbase..kbase + kn)
                .unwrap_or(&mut []);
            g.conn.decode(&ctx, conn, "a 32-bit point id")?;
            let bad = conn.iter().position(|&v| v >= np);
            if let Some(i) = bad {
                return Err(ctx.at_line(
                    g.conn.pos,
                    format!(
                        "{}: entry {i} is point {}, but the piece has {} points",
                        g.conn.what,
                        conn.get(i).copied().unwrap_or(0),
                        plan.npoints
                    ),
                ));
            }
            if shift != 0 {
                conn.iter_mut().for_each(|v| *v += shift);
            }
            let offs = mesh
                .offsets
                .get_mut(cbase + 1..cbase + 1 + g.ncells)
                .unwrap_or(&mut []);
            g.offsets.decode(&ctx, offs, "a 32-bit offset")?;
            let mut prev = 0u32;
            for (i, &o) in offs.iter().enumerate() {
                if o < prev {
                    return Err(ctx.at_line(
                        g.offsets.pos,
                        format!(
                            "{}: offset {i} ({o}) is smaller than the one before ({prev})",
                            g.offsets.what
                        ),
                    ));
                }
                prev = o;
            }
            if prev as usize != kn {
                return Err(ctx.at_line(
                    g.offsets.pos,
                    format!(
                        "{}: the last offset is {prev}, but the connectivity has {kn} entries",
                        g.offsets.what
                    ),
                ));
            }
            // Shifted by the entries of earlier groups only now that every offset is at most
            // kn: kbase + kn <= total_conn fits a u32 (checked above), where a huge offset
            // shifted before the check overflowed.
            let kshift = u32::try_from(kbase).unwrap_or(u32::MAX);
            if kshift != 0 {
                offs.iter_mut().for_each(|o| *o += kshift);
            }
            match &g.types {
                Types::Array(tp) => {
                    codes.clear();
                    codes.resize(g.ncells, 0u8);
                    tp.decode(&ctx, &mut codes, "a cell type (0..255)")?;
                    for (i, &c) in codes.iter().enumerate() {
                        match CellType::from_vtk(c) {
                            Some(t) => mesh.types.push(t),
                            None => {
                                return Err(ImportError::unsupported(
                                    path,
                                    Location::Line(ctx.line_of(tp.pos)),
                                    format!(
                                        "cell {} is {}, which tetvis does not read",
                                        cbase + i,
                                        unknown_type_name(c)
                                    ),
                                ))
                            }
                        }
                    }
                }
                Types::Poly(sec) => {
                    let offs = mesh.offsets.get(cbase..=cbase + g.ncells).unwrap_or(&[]);
                    for w in offs.windows(2) {
                        let n = w
                            .get(1)
                            .copied()
                            .unwrap_or(0)
                            .saturating_sub(w.first().copied().unwrap_or(0));
                        mesh.types.push(match (sec, n) {
                            (0, 1) => CellType::Vertex,
                            (0, _) => CellType::PolyVertex,
                            (1, 2) => CellType::Line,
                            (1, _) => CellType::PolyLine,
                            (3, 3) => CellType::Triangle,
                            (3, 4) => CellType::Quad,
                            (3, _) => CellType::Polygon,
                            _ => CellType::TriangleStrip,
                        });
                    }
                }
            }
            cbase += g.ncells;
            kbase += kn;
        }
        pbase += plan.npoints;
    }

    // Fields: those of the first piece that every piece has with the same components.
    for (assoc, first) in [
        (0, plans.first().map(|p| &p.point_fields)),
        (1, plans.first().map(|p| &p.cell_fields)),
    ] {
        let Some(first) = first else { continue };
        for f0 in first {
            let parts: Option<Vec<&FieldPlan<'_>>> = plans
                .iter()
                .map(|p| {
                    let fs = if assoc == 0 {
                        &p.point_fields
                    } else {
                        &p.cell_fields
                    };
                    fs.iter().find(|f| f.name == f0.name && f.ncomp == f0.ncomp)
                })
                .collect();
            let Some(parts) = parts else {
                log::warn!(
                    "{}: field \"{}\" is missing from some pieces; dropped",
                    path.display(),
                    f0.name
                );
                continue;
            };
            let total: usize = parts.iter().map(|f| f.plan.n).sum();
            let mut values = vec![0f32; total];
            let mut at = 0;
            for f in parts {
                let dst = values.get_mut(at..at + f.plan.n).unwrap_or(&mut []);
                f.plan.decode(&ctx, dst, "f32")?;
                at += f.plan.n;
            }
            let field =
                Field::new(f0.name.clone(), f0.ncomp, values).map_err(|e| ctx.mesh_err(e))?;
            if assoc == 0 {
                mesh.point_data.insert(field);
            } else {
                mesh.cell_data.insert(field);
            }
        }
    }
    mesh.check().map_err(|e| ctx.mesh_err(e))?;
    Ok(Dataset::Unstructured(mesh))
}

// ---------------------------------------------------------------------------------------------
// Writing

/// The values of an array to write.
enum Data<'m> {
    F32(&'m [f32]),
    F64(&'m [f64]),
    Ids(&'m [u32]),
    /// Offsets 4, 8, … of this many tetrahedra.
    Offsets(usize),
    /// This many VTK_TETRA codes.
    Types(usize),
}

impl Data<'_> {
    fn len(&self) -> usize {
        match self {
            Self::F32(v) => v.len(),
            Self::F64(v) => v.len(),
            Self::Ids(v) => v.len(),
            Self::Offsets(n) | Self::Types(n) => *n,
        }
    }

    const fn elem_size(&self) -> usize {
        match self {
            Self::F32(_) => 4,
            Self::Types(_) => 1,
            _ => 8,
        }
    }

    const fn vtk_type(&self) -> &'static str {
        match self {
            Self::F32(_) => "Float32",
            Self::F64(_) => "Float64",
            Self::Ids(_) | Self::Offsets(_) => "Int64",
            Self::Types(_) => "UInt8",
        }
    }

    /// Appends the little-endian bytes of elements `r`.
    fn put(&self, r: Range<usize>, buf: &mut Vec<u8>) {
        match self {
            Self::F32(v) => v
                .get(r)
                .unwrap_or(&[])
                .iter()
                .for_each(|x| buf.extend_from_slice(&x.to_le_bytes())),
            Self::F64(v) => v
                .get(r)
                .unwrap_or(&[])
                .iter()
                .for_each(|x| buf.extend_from_slice(&x.to_le_bytes())),
            Self::Ids(v) => v
                .get(r)
                .unwrap_or(&[])
                .iter()
                .for_each(|&x| buf.extend_from_slice(&i64::from(x).to_le_bytes())),
            Self::Offsets(_) => {
                r.for_each(|i| buf.extend_from_slice(&(4 * (i as i64 + 1)).to_le_bytes()))
            }
            Self::Types(_) => buf.resize(buf.len() + r.len(), CellType::Tetra.vtk_code()),
        }
    }

    /// Writes the values as text, six to a line.
    fn write_ascii(&self, w: &mut dyn Write) -> std::io::Result<()> {
        let mut s = String::with_capacity(1 << 16);
        let n = self.len();
        for i in 0..n {
            if i % 6 == 0 {
                s.push_str("\n          ");
            } else {
                s.push(' ');
            }
            match self {
                Self::F32(v) => push_float(
                    &mut s,
                    f64::from(v.get(i).copied().unwrap_or(0.0)),
                    v.get(i).copied().map(FloatText::F32),
                ),
                Self::F64(v) => push_float(
                    &mut s,
                    v.get(i).copied().unwrap_or(0.0),
                    v.get(i).copied().map(FloatText::F64),
                ),
                Self::Ids(v) => push_int(&mut s, i64::from(v.get(i).copied().unwrap_or(0))),
                Self::Offsets(_) => push_int(&mut s, 4 * (i as i64 + 1)),
                Self::Types(_) => push_int(&mut s, i64::from(CellType::Tetra.vtk_code())),
            }
            if s.len() > (1 << 16) - 64 {
                w.write_all(s.as_bytes())?;
                s.clear();
            }
        }
        s.push_str("\n        ");
        w.write_all(s.as_bytes())
    }
}

enum FloatText {
    F32(f32),
    F64(f64),
}

fn push_int(s: &mut String, v: i64) {
    use std::fmt::Write as _;
    let _ = write!(s, "{v}");
}

/// Shortest text that reads back to the same bits: plain for moderate magnitudes, exponent
/// form otherwise.
fn push_float(s: &mut String, mag: f64, v: Option<FloatText>) {
    use std::fmt::Write as _;
    let plain = mag == 0.0 || (1e-4..1e15).contains(&mag.abs()) || !mag.is_finite();
    let _ = match v {
        Some(FloatText::F32(x)) if plain => write!(s, "{x}"),
        Some(FloatText::F32(x)) => write!(s, "{x:e}"),
        Some(FloatText::F64(x)) if plain => write!(s, "{x}"),
        Some(FloatText::F64(x)) => write!(s, "{x:e}"),
        None => write!(s, "0"),
    };
}

/// One array to write.
struct OutArray<'m> {
    name: String,
    ncomp: usize,
    data: Data<'m>,
}

/// Escapes text for an XML attribute value.
fn xml_escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            c => o.push(c),
        }
    }
    o
}

/// Compresses one block with a reused compressor.
fn deflate_block(c: &mut flate2::Compress, input: &[u8], out: &mut Vec<u8>) -> std::io::Result<()> {
    c.reset();
    out.clear();
    out.reserve(input.len() + input.len() / 64 + 64);
    loop {
        let done = usize::try_from(c.total_in()).unwrap_or(usize::MAX);
        let st = c
            .compress_vec(
                input.get(done..).unwrap_or(&[]),
                out,
                flate2::FlushCompress::Finish,
            )
            .map_err(std::io::Error::other)?;
        if st == flate2::Status::StreamEnd {
            return Ok(());
        }
        out.reserve(out.capacity().max(64));
    }
}

/// A compressed array, as appended: the UInt64 header [nblocks, blocksize, last, sizes…],
/// then the zlib blocks (compressed in parallel, and kept apart so that they are never
/// copied into one buffer).
struct Blob {
    header: Vec<u8>,
    blocks: Vec<Vec<u8>>,
}

impl Blob {
    fn len(&self) -> usize {
        self.header.len() + self.blocks.iter().map(Vec::len).sum::<usize>()
    }

    fn write(&self, w: &mut dyn Write) -> std::io::Result<()> {
        w.write_all(&self.header)?;
        self.blocks.iter().try_for_each(|b| w.write_all(b))
    }
}

fn compressed_blob(d: &Data<'_>) -> std::io::Result<Blob> {
    let es = d.elem_size();
    let total = d.len() * es;
    let nb = total.div_ceil(WRITE_BLOCK);
    let per = WRITE_BLOCK / es;
    let n = d.len();
    let blocks: Vec<Vec<u8>> = (0..nb)
        .into_par_iter()
        .map_init(
            || {
                (
                    Vec::with_capacity(WRITE_BLOCK),
                    flate2::Compress::new(flate2::Compression::new(ZLIB_LEVEL), true),
                )
            },
            |(buf, comp), i| {
                buf.clear();
                d.put(i * per..((i + 1) * per).min(n), buf);
                let mut out = Vec::new();
                deflate_block(comp, buf, &mut out).map(|()| {
                    // The output was reserved for the worst case: keep only what it holds.
                    out.shrink_to_fit();
                    out
                })
            },
        )
        .collect::<std::io::Result<Vec<_>>>()?;
    let last = total % WRITE_BLOCK;
    let mut header = Vec::with_capacity(8 * (3 + nb));
    for v in [nb, WRITE_BLOCK, last] {
        header.extend_from_slice(&(v as u64).to_le_bytes());
    }
    for b in &blocks {
        header.extend_from_slice(&(b.len() as u64).to_le_bytes());
    }
    Ok(Blob { header, blocks })
}

fn out_fields(fs: &FieldSet) -> Vec<OutArray<'_>> {
    fs.iter()
        .map(|f| OutArray {
            name: f.name().to_string(),
            ncomp: f.components(),
            data: Data::F32(f.values()),
        })
        .collect()
}

/// Writes `mesh` as `.vtu`: appended raw binary with zlib compression, or ascii with
/// [`WriteOptions::ascii`].
///
/// # Errors
/// Whatever writing to `w` reports.
pub fn write(mesh: &TetMesh, w: &mut dyn Write, opts: &WriteOptions) -> std::io::Result<()> {
    let np = mesh.num_points();
    let nc = mesh.num_cells();
    let point_data = out_fields(mesh.point_data());
    let cell_data = out_fields(mesh.cell_data());
    let points = OutArray {
        name: "Points".into(),
        ncomp: 3,
        data: Data::F64(mesh.points().as_flattened()),
    };
    let cells = [
        OutArray {
            name: "connectivity".into(),
            ncomp: 1,
            data: Data::Ids(mesh.cells().as_flattened()),
        },
        OutArray {
            name: "offsets".into(),
            ncomp: 1,
            data: Data::Offsets(nc),
        },
        OutArray {
            name: "types".into(),
            ncomp: 1,
            data: Data::Types(nc),
        },
    ];
    let sections: [(&str, &[OutArray<'_>]); 4] = [
        ("PointData", &point_data),
        ("CellData", &cell_data),
        ("Points", std::slice::from_ref(&points)),
        ("Cells", &cells),
    ];

    let blobs: Vec<Blob> = if opts.ascii {
        Vec::new()
    } else {
        sections
            .iter()
            .flat_map(|(_, arrs)| arrs.iter())
            .map(|a| compressed_blob(&a.data))
            .collect::<std::io::Result<_>>()?
    };

    let mut head = String::new();
    head.push_str("<?xml version=\"1.0\"?>\n");
    head.push_str("<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\"");
    if !opts.ascii {
        head.push_str(" compressor=\"vtkZLibDataCompressor\"");
    }
    head.push_str(">\n  <UnstructuredGrid>\n");
    head.push_str(&format!(
        "    <Piece NumberOfPoints=\"{np}\" NumberOfCells=\"{nc}\">\n"
    ));
    w.write_all(head.as_bytes())?;
    let mut offset = 0usize;
    let mut k = 0usize;
    for (sec, arrs) in sections {
        w.write_all(format!("      <{sec}>\n").as_bytes())?;
        for a in arrs {
            let mut tag = format!(
                "        <DataArray type=\"{}\" Name=\"{}\"",
                a.data.vtk_type(),
                xml_escape(&a.name)
            );
            if a.ncomp != 1 || matches!(sec, "PointData" | "CellData" | "Points") {
                tag.push_str(&format!(" NumberOfComponents=\"{}\"", a.ncomp));
            }
            if opts.ascii {
                tag.push_str(" format=\"ascii\">");
                w.write_all(tag.as_bytes())?;
                a.data.write_ascii(w)?;
                w.write_all(b"</DataArray>\n")?;
            } else {
                tag.push_str(&format!(" format=\"appended\" offset=\"{offset}\"/>\n"));
                w.write_all(tag.as_bytes())?;
                offset += blobs.get(k).map_or(0, Blob::len);
                k += 1;
            }
        }
        w.write_all(format!("      </{sec}>\n").as_bytes())?;
    }
    w.write_all(b"    </Piece>\n  </UnstructuredGrid>\n")?;
    if !opts.ascii {
        w.write_all(b"  <AppendedData encoding=\"raw\">\n   _")?;
        for b in &blobs {
            b.write(w)?;
        }
        w.write_all(b"\n  </AppendedData>\n")?;
    }
    w.write_all(b"</VTKFile>\n")?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read_str(s: &str) -> Result<MixedMesh, ImportError> {
        match read(Path::new("t.vtu"), s.as_bytes())? {
            Dataset::Unstructured(m) => Ok(m),
            Dataset::Grid(_) => Err(ImportError::malformed("t.vtu", Location::File, "grid")),
        }
    }

    const ONE_TET: &str = r#"<VTKFile type="UnstructuredGrid" version="1.0">
<UnstructuredGrid><Piece NumberOfPoints="4" NumberOfCells="1">
<PointData><DataArray type="Float32" Name="s" format="ascii">1 2 3 4.5</DataArray></PointData>
<Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">0 0 0 1 0 0 0 1 0 0 0 1</DataArray></Points>
<Cells><DataArray type="Int32" Name="connectivity" format="ascii">0 1 2 3</DataArray>
<DataArray type="Int32" Name="offsets" format="ascii">4</DataArray>
<DataArray type="UInt8" Name="types" format="ascii">10</DataArray></Cells>
</Piece></UnstructuredGrid></VTKFile>"#;

    #[test]
    fn ascii_tet() -> Result<(), ImportError> {
        let m = read_str(ONE_TET)?;
        assert_eq!(m.points.len(), 4);
        assert_eq!(m.types, vec![CellType::Tetra]);
        assert_eq!(m.cell(0), &[0, 1, 2, 3]);
        assert_eq!(
            m.point_data.get("s").map(|f| f.values().to_vec()),
            Some(vec![1.0, 2.0, 3.0, 4.5])
        );
        Ok(())
    }

    #[test]
    fn old_type_names_and_cdata() -> Result<(), ImportError> {
        let doc = ONE_TET
            .replace("type=\"Float32\"", "type=\"Float\"")
            .replace(
                "type=\"Int32\" Name=\"connectivity\" format=\"ascii\">0 1 2 3<",
                "type=\"Int\" Name=\"connectivity\" format=\"ascii\"><![CDATA[0 1 2 3]]><",
            );
        assert!(doc.contains("CDATA") && doc.contains("\"Float\""));
        let m = read_str(&doc)?;
        assert_eq!(m.cell(0), &[0, 1, 2, 3]);
        assert_eq!(m.point_data.get("s").map(|f| f.values()[3]), Some(4.5));
        Ok(())
    }

    #[test]
    fn conversions_check_ranges() {
        let mut out = [0u32; 2];
        let src: Vec<u8> = [-1i64, 5].iter().flat_map(|v| v.to_le_bytes()).collect();
        assert!(!convert(&src, DType::I64, false, &mut out));
        let src: Vec<u8> = [7i64, 5].iter().flat_map(|v| v.to_be_bytes()).collect();
        assert!(convert(&src, DType::I64, true, &mut out));
        assert_eq!(out, [7, 5]);
        let mut f = [0f32; 1];
        assert!(convert(&1.5f64.to_le_bytes(), DType::F64, false, &mut f));
        assert_eq!(f, [1.5]);
    }

    #[test]
    fn base64_ranges_decode_anywhere() {
        let data: Vec<u8> = (0..=255u8).collect();
        let text = B64.encode(&data);
        let s = Stream::B64(Cow::Borrowed(text.as_bytes()), 0);
        let mut buf = Vec::new();
        for (a, l) in [(0, 1), (1, 2), (2, 7), (100, 156), (254, 2)] {
            assert_eq!(stream_bytes(&s, a, l, &mut buf).ok(), data.get(a..a + l));
        }
        assert!(stream_bytes(&s, 250, 10, &mut buf).is_err());
    }

    #[test]
    fn bad_ascii_value_names_line() {
        let bad = ONE_TET.replace("0 1 2 3</", "0 1 x 3</");
        let e = read_str(&bad)
            .map(|_| ())
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains("t.vtu, line 5"), "{e}");
        assert!(e.contains("\"x\""), "{e}");
    }
}
