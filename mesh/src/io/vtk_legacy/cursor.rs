//! The byte cursor under the legacy reader: words, lines, and arrays of numbers in ASCII or
//! big-endian binary, every count checked against the bytes that remain.

use std::path::Path;

use crate::error::{ImportError, Location};
use crate::io::check_count;

/// A value type as a legacy file names it.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(super) enum DType {
    /// `bit`: packed, most significant bit first, in binary; 0/1 in ASCII.
    Bit,
    U8,
    I8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
    /// `vtkIdType`: written as a 4-byte int by VTK.
    IdType,
    /// `string` / `utf8_string`: skipped.
    Str,
}

impl DType {
    /// The type a file's word names (case-insensitive).
    pub(super) fn parse(word: &[u8]) -> Option<Self> {
        let w = std::str::from_utf8(word).ok()?.to_ascii_lowercase();
        Some(match w.as_str() {
            "bit" => Self::Bit,
            "unsigned_char" | "vtktypeuint8" => Self::U8,
            "char" | "signed_char" | "vtktypeint8" => Self::I8,
            "short" | "vtktypeint16" => Self::I16,
            "unsigned_short" | "vtktypeuint16" => Self::U16,
            "int" | "vtktypeint32" => Self::I32,
            "unsigned_int" | "vtktypeuint32" => Self::U32,
            "long" | "vtktypeint64" | "long_long" | "__int64" => Self::I64,
            "unsigned_long" | "vtktypeuint64" | "unsigned_long_long" | "unsigned___int64" => {
                Self::U64
            }
            "float" | "vtktypefloat32" => Self::F32,
            "double" | "vtktypefloat64" => Self::F64,
            "vtkidtype" => Self::IdType,
            "string" | "utf8_string" | "unicode_string" => Self::Str,
            _ => return None,
        })
    }

    /// Bytes per value in binary; `None` for bits and strings.
    fn size(self) -> Option<usize> {
        Some(match self {
            Self::U8 | Self::I8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 | Self::IdType => 4,
            Self::I64 | Self::U64 | Self::F64 => 8,
            Self::Bit | Self::Str => return None,
        })
    }

    /// Whether the type holds integers.
    fn is_integer(self) -> bool {
        !matches!(self, Self::F32 | Self::F64 | Self::Str)
    }
}

/// A number type arrays are read into.
pub(super) trait Num: Copy {
    fn from_i64(v: i64) -> Option<Self>;
    fn from_u64(v: u64) -> Option<Self>;
    fn from_f32(v: f32) -> Option<Self>;
    fn from_f64(v: f64) -> Option<Self>;
}

impl Num for f64 {
    fn from_i64(v: i64) -> Option<Self> {
        Some(v as f64)
    }
    fn from_u64(v: u64) -> Option<Self> {
        Some(v as f64)
    }
    fn from_f32(v: f32) -> Option<Self> {
        Some(f64::from(v))
    }
    fn from_f64(v: f64) -> Option<Self> {
        Some(v)
    }
}

impl Num for f32 {
    fn from_i64(v: i64) -> Option<Self> {
        Some(v as f32)
    }
    fn from_u64(v: u64) -> Option<Self> {
        Some(v as f32)
    }
    fn from_f32(v: f32) -> Option<Self> {
        Some(v)
    }
    fn from_f64(v: f64) -> Option<Self> {
        Some(v as f32)
    }
}

impl Num for i64 {
    fn from_i64(v: i64) -> Option<Self> {
        Some(v)
    }
    fn from_u64(v: u64) -> Option<Self> {
        i64::try_from(v).ok()
    }
    fn from_f32(v: f32) -> Option<Self> {
        Self::from_f64(f64::from(v))
    }
    fn from_f64(v: f64) -> Option<Self> {
        // Only integral values within range: index arrays stored as floats are tolerated.
        (v.fract() == 0.0 && v.abs() < 9.0e18).then_some(v as i64)
    }
}

/// Whether `c` is white space to the legacy format.
pub(super) const fn is_space(c: u8) -> bool {
    matches!(c, b' ' | b'\t' | b'\r' | b'\n' | 0x0b | 0x0c)
}

