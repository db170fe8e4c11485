//! The values of a `<DataArray>`: ascii text, inline base64 and appended (raw or base64)
//! data, their headers, and zlib and LZ4 blocks decompressed in parallel straight into the
//! output array.

use std::borrow::Cow;

use base64::engine::general_purpose::{GeneralPurpose, GeneralPurposeConfig};
use base64::engine::DecodePaddingMode;
use base64::Engine as _;
use rayon::iter::{IntoParallelIterator, ParallelIterator};

use super::parse::{ArrayDesc, Compressor, Doc, Format};
use super::Ctx;
use crate::error::{ImportError, Location};
use crate::io::check_count;

/// How much larger than its compressed size a block may claim to be (zlib's limit is about
/// 1032:1; LZ4's is lower).
const MAX_RATIO: u64 = 1032;

/// Uncompressed data is converted in chunks of this many bytes (a multiple of 3, for base64,
/// and of every element size), so that it is converted in parallel too.
const RAW_CHUNK: usize = 3 * 8 * 8192;
/// A lenient standard-alphabet base64 engine: padding optional, trailing bits allowed.
pub(in crate::io) const B64: GeneralPurpose = GeneralPurpose::new(
    &base64::alphabet::STANDARD,
    GeneralPurposeConfig::new()
        .with_decode_padding_mode(DecodePaddingMode::Indifferent)
        .with_decode_allow_trailing_bits(true),
);
// ---------------------------------------------------------------------------------------------
// Data types and conversion

/// A DataArray's scalar type.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(in crate::io) enum DType {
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
    pub(in crate::io) fn parse(s: &str) -> Option<Self> {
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
pub(in crate::io) trait Elem: Copy + Default + Send + Sync {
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
pub(in crate::io) fn convert<T: Elem>(src: &[u8], dt: DType, be: bool, out: &mut [T]) -> bool {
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
// Array plans: where each array's values are, and how many

/// A base64 text (starting at `start`, as one stream) or raw bytes.
pub(in crate::io) enum Stream<'a> {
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
pub(in crate::io) struct Plan<'a> {
    pub(in crate::io) what: String,
    dtype: DType,
    pub(in crate::io) n: usize,
    source: Source<'a>,
    /// File offset of the `<DataArray` tag.
    pub(in crate::io) pos: usize,
    big_endian: bool,
}

/// Reads `len` bytes at decoded offset `s` of a stream into `buf` (base64) or borrows them.
pub(in crate::io) fn stream_bytes<'s>(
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
    pub(in crate::io) fn plan(
        &self,
        ctx: &Ctx<'_>,
        a: &ArrayDesc<'a>,
        what: &str,
    ) -> Result<Plan<'a>, ImportError> {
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
    pub(in crate::io) fn decode<T: Elem>(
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
