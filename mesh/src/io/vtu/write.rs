//! The VTK XML writer: one piece, appended raw binary with zlib-compressed blocks, or ascii.
//! [`write`] writes `.vtu`; [`write_document`] is the part every VTK XML type shares (the
//! `.vti` and `.vtr` writers in [`crate::io::vti`] use it too).

use std::io::Write;
use std::ops::Range;

use rayon::iter::{IntoParallelIterator, ParallelIterator};

use crate::cells::CellType;
use crate::field::FieldSet;
use crate::io::WriteOptions;
use crate::tetmesh::TetMesh;

/// The block size the writer compresses with.
const WRITE_BLOCK: usize = 32_768;

/// The writer's zlib level: on the 1M-tet ball, level 3 gives files within 1 % of level 6's
/// size in under half the time.
const ZLIB_LEVEL: u32 = 3;

/// The values of an array to write.
pub(in crate::io) enum Data<'m> {
    F32(&'m [f32]),
    F64(&'m [f64]),
    U8(&'m [u8]),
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
            Self::U8(v) => v.len(),
            Self::Ids(v) => v.len(),
            Self::Offsets(n) | Self::Types(n) => *n,
        }
    }

    const fn elem_size(&self) -> usize {
        match self {
            Self::F32(_) => 4,
            Self::Types(_) | Self::U8(_) => 1,
            _ => 8,
        }
    }

    const fn vtk_type(&self) -> &'static str {
        match self {
            Self::F32(_) => "Float32",
            Self::F64(_) => "Float64",
            Self::Ids(_) | Self::Offsets(_) => "Int64",
            Self::Types(_) | Self::U8(_) => "UInt8",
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
            Self::U8(v) => buf.extend_from_slice(v.get(r).unwrap_or(&[])),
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
                Self::U8(v) => push_int(&mut s, i64::from(v.get(i).copied().unwrap_or(0))),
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

/// The text of an `f64` that reads back to the same bits (for attributes such as `Origin`).
pub(in crate::io) fn float_text(v: f64) -> String {
    let mut s = String::new();
    push_float(&mut s, v, Some(FloatText::F64(v)));
    s
}

/// One array to write.
pub(in crate::io) struct OutArray<'m> {
    pub(in crate::io) name: String,
    pub(in crate::io) ncomp: usize,
    pub(in crate::io) data: Data<'m>,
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

pub(in crate::io) fn out_fields(fs: &FieldSet) -> Vec<OutArray<'_>> {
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

    write_document(
        w,
        "UnstructuredGrid",
        "",
        &format!(" NumberOfPoints=\"{np}\" NumberOfCells=\"{nc}\""),
        &sections,
        opts,
    )
}

/// Writes a VTK XML file of one piece: `<VTKFile type="{kind}">`, the data set element with
/// the attributes `dataset_attrs` (each with a leading space), one `<Piece{piece_attrs}>`
/// with the given sections of arrays, and the appended blob of their zlib blocks (unless
/// [`WriteOptions::ascii`]).
///
/// # Errors
/// Whatever writing to `w` reports.
pub(in crate::io) fn write_document(
    w: &mut dyn Write,
    kind: &str,
    dataset_attrs: &str,
    piece_attrs: &str,
    sections: &[(&str, &[OutArray<'_>])],
    opts: &WriteOptions,
) -> std::io::Result<()> {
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
    head.push_str(&format!("<VTKFile type=\"{kind}\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\""));
    if !opts.ascii {
        head.push_str(" compressor=\"vtkZLibDataCompressor\"");
    }
    head.push_str(&format!(">\n  <{kind}{dataset_attrs}>\n"));
    head.push_str(&format!("    <Piece{piece_attrs}>\n"));
    w.write_all(head.as_bytes())?;
    let mut offset = 0usize;
    let mut k = 0usize;
    for &(sec, arrs) in sections {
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
    w.write_all(format!("    </Piece>\n  </{kind}>\n").as_bytes())?;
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