/// A position in the file's bytes, with the path for messages.
pub(super) struct Cursor<'a> {
    path: &'a Path,
    b: &'a [u8],
    pos: usize,
    /// Whether the file is BINARY: errors then name byte offsets, and data is raw.
    pub(super) binary: bool,
}

impl<'a> Cursor<'a> {
    pub(super) fn new(path: &'a Path, b: &'a [u8]) -> Self {
        Self {
            path,
            b,
            pos: 0,
            binary: false,
        }
    }

    /// The current byte offset.
    pub(super) fn pos(&self) -> usize {
        self.pos
    }

    /// Moves back to byte `at` (a position read earlier).
    pub(super) fn rewind(&mut self, at: usize) {
        self.pos = at.min(self.b.len());
    }

    /// Bytes left after the current position.
    pub(super) fn remaining(&self) -> usize {
        self.b.len().saturating_sub(self.pos)
    }

    /// Where byte `at` is, as messages give it: a line in ASCII files, a byte in binary ones.
    pub(super) fn loc(&self, at: usize) -> Location {
        if self.binary {
            Location::Byte(at as u64)
        } else {
            let end = at.min(self.b.len());
            let nl = self
                .b
                .get(..end)
                .map_or(0, |s| s.iter().filter(|&&c| c == b'\n').count());
            Location::Line(nl as u64 + 1)
        }
    }

    /// A malformed-file error at byte `at`.
    pub(super) fn err(&self, at: usize, msg: impl Into<String>) -> ImportError {
        ImportError::malformed(self.path, self.loc(at), msg)
    }

    /// An unsupported-feature error at byte `at`.
    pub(super) fn unsupported(&self, at: usize, msg: impl Into<String>) -> ImportError {
        ImportError::unsupported(self.path, self.loc(at), msg)
    }

    /// Checks a claimed count of items of at least `min_each` bytes against what remains.
    pub(super) fn check(
        &self,
        at: usize,
        what: &str,
        count: u64,
        min_each: u64,
    ) -> Result<usize, ImportError> {
        // In text, n numbers need 2n - 1 bytes: allow for the missing last separator.
        let slack = usize::from(!self.binary && min_each >= 2);
        // The location is found only on failure: counting lines is linear in the offset.
        check_count(
            self.path,
            Location::File,
            what,
            count,
            min_each,
            self.remaining().saturating_add(slack),
        )
        .map_err(|e| match e {
            ImportError::Malformed { path, reason, .. } => ImportError::Malformed {
                path,
                at: self.loc(at),
                reason,
            },
            e => e,
        })
    }

    /// Moves past white space.
    pub(super) fn skip_ws(&mut self) {
        while let Some(&c) = self.b.get(self.pos) {
            if !is_space(c) {
                break;
            }
            self.pos += 1;
        }
    }

    /// Whether only white space remains.
    pub(super) fn at_end(&mut self) -> bool {
        self.skip_ws();
        self.pos >= self.b.len()
    }

    /// The next word, skipping white space (line ends included); `None` at the end.
    pub(super) fn next_word(&mut self) -> Option<(usize, &'a [u8])> {
        self.skip_ws();
        let start = self.pos;
        while let Some(&c) = self.b.get(self.pos) {
            if is_space(c) {
                break;
            }
            self.pos += 1;
        }
        (self.pos > start).then(|| (start, self.b.get(start..self.pos).unwrap_or_default()))
    }

    /// The next word, or an error naming `what` was expected.
    pub(super) fn word(&mut self, what: &str) -> Result<(usize, &'a [u8]), ImportError> {
        self.next_word()
            .ok_or_else(|| self.err(self.pos, format!("unexpected end of file: expected {what}")))
    }

