//! The XML structure of a VTK XML file: the `<VTKFile>` attributes, the pieces and the
//! `<DataArray>` tags with their text, up to the appended blob.

use std::borrow::Cow;

use quick_xml::events::{BytesStart, Event};
use quick_xml::reader::Reader;

use super::decode::DType;
use super::Ctx;
use crate::error::ImportError;

/// The kind of data set.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(in crate::io) enum Kind {
    Unstructured,
    Poly,
    /// `ImageData` (`.vti`).
    Image,
    /// `RectilinearGrid` (`.vtr`).
    Rectilinear,
}

impl Kind {
    /// The `type` attribute of `<VTKFile>`, which is also the name of the data set element.
    pub(in crate::io) const fn tag(self) -> &'static str {
        match self {
            Self::Unstructured => "UnstructuredGrid",
            Self::Poly => "PolyData",
            Self::Image => "ImageData",
            Self::Rectilinear => "RectilinearGrid",
        }
    }
}

/// A compressor named by the `compressor` attribute.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(in crate::io) enum Compressor {
    None,
    Zlib,
    Lz4,
    Lzma,
    Other(String),
}

/// Where a DataArray's values are.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(in crate::io) enum Format {
    Ascii,
    Binary,
    Appended(usize),
}

/// A `<DataArray>` as the XML describes it.
#[derive(Debug)]
pub(in crate::io) struct ArrayDesc<'a> {
    pub(in crate::io) name: Option<String>,
    pub(in crate::io) dtype: Option<DType>,
    pub(in crate::io) type_name: String,
    pub(in crate::io) is_string: bool,
    pub(in crate::io) ncomp: usize,
    pub(in crate::io) format: Format,
    /// Text children: (bytes, file offset).
    pub(in crate::io) text: Vec<(&'a [u8], usize)>,
    /// File offset of the `<DataArray` tag.
    pub(in crate::io) pos: usize,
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
    Coordinates,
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
            b"Coordinates" => Self::Coordinates,
            _ => return None,
        })
    }
}

/// A `<Piece>` as the XML describes it.
#[derive(Debug, Default)]
pub(in crate::io) struct PieceDesc<'a> {
    pub(in crate::io) pos: usize,
    pub(in crate::io) npoints: u64,
    /// NumberOfCells, or for poly data [verts, lines, strips, polys].
    pub(in crate::io) ncells: u64,
    pub(in crate::io) npoly: [u64; 4],
    pub(in crate::io) point_data: Vec<ArrayDesc<'a>>,
    pub(in crate::io) cell_data: Vec<ArrayDesc<'a>>,
    pub(in crate::io) points: Vec<ArrayDesc<'a>>,
    pub(in crate::io) cells: Vec<ArrayDesc<'a>>,
    /// Verts, lines, strips, polys.
    pub(in crate::io) poly: [Vec<ArrayDesc<'a>>; 4],
    /// Image data and rectilinear grids: the `Extent` attribute, as written.
    pub(in crate::io) extent: Option<String>,
    /// Rectilinear grids: the x, y and z arrays of `<Coordinates>`.
    pub(in crate::io) coords: Vec<ArrayDesc<'a>>,
}

/// What the XML says.
pub(in crate::io) struct Doc<'a> {
    pub(in crate::io) kind: Kind,
    pub(in crate::io) big_endian: bool,
    pub(in crate::io) header_size: usize,
    pub(in crate::io) compressor: Compressor,
    vtkfile_pos: usize,
    /// The attributes of the data set element (`WholeExtent`, `Origin`, … of image data) and
    /// its file offset.
    pub(in crate::io) dataset_attrs: Vec<(Vec<u8>, String)>,
    pub(in crate::io) dataset_pos: usize,
    pub(in crate::io) pieces: Vec<PieceDesc<'a>>,
    /// The appended blob (after the `_`), its file offset and whether it is base64.
    pub(in crate::io) appended: Option<(&'a [u8], usize, bool)>,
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

pub(in crate::io) fn attr<'v>(attrs: &'v [(Vec<u8>, String)], key: &str) -> Option<&'v str> {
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
pub(in crate::io) fn parse_doc<'a>(ctx: &Ctx<'a>) -> Result<Doc<'a>, ImportError> {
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
        dataset_attrs: Vec::new(),
        dataset_pos: 0,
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
                        Some("ImageData") => doc.kind = Kind::Image,
                        Some("RectilinearGrid") => doc.kind = Kind::Rectilinear,
                        Some(t) => {
                            return Err(ctx.unsupported_at(
                                pos,
                                format!("VTK XML type \"{t}\" (tetvis reads UnstructuredGrid .vtu, PolyData .vtp, ImageData .vti and RectilinearGrid .vtr)"),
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
                1 if name == doc.kind.tag().as_bytes() && !seen_dataset => {
                    seen_dataset = true;
                    doc.dataset_attrs = attributes(ctx, e, pos)?;
                    doc.dataset_pos = pos;
                }
                2 if stack.get(1).map(Vec::as_slice) == Some(doc.kind.tag().as_bytes())
                    && name == b"Piece" =>
                {
                    let attrs = attributes(ctx, e, pos)?;
                    let mut p = PieceDesc {
                        pos,
                        npoints: attr_u64(ctx, &attrs, "NumberOfPoints", pos)?.unwrap_or(0),
                        ..PieceDesc::default()
                    };
                    match doc.kind {
                        Kind::Image | Kind::Rectilinear => {
                            p.extent = attr(&attrs, "Extent").map(str::to_string);
                        }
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
            format!("no <{}> element inside <VTKFile>", doc.kind.tag()),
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
        Section::Coordinates => p.coords.push(a),
    }
}
