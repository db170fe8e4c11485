//! A byte cursor over a text (or mixed text and binary) file with a whitespace tokenizer and
//! fast number parsing, shared by the Gmsh, MEDIT and TetGen readers. Errors name the file and
//! the line (or the byte, for binary sections); line numbers are only counted when an error
//! is made, so reading stays linear.

use std::path::Path;

use crate::error::{ImportError, Location};
use crate::io::check_count;
// ---------------------------------------------------------------------------------------------
// A byte cursor with a whitespace tokenizer, for the Gmsh, MEDIT and TetGen readers.
// ---------------------------------------------------------------------------------------------

/// Whether `c` separates tokens.
#[inline]
pub(crate) fn is_space(c: u8) -> bool {
    matches!(c, b' ' | b'\t' | b'\n' | b'\r' | 0x0b | 0x0c)
}

/// A token for messages: lossy UTF-8, at most 40 characters.
pub(crate) fn show(t: &[u8]) -> String {
    let s = String::from_utf8_lossy(t.get(..40).unwrap_or(t));
    if t.len() > 40 {
        format!("{s}…")
    } else {
        s.into_owned()
    }
}

/// Parses an unsigned decimal integer (an optional `+`, then digits).
#[inline]
pub(crate) fn parse_u64(t: &[u8]) -> Option<u64> {
    let t = t.strip_prefix(b"+").unwrap_or(t);
    if t.is_empty() {
        return None;
    }
    let mut v: u64 = 0;
    for &c in t {
        let d = c.wrapping_sub(b'0');
        if d > 9 {
            return None;
        }
        v = v.checked_mul(10)?.checked_add(u64::from(d))?;
    }
    Some(v)
}

/// Parses a signed decimal integer.
#[inline]
pub(crate) fn parse_i64(t: &[u8]) -> Option<i64> {
    match t.split_first() {
        Some((b'-', rest)) if !rest.starts_with(b"+") => {
            let v = parse_u64(rest)?;
            if v == 1 << 63 {
                Some(i64::MIN)
            } else {
                i64::try_from(v).ok().map(|v| -v)
            }
        }
        _ => i64::try_from(parse_u64(t)?).ok(),
    }
}

/// Parses a floating-point number (Rust's grammar: `1`, `-1.5e-3`, `inf`, `nan`, …).
#[inline]
pub(crate) fn parse_f64(t: &[u8]) -> Option<f64> {
    std::str::from_utf8(t).ok()?.parse::<f64>().ok()
}

/// A position in a file's bytes, with a whitespace tokenizer and binary reads.
pub(crate) struct Cursor<'a> {
    /// The file, for messages.
    pub(crate) path: &'a Path,
    /// All of its bytes.
    pub(crate) b: &'a [u8],
    /// The next byte to read.
    pub(crate) pos: usize,
    /// Whether `#` starts a comment that runs to the end of the line.
    pub(crate) hash_comments: bool,
    /// Whether messages give byte offsets (binary files) instead of line numbers.
    pub(crate) byte_locations: bool,
}

impl<'a> Cursor<'a> {
    /// A cursor at the start of `b`.
    pub(crate) fn new(path: &'a Path, b: &'a [u8]) -> Self {
        Self {
            path,
            b,
            pos: 0,
            hash_comments: false,
            byte_locations: false,
        }
    }

    /// The 1-based line of byte `pos`.
    pub(crate) fn line_of(&self, pos: usize) -> u64 {
        let head = self.b.get(..pos.min(self.b.len())).unwrap_or(&[]);
        1 + head.iter().filter(|&&c| c == b'\n').count() as u64
    }

    /// The location of byte `pos` for messages.
    pub(crate) fn loc(&self, pos: usize) -> Location {
        if self.byte_locations {
            Location::Byte(pos as u64)
        } else {
            Location::Line(self.line_of(pos))
        }
    }

    /// A malformed-file error at byte `pos`.
    pub(crate) fn err(&self, pos: usize, msg: impl Into<String>) -> ImportError {
        ImportError::malformed(self.path, self.loc(pos), msg)
    }

    /// An unsupported-feature error at byte `pos`.
    pub(crate) fn unsupported(&self, pos: usize, msg: impl Into<String>) -> ImportError {
        ImportError::unsupported(self.path, self.loc(pos), msg)
    }

    /// Bytes not yet read.
    pub(crate) fn remaining(&self) -> usize {
        self.b.len().saturating_sub(self.pos)
    }

    /// Checks a count from the file against the bytes that remain (see [`check_count`]).
    pub(crate) fn check(
        &self,
        at: usize,
        what: &str,
        count: u64,
        min_bytes_each: u64,
    ) -> Result<usize, ImportError> {
        // The location costs a scan of the file for text: work it out only for the message.
        check_count(
            self.path,
            Location::File,
            what,
            count,
            min_bytes_each,
            self.remaining(),
        )
        .or_else(|_| {
            check_count(
                self.path,
                self.loc(at),
                what,
                count,
                min_bytes_each,
                self.remaining(),
            )
        })
    }

    /// Skips whitespace (and comments, where enabled).
    pub(crate) fn skip_ws(&mut self) {
        while let Some(&c) = self.b.get(self.pos) {
            if is_space(c) {
                self.pos += 1;
            } else if c == b'#' && self.hash_comments {
                self.skip_line();
            } else {
                break;
            }
        }
    }