    /// The next word without moving.
    pub(super) fn peek_word(&mut self) -> Option<&'a [u8]> {
        let save = self.pos;
        let w = self.next_word().map(|(_, w)| w);
        self.pos = save;
        w
    }

    /// Whether the bytes at the current position (no white space skipped) start with `kw`,
    /// ignoring case, followed by white space or the end.
    pub(super) fn at_keyword(&self, kw: &str) -> bool {
        let k = kw.as_bytes();
        let Some(s) = self.b.get(self.pos..self.pos.saturating_add(k.len())) else {
            return false;
        };
        s.eq_ignore_ascii_case(k) && self.b.get(self.pos + k.len()).is_none_or(|&c| is_space(c))
    }

    /// The next word parsed as a non-negative integer.
    pub(super) fn count(&mut self, what: &str) -> Result<(usize, u64), ImportError> {
        let (at, w) = self.word(what)?;
        let v = std::str::from_utf8(w)
            .ok()
            .and_then(|s| s.parse::<u64>().ok())
            .ok_or_else(|| {
                self.err(
                    at,
                    format!(
                        "expected {what} (a non-negative integer), found '{}'",
                        show(w)
                    ),
                )
            })?;
        Ok((at, v))
    }

    /// The next word parsed as a float.
    pub(super) fn real(&mut self, what: &str) -> Result<f64, ImportError> {
        let (at, w) = self.word(what)?;
        std::str::from_utf8(w)
            .ok()
            .and_then(|s| s.parse::<f64>().ok())
            .ok_or_else(|| {
                self.err(
                    at,
                    format!("expected {what} (a number), found '{}'", show(w)),
                )
            })
    }

    /// The rest of the current line (up to and without `\n`, which is consumed); `None` at
    /// the end of the file.
    pub(super) fn line(&mut self) -> Option<&'a [u8]> {
        if self.pos >= self.b.len() {
            return None;
        }
        let start = self.pos;
        let rest = self.b.get(start..).unwrap_or_default();
        let len = rest.iter().position(|&c| c == b'\n').unwrap_or(rest.len());
        self.pos = (start + len + 1).min(self.b.len());
        rest.get(..len)
    }

    /// The words left on the current line; the line end is consumed.
    pub(super) fn rest_of_line(&mut self) -> Vec<&'a [u8]> {
        self.line()
            .map(|l| {
                l.split(|&c| is_space(c))
                    .filter(|w| !w.is_empty())
                    .collect()
            })
            .unwrap_or_default()
    }

    /// Ends a keyword line before its data: in binary files the data starts after the line
    /// end; in ASCII files nothing is skipped (numbers may follow on the same line).
    pub(super) fn end_header(&mut self) {
        if self.binary {
            let _ = self.line();
        }
    }

    /// Reads `count` values of type `dt` into `T`s; `what` names them in messages.
    pub(super) fn array<T: Num>(
        &mut self,
        at: usize,
        count: u64,
        dt: DType,
        what: &str,
    ) -> Result<Vec<T>, ImportError> {
        if dt == DType::Str {
            return Err(self.unsupported(
                at,
                format!("{what}: string values where numbers are needed"),
            ));
        }
        if self.binary {
            self.binary_array(count, dt, what)
        } else {
            self.ascii_array(at, count, dt, what)
        }
    }

    fn binary_array<T: Num>(
        &mut self,

        count: u64,
        dt: DType,
        what: &str,
    ) -> Result<Vec<T>, ImportError> {
        let start = self.pos;
        let truncated = |c: &Self, need: u64| {
            c.err(
                start,
                format!(
                    "{what}: binary data truncated: {count} values need {need} bytes, only {} remain",
                    c.remaining()
                ),
            )
        };
        let Some(size) = dt.size() else {
            // Bits, packed 8 to a byte, most significant first.
            let nbytes = count.div_ceil(8);
            if nbytes > self.remaining() as u64 {
                return Err(truncated(self, nbytes));
            }
            let n = usize::try_from(count).map_err(|_| truncated(self, nbytes))?;
            let bytes = self
                .b
                .get(start..start + nbytes as usize)
                .unwrap_or_default();
            let mut out = Vec::with_capacity(n);
            for i in 0..n {
                let byte = bytes.get(i / 8).copied().unwrap_or(0);
                let bit = (byte >> (7 - (i % 8))) & 1;
                out.push(
                    T::from_i64(i64::from(bit))
                        .ok_or_else(|| self.err(start, format!("{what}: bad value")))?,
                );
            }
            self.pos = start + nbytes as usize;
            return Ok(out);
        };
        let need = count.saturating_mul(size as u64);
        let n = check_count(
            self.path,
            Location::File,
            what,
            count,
            size as u64,
            self.remaining(),
        )
        .map_err(|_| truncated(self, need))?;
        let bytes = self
            .b
            .get(start..start + n * size)
            .ok_or_else(|| truncated(self, need))?;
        let mut out = Vec::with_capacity(n);
        let bad = |c: &Self, i: usize| {
            c.err(
                start + i * size,
                format!("{what}: value {i} is out of range"),
            )
        };
        macro_rules! conv {
            ($t:ty, $f:ident, $via:ty) => {
                for (i, ch) in bytes.chunks_exact(size).enumerate() {
                    let mut a = [0u8; std::mem::size_of::<$t>()];
                    a.copy_from_slice(ch);
                    let v = <$t>::from_be_bytes(a);
                    out.push(T::$f(<$via>::from(v)).ok_or_else(|| bad(self, i))?);
                }
            };
        }
        match dt {
            DType::U8 => conv!(u8, from_i64, i64),
            DType::I8 => conv!(i8, from_i64, i64),
            DType::I16 => conv!(i16, from_i64, i64),
            DType::U16 => conv!(u16, from_i64, i64),
            DType::I32 | DType::IdType => conv!(i32, from_i64, i64),
            DType::U32 => conv!(u32, from_i64, i64),
            DType::I64 => conv!(i64, from_i64, i64),
            DType::U64 => conv!(u64, from_u64, u64),
            DType::F32 => conv!(f32, from_f32, f32),
            DType::F64 => conv!(f64, from_f64, f64),
            DType::Bit | DType::Str => {}
        }
        self.pos = start + n * size;
        Ok(out)
    }

    fn ascii_array<T: Num>(
        &mut self,
        at: usize,
        count: u64,
        dt: DType,
        what: &str,
    ) -> Result<Vec<T>, ImportError> {
        let n = self.check(at, what, count, 2)?;
        let mut out = Vec::with_capacity(n);
        for i in 0..n {
            let Some((wat, w)) = self.next_word() else {
                return Err(self.err(
                    self.pos,
                    format!("{what}: the file ends after {i} of {n} values"),
                ));
            };
            let v = parse_number::<T>(w, dt).ok_or_else(|| {
                self.err(
                    wat,
                    format!("{what}: bad number '{}' (value {i} of {n})", show(w)),
                )
            })?;
            out.push(v);
        }
        Ok(out)
    }

    /// Skips `count` values that tetvis does not keep (strings, lookup tables): numbers are
    /// read and dropped, strings skipped by their encoding.
    pub(super) fn skip_values(
        &mut self,
        at: usize,
        count: u64,
        dt: DType,
        what: &str,
    ) -> Result<(), ImportError> {
        if dt != DType::Str {
            // Read in bounded pieces so nothing large is kept.
            let mut left = count;
            while left > 0 {
                let k = left.min(1 << 16);
                let _: Vec<f64> = self.array(at, k, dt, what)?;
                left -= k;
            }
            return Ok(());
        }
        let n = self.check(at, what, count, 1)?;
        if self.binary {
            // Each string: a length in 1, 2, 4 or 8 bytes (the top two bits of the first byte
            // say which), then that many bytes.
            for i in 0..n {
                let p = self.pos;
                let first = *self.b.get(p).ok_or_else(|| {
                    self.err(
                        p,
                        format!("{what}: binary data truncated at string {i} of {n}"),
                    )
                })?;
                let (hdr, len) = match first >> 6 {
                    3 => (1usize, u64::from(first & 0x3f)),
                    2 => (
                        2,
                        self.be_uint(p, 2).map(|v| v & 0x3fff).unwrap_or(u64::MAX),
                    ),
                    1 => (
                        4,
                        self.be_uint(p, 4)
                            .map(|v| v & 0x3fff_ffff)
                            .unwrap_or(u64::MAX),
                    ),
                    _ => (8, self.be_uint(p, 8).unwrap_or(u64::MAX)),
                };
                let end = (p as u64)
                    .checked_add(hdr as u64)
                    .and_then(|e| e.checked_add(len))
                    .filter(|&e| e <= self.b.len() as u64)
                    .ok_or_else(|| {
                        self.err(
                            p,
                            format!("{what}: binary data truncated at string {i} of {n}"),
                        )
                    })?;
                self.pos = end as usize;
            }
        } else {
            // One string per line, after the array's header line.
            let _ = self.line();
            for i in 0..n {
                if self.line().is_none() {
                    return Err(self.err(
                        self.pos,
                        format!("{what}: the file ends after {i} of {n} strings"),
                    ));
                }
            }
        }
        Ok(())
    }

    fn be_uint(&self, at: usize, len: usize) -> Option<u64> {
        let s = self.b.get(at..at.checked_add(len)?)?;
        Some(s.iter().fold(0u64, |a, &c| (a << 8) | u64::from(c)))
    }

    /// Skips a `METADATA` block if one comes next (VTK 9 writes them after arrays):
    /// `COMPONENT_NAMES` (one line per component), `INFORMATION n` (two lines per key), up to
    /// a blank line.
    pub(super) fn skip_metadata(&mut self, components: usize) {
        let save = self.pos;
        match self.next_word() {
            Some((_, w)) if w.eq_ignore_ascii_case(b"METADATA") => {}
            _ => {
                self.pos = save;
                return;
            }
        }
        let _ = self.line();
        while let Some(l) = self.line() {
            let words: Vec<&[u8]> = l
                .split(|&c| is_space(c))
                .filter(|w| !w.is_empty())
                .collect();
            let Some(first) = words.first() else {
                break;
            };
            if first.eq_ignore_ascii_case(b"COMPONENT_NAMES") {
                for _ in 0..components {
                    if self.line().is_none() {
                        return;
                    }
                }
            } else if first.eq_ignore_ascii_case(b"INFORMATION") {
                let keys = words
                    .get(1)
                    .and_then(|w| std::str::from_utf8(w).ok())
                    .and_then(|s| s.parse::<u64>().ok())
                    .unwrap_or(0);
                for _ in 0..keys.saturating_mul(2) {
                    if self.line().is_none() {
                        return;
                    }
                }
            }
        }
    }
}

/// Parses one ASCII number of type `dt`.
fn parse_number<T: Num>(w: &[u8], dt: DType) -> Option<T> {
    let s = std::str::from_utf8(w).ok()?;
    match dt {
        DType::F32 => T::from_f32(s.parse::<f32>().ok()?),
        DType::F64 => T::from_f64(s.parse::<f64>().ok()?),
        _ if dt.is_integer() => {
            if let Ok(v) = s.parse::<i64>() {
                T::from_i64(v)
            } else if let Ok(v) = s.parse::<u64>() {
                T::from_u64(v)
            } else {
                // Tolerate integers written as reals ("1.0"), as some writers do.
                let v = s.parse::<f64>().ok()?;
                if v.is_finite() && v.fract() == 0.0 {
                    T::from_f64(v)
                } else {
                    None
                }
            }
        }
        _ => None,
    }
}

/// A word from the file, shortened and made printable for a message.
pub(super) fn show(w: &[u8]) -> String {
    let s: String = String::from_utf8_lossy(w.get(..w.len().min(40)).unwrap_or_default())
        .chars()
        .map(|c| if c.is_control() { '?' } else { c })
        .collect();
    if w.len() > 40 {
        format!("{s}…")
    } else {
        s
    }
}

/// Decodes `%XX` escapes in a name (VTK writes spaces as `%20`).
pub(super) fn decode_name(w: &[u8]) -> String {
    let mut out = Vec::with_capacity(w.len());
    let mut i = 0;
    while let Some(&c) = w.get(i) {
        if c == b'%' {
            let hex = w
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok());
            if let Some(v) = hex {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(c);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cur(b: &[u8], binary: bool) -> Cursor<'_> {
        let mut c = Cursor::new(Path::new("t.vtk"), b);
        c.binary = binary;
        c
    }

    #[test]
    fn names_are_decoded() {
        assert_eq!(decode_name(b"Spatial%20Cell%20Data"), "Spatial Cell Data");
        assert_eq!(decode_name(b"a%2"), "a%2");
        assert_eq!(decode_name(b"100%25"), "100%");
    }

    #[test]
    fn types_parse_in_any_case() {
        assert_eq!(DType::parse(b"vtktypeint64"), Some(DType::I64));
        assert_eq!(DType::parse(b"vtkIdType"), Some(DType::IdType));
        assert_eq!(DType::parse(b"UNSIGNED_CHAR"), Some(DType::U8));
        assert_eq!(DType::parse(b"quad"), None);
    }

    #[test]
    fn ascii_numbers_and_errors() -> Result<(), ImportError> {
        let mut c = cur(b"1 2.5\n-3e2 nan", false);
        let v: Vec<f64> = c.array(0, 4, DType::F64, "x")?;
        assert_eq!(&v[..3], &[1.0, 2.5, -300.0]);
        assert!(v[3].is_nan());
        let mut c = cur(b"1 2\nx3", false);
        let e = c
            .array::<f32>(0, 3, DType::F32, "x")
            .err()
            .map(|e| e.to_string());
        assert_eq!(
            e.as_deref(),
            Some("t.vtk, line 2: x: bad number 'x3' (value 2 of 3)")
        );
        let mut c = cur(b"1 2.5", false);
        assert!(c.array::<i64>(0, 2, DType::I32, "ids").is_err());
        Ok(())
    }

    #[test]
    fn binary_numbers_bits_and_truncation() -> Result<(), ImportError> {
        let b = [0x3f, 0x80, 0, 0, 0xc0, 0, 0, 0];
        let v: Vec<f32> = cur(&b, true).array(0, 2, DType::F32, "x")?;
        assert_eq!(v, vec![1.0, -2.0]);
        let v: Vec<i64> = cur(&[0xff, 0xfe], true).array(0, 1, DType::I16, "x")?;
        assert_eq!(v, vec![-2]);
        let v: Vec<f32> = cur(&[0xb0], true).array(0, 4, DType::Bit, "x")?;
        assert_eq!(v, vec![1.0, 0.0, 1.0, 1.0]);
        let e = cur(&b, true)
            .array::<f64>(0, 3, DType::F32, "x")
            .err()
            .map(|e| e.to_string());
        assert_eq!(
            e.as_deref(),
            Some("t.vtk, byte 0: x: binary data truncated: 3 values need 12 bytes, only 8 remain")
        );
        Ok(())
    }

    #[test]
    fn strings_are_skipped_by_their_encoding() -> Result<(), ImportError> {
        let b = b"\xc3a b\xc0\xc3ccc\xc1d\nNEXT";
        let mut c = cur(b, true);
        c.skip_values(0, 4, DType::Str, "s")?;
        assert_eq!(c.next_word().map(|w| w.1), Some(&b"NEXT"[..]));
        let mut c = cur(b"\xc5ab", true);
        assert!(c.skip_values(0, 1, DType::Str, "s").is_err());
        let mut c = cur(b"s 1 3 string\na%20b\n\nc\nNEXT", false);
        for _ in 0..4 {
            let _ = c.word("x")?;
        }
        c.skip_values(0, 3, DType::Str, "s")?;
        assert_eq!(c.next_word().map(|w| w.1), Some(&b"NEXT"[..]));
        Ok(())
    }

    #[test]
    fn metadata_blocks_are_skipped() {
        let b = b"\nMETADATA\nCOMPONENT_NAMES\n\nyy\n\nINFORMATION 1\nNAME A LOCATION B\nDATA 2 0 1\n\nSCALARS";
        let mut c = cur(b, false);
        c.skip_metadata(3);
        assert_eq!(c.next_word().map(|w| w.1), Some(&b"SCALARS"[..]));
        let mut c = cur(b"\nSCALARS", false);
        c.skip_metadata(1);
        assert_eq!(c.next_word().map(|w| w.1), Some(&b"SCALARS"[..]));
    }
}