    /// Moves past the next newline (or to the end).
    pub(crate) fn skip_line(&mut self) {
        let rest = self.b.get(self.pos..).unwrap_or(&[]);
        self.pos = match rest.iter().position(|&c| c == b'\n') {
            Some(k) => self.pos + k + 1,
            None => self.b.len(),
        };
    }

    /// Whether only whitespace (and comments) remain.
    pub(crate) fn at_eof(&mut self) -> bool {
        self.skip_ws();
        self.pos >= self.b.len()
    }

    /// The next token and its offset, or `None` at the end.
    #[inline]
    pub(crate) fn token(&mut self) -> Option<(usize, &'a [u8])> {
        self.skip_ws();
        let start = self.pos;
        let rest = self.b.get(start..)?;
        if rest.is_empty() {
            return None;
        }
        let hash = self.hash_comments;
        let len = rest
            .iter()
            .position(|&c| is_space(c) || (hash && c == b'#'))
            .unwrap_or(rest.len());
        self.pos = start + len;
        Some((start, rest.get(..len).unwrap_or(rest)))
    }

    /// The next token, or an error naming `what` was expected.
    #[inline]
    pub(crate) fn next(&mut self, what: &str) -> Result<(usize, &'a [u8]), ImportError> {
        match self.token() {
            Some(t) => Ok(t),
            None => Err(self.err(self.pos, format!("unexpected end of file: expected {what}"))),
        }
    }

    /// The next token as an unsigned integer.
    #[inline]
    pub(crate) fn u64(&mut self, what: &str) -> Result<u64, ImportError> {
        let (at, t) = self.next(what)?;
        parse_u64(t).ok_or_else(|| {
            self.err(
                at,
                format!(
                    "expected {what} (a non-negative integer), found '{}'",
                    show(t)
                ),
            )
        })
    }

    /// The next token as a signed integer.
    #[inline]
    pub(crate) fn i64(&mut self, what: &str) -> Result<i64, ImportError> {
        let (at, t) = self.next(what)?;
        parse_i64(t).ok_or_else(|| {
            self.err(
                at,
                format!("expected {what} (an integer), found '{}'", show(t)),
            )
        })
    }

    /// The next token as a number.
    #[inline]
    pub(crate) fn f64(&mut self, what: &str) -> Result<f64, ImportError> {
        let (at, t) = self.next(what)?;
        parse_f64(t).ok_or_else(|| {
            self.err(
                at,
                format!("expected {what} (a number), found '{}'", show(t)),
            )
        })
    }

    /// Skips spaces, tabs and `\r` and then one `\n`, which must come next: the end of the
    /// text line before binary data.
    pub(crate) fn end_line(&mut self, what: &str) -> Result<(), ImportError> {
        while let Some(&c) = self.b.get(self.pos) {
            match c {
                b' ' | b'\t' | b'\r' => self.pos += 1,
                b'\n' => {
                    self.pos += 1;
                    return Ok(());
                }
                _ => {
                    return Err(self.err(
                        self.pos,
                        format!("expected the end of the line after {what}"),
                    ))
                }
            }
        }
        Err(self.err(self.pos, format!("unexpected end of file after {what}")))
    }

    /// The next `n` bytes.
    #[inline]
    pub(crate) fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], ImportError> {
        let end = self.pos.checked_add(n);
        match end.and_then(|e| self.b.get(self.pos..e)) {
            Some(s) => {
                self.pos += n;
                Ok(s)
            }
            None => Err(self.err(
                self.pos,
                format!(
                    "unexpected end of file in {what}: {n} bytes needed, {} remain",
                    self.remaining()
                ),
            )),
        }
    }

    /// A binary 32-bit integer.
    #[inline]
    pub(crate) fn bin_i32(&mut self, le: bool, what: &str) -> Result<i32, ImportError> {
        let s = self.take(4, what)?;
        Ok(i32_at(s, le))
    }

    /// A binary 64-bit unsigned integer (`size_t`).
    #[inline]
    pub(crate) fn bin_u64(&mut self, le: bool, what: &str) -> Result<u64, ImportError> {
        let s = self.take(8, what)?;
        Ok(u64_at(s, le))
    }

    /// A binary double.
    #[inline]
    pub(crate) fn bin_f64(&mut self, le: bool, what: &str) -> Result<f64, ImportError> {
        let s = self.take(8, what)?;
        Ok(f64::from_bits(u64_at(s, le)))
    }
}

/// The first 4 bytes of `s` as an `i32` (0 if `s` is shorter).
#[inline]
pub(crate) fn i32_at(s: &[u8], le: bool) -> i32 {
    s.first_chunk::<4>().map_or(0, |a| {
        if le {
            i32::from_le_bytes(*a)
        } else {
            i32::from_be_bytes(*a)
        }
    })
}

/// The first 8 bytes of `s` as a `u64` (0 if `s` is shorter).
#[inline]
pub(crate) fn u64_at(s: &[u8], le: bool) -> u64 {
    s.first_chunk::<8>().map_or(0, |a| {
        if le {
            u64::from_le_bytes(*a)
        } else {
            u64::from_be_bytes(*a)
        }
    })
}

/// The first 8 bytes of `s` as an `f64`.
#[inline]
pub(crate) fn f64_at(s: &[u8], le: bool) -> f64 {
    f64::from_bits(u64_at(s, le))
}
