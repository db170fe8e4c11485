//! f32 premultiplied RGBA images, their PNG and OpenEXR output, and image comparison.
//!
//! An [`Image`] holds what a volume render produces before any background is known: per
//! pixel the emitted radiance `E` reaching the eye (rgb) and `a = 1 − T`, where `T` is the
//! transmittance of the volume along the pixel's ray. Compositing over a background `bg`
//! gives the radiance `I = E + T·bg` ([`Image::composited`]); both writers store `I`.
//!
//! - PNG: 8-bit RGB of `I`, either linear (clamped and rounded) or scaled by an exposure
//!   and encoded with the sRGB transfer curve.
//! - OpenEXR: single-part scanline file, no compression, four FLOAT channels `A, B, G, R`
//!   (the format requires channels sorted by name), increasing-y line order. [`read_exr`]
//!   reads such files back (FLOAT or HALF channels), for tests and benchmarks.
//!
//! Both writes are atomic ([`tetvis_mesh::io::write_atomic`]): a temporary file in the
//! destination folder is renamed onto the destination once complete, so a failure leaves
//! neither a partial image nor a temporary file behind.
//!
//! [`read_exr`]: Image::read_exr

use std::io::Write;
use std::path::Path;

use crate::RenderError;

/// The largest pixel count an [`Image`] may have (2^28, 4 GiB of f32 RGBA).
pub const MAX_PIXELS: u64 = 1 << 28;

/// f32 premultiplied RGBA: rgb = emitted radiance E reaching the eye from the volume,
/// a = 1 − transmittance. Row 0 is the top; pixel (i, j) = column i, row j.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    width: u32,
    height: u32,
    data: Vec<[f32; 4]>,
}

/// Checks an image size and returns its pixel count.
fn pixel_count(width: u32, height: u32) -> Result<usize, RenderError> {
    let n = u64::from(width) * u64::from(height);
    if n == 0 || n > MAX_PIXELS {
        return Err(RenderError::BadOptions(format!(
            "image size {width}×{height} must be at least 1×1 and at most {MAX_PIXELS} pixels"
        )));
    }
    usize::try_from(n).map_err(|_| {
        RenderError::BadOptions(format!("image size {width}×{height} is too large here"))
    })
}

/// The sRGB transfer curve (IEC 61966-2-1) of a linear value in [0, 1].
#[must_use]
pub fn srgb_encode(v: f64) -> f64 {
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// A value in [0, 1] (NaN as 0) as a byte, rounded to nearest.
fn to_byte(v: f64) -> u8 {
    let c = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    // c·255 + 0.5 lies in [0.5, 255.5]; the cast truncates into 0..=255.
    (c * 255.0 + 0.5) as u8
}

fn write_error(path: &Path, reason: impl std::fmt::Display) -> RenderError {
    RenderError::Write {
        path: path.to_path_buf(),
        reason: reason.to_string(),
    }
}

/// Writes through [`tetvis_mesh::io::write_atomic`], mapping its error.
fn atomic(
    path: &Path,
    f: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), RenderError> {
    tetvis_mesh::io::write_atomic(path, f).map_err(|e| write_error(path, e))
}

impl Image {
    /// A transparent black image (E = 0, a = 0).
    ///
    /// # Errors
    /// [`RenderError::BadOptions`] when a side is 0 or the pixel count exceeds
    /// [`MAX_PIXELS`].
    pub fn new(width: u32, height: u32) -> Result<Self, RenderError> {
        let n = pixel_count(width, height)?;
        Ok(Self {
            width,
            height,
            data: vec![[0.0; 4]; n],
        })
    }

    /// An image from its pixels, row after row from the top.
    ///
    /// # Errors
    /// [`RenderError::BadOptions`] for a bad size or when `pixels` does not hold exactly
    /// `width·height` pixels.
    pub fn from_pixels(
        width: u32,
        height: u32,
        pixels: Vec<[f32; 4]>,
    ) -> Result<Self, RenderError> {
        let n = pixel_count(width, height)?;
        if pixels.len() != n {
            return Err(RenderError::BadOptions(format!(
                "{} pixels given for a {width}×{height} image",
                pixels.len()
            )));
        }
        Ok(Self {
            width,
            height,
            data: pixels,
        })
    }

    /// Width in pixels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// All pixels, row after row from the top.
    #[must_use]
    pub fn pixels(&self) -> &[[f32; 4]] {
        &self.data
    }

    /// All pixels, mutable, row after row from the top.
    pub fn pixels_mut(&mut self) -> &mut [[f32; 4]] {
        &mut self.data
    }

    /// Pixel (column `i`, row `j`); transparent black outside the image.
    #[must_use]
    pub fn get(&self, i: u32, j: u32) -> [f32; 4] {
        if i >= self.width || j >= self.height {
            return [0.0; 4];
        }
        let k = j as usize * self.width as usize + i as usize;
        self.data.get(k).copied().unwrap_or([0.0; 4])
    }

    /// Radiance reaching the eye with the background behind: I = E + T·bg, per channel
    /// (f64 math, f32 out), and alpha = 1 − T.
    #[must_use]
    pub fn composited(&self, background: [f32; 3]) -> Vec<[f32; 4]> {
        self.data
            .iter()
            .map(|&p| composite_pixel(p, background))
            .collect()
    }

    /// PNG, 8-bit RGB of I = E + T·bg: linear values clamped to [0, 1] and rounded (no tone
    /// curve) when `exposure` is None; with Some(ev): scaled by 2^ev then encoded with the
    /// sRGB transfer curve. Atomic write (temp file in the same directory, then rename;
    /// nothing left behind on failure).
    ///
    /// # Errors
    /// [`RenderError::BadOptions`] for a non-finite exposure; [`RenderError::Write`] when
    /// the file cannot be written.
    pub fn write_png(
        &self,
        path: &Path,
        background: [f32; 3],
        exposure: Option<f64>,
    ) -> Result<(), RenderError> {
        let bytes = self.png_bytes(background, exposure)?;
        let (w, h) = (self.width, self.height);
        atomic(path, |out| {
            let mut enc = png::Encoder::new(out, w, h);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            if exposure.is_some() {
                enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
            }
            let mut writer = enc.write_header().map_err(std::io::Error::other)?;
            writer
                .write_image_data(&bytes)
                .map_err(std::io::Error::other)?;
            writer.finish().map_err(std::io::Error::other)
        })
    }

    /// The 8-bit RGB bytes [`Image::write_png`] stores, row after row from the top.
    ///
    /// # Errors
    /// [`RenderError::BadOptions`] for a non-finite exposure.
    pub fn png_bytes(
        &self,
        background: [f32; 3],
        exposure: Option<f64>,
    ) -> Result<Vec<u8>, RenderError> {
        let scale = match exposure {
            None => None,
            Some(ev) if ev.is_finite() => Some(ev.exp2()),
            Some(ev) => {
                return Err(RenderError::BadOptions(format!(
                    "exposure {ev} is not a finite number of stops"
                )))
            }
        };
        let mut bytes = Vec::with_capacity(self.data.len() * 3);
        for &p in &self.data {
            let c = composite_pixel(p, background);
            for &v in &c[..3] {
                let v = f64::from(v);
                bytes.push(match scale {
                    None => to_byte(v),
                    Some(s) => {
                        let x = v * s;
                        let x = if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) };
                        to_byte(srgb_encode(x))
                    }
                });
            }
        }
        Ok(bytes)
    }

    /// OpenEXR, f32 linear RGBA: R,G,B = I = E + T·bg (plain radiance, not premultiplied
    /// again), A = 1 − T. Atomic write.
    ///
    /// # Errors
    /// [`RenderError::Write`] when the file cannot be written.
    pub fn write_exr(&self, path: &Path, background: [f32; 3]) -> Result<(), RenderError> {
        atomic(path, |out| write_exr_to(self, background, out))
    }

    /// Reads an uncompressed scanline FLOAT (or HALF) RGBA EXR such as
    /// [`Image::write_exr`] writes, giving (width, height, rgba rows from the top). A file
    /// without an `A` channel reads as opaque (A = 1).
    ///
    /// # Errors
    /// [`RenderError::BadOptions`] naming the file for anything else: unreadable, not
    /// OpenEXR, tiled, deep or multi-part, compressed, missing R, G or B, UINT channels,
    /// subsampled channels, truncated data.
    pub fn read_exr(path: &Path) -> Result<(u32, u32, Vec<[f32; 4]>), RenderError> {
        let bytes = std::fs::read(path)
            .map_err(|e| RenderError::BadOptions(format!("cannot read {}: {e}", path.display())))?;
        decode_exr(&bytes).map_err(|e| RenderError::BadOptions(format!("{}: {e}", path.display())))
    }

    /// Writes by extension: .png or .exr (case-insensitive); `exposure` applies to PNG only.
    ///
    /// # Errors
    /// [`RenderError::BadOptions`] naming the supported extensions for any other; the
    /// errors of [`Image::write_png`] and [`Image::write_exr`].
    pub fn write(
        &self,
        path: &Path,
        background: [f32; 3],
        exposure: Option<f64>,
    ) -> Result<(), RenderError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("png") => self.write_png(path, background, exposure),
            Some("exr") => self.write_exr(path, background),
            _ => Err(RenderError::BadOptions(format!(
                "cannot write {}: images are written as .png or .exr",
                path.display()
            ))),
        }
    }
}

fn composite_pixel(p: [f32; 4], bg: [f32; 3]) -> [f32; 4] {
    let t = 1.0 - f64::from(p[3]);
    let c = |k: usize| (f64::from(p[k]) + t * f64::from(bg[k])) as f32;
    [c(0), c(1), c(2), p[3]]
}

// ---------------------------------------------------------------------------------------
// OpenEXR

/// The four magic bytes of an OpenEXR file (0x762f3101 little-endian).
const EXR_MAGIC: [u8; 4] = [0x76, 0x2f, 0x31, 0x01];
/// Pixel types of a channel.
const EXR_UINT: i32 = 0;
const EXR_HALF: i32 = 1;
const EXR_FLOAT: i32 = 2;

fn attribute(out: &mut Vec<u8>, name: &str, ty: &str, value: &[u8]) {
    out.extend_from_slice(name.as_bytes());
    out.push(0);
    out.extend_from_slice(ty.as_bytes());
    out.push(0);
    // Attribute values here are at most a few dozen bytes.
    out.extend_from_slice(&(value.len() as i32).to_le_bytes());
    out.extend_from_slice(value);
}

fn box2i(w: u32, h: u32) -> Vec<u8> {
    let mut v = Vec::with_capacity(16);
    for x in [0, 0, w as i32 - 1, h as i32 - 1] {
        v.extend_from_slice(&x.to_le_bytes());
    }
    v
}

/// Writes a single-part, uncompressed, scanline OpenEXR file with FLOAT channels A, B, G, R
/// from the pixels of `im` composited over `bg`, one scanline at a time. The size has been
/// checked by [`Image`] (at most 2^28 pixels, so every i32 and offset below fits).
fn write_exr_to(im: &Image, bg: [f32; 3], out: &mut dyn Write) -> std::io::Result<()> {
    let (w, h) = (im.width as usize, im.height as usize);
    let line_bytes = w * 16;
    let mut head = Vec::with_capacity(400);
    head.extend_from_slice(&EXR_MAGIC);
    head.extend_from_slice(&2u32.to_le_bytes()); // version 2, single-part scanline, short names
    let mut chlist = Vec::new();
    for name in ["A", "B", "G", "R"] {
        chlist.extend_from_slice(name.as_bytes());
        chlist.push(0);
        chlist.extend_from_slice(&EXR_FLOAT.to_le_bytes());
        chlist.extend_from_slice(&[0, 0, 0, 0]); // pLinear, reserved
        chlist.extend_from_slice(&1i32.to_le_bytes()); // xSampling
        chlist.extend_from_slice(&1i32.to_le_bytes()); // ySampling
    }
    chlist.push(0);
    attribute(&mut head, "channels", "chlist", &chlist);
    attribute(&mut head, "compression", "compression", &[0]); // NO_COMPRESSION
    let window = box2i(im.width, im.height);
    attribute(&mut head, "dataWindow", "box2i", &window);
    attribute(&mut head, "displayWindow", "box2i", &window);
    attribute(&mut head, "lineOrder", "lineOrder", &[0]); // INCREASING_Y
    attribute(&mut head, "pixelAspectRatio", "float", &1f32.to_le_bytes());
    let mut center = 0f32.to_le_bytes().to_vec();
    center.extend_from_slice(&0f32.to_le_bytes());
    attribute(&mut head, "screenWindowCenter", "v2f", &center);
    attribute(&mut head, "screenWindowWidth", "float", &1f32.to_le_bytes());
    head.push(0); // end of header
    out.write_all(&head)?;
    let first_block = (head.len() + 8 * h) as u64;
    let block_bytes = (8 + line_bytes) as u64;
    let mut table = Vec::with_capacity(8 * h);
    for y in 0..h as u64 {
        table.extend_from_slice(&(first_block + y * block_bytes).to_le_bytes());
    }
    out.write_all(&table)?;
    let mut line = Vec::with_capacity(8 + line_bytes);
    for (y, row) in im.data.chunks_exact(w).enumerate() {
        line.clear();
        line.extend_from_slice(&(y as i32).to_le_bytes());
        line.extend_from_slice(&(line_bytes as i32).to_le_bytes());
        let row: Vec<[f32; 4]> = row.iter().map(|&p| composite_pixel(p, bg)).collect();
        // Channels in header order: A, B, G, R = indices 3, 2, 1, 0.
        for c in [3, 2, 1, 0] {
            for p in &row {
                line.extend_from_slice(&p[c].to_le_bytes());
            }
        }
        out.write_all(&line)?;
    }
    Ok(())
}

/// A little reader over a byte slice whose errors say what was being read.
struct Bytes<'a> {
    data: &'a [u8],
    at: usize,
}

impl<'a> Bytes<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], String> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.data.len())
            .ok_or_else(|| format!("file ends inside {what} (at byte {})", self.at))?;
        let s = &self.data[self.at..end];
        self.at = end;
        Ok(s)
    }

    fn array<const K: usize>(&mut self, what: &str) -> Result<[u8; K], String> {
        let s = self.take(K, what)?;
        let mut a = [0u8; K];
        a.copy_from_slice(s);
        Ok(a)
    }

    fn i32(&mut self, what: &str) -> Result<i32, String> {
        self.array::<4>(what).map(i32::from_le_bytes)
    }

    /// A NUL-terminated name of at most 255 bytes.
    fn name(&mut self, what: &str) -> Result<&'a str, String> {
        let rest = &self.data[self.at.min(self.data.len())..];
        let len = rest
            .iter()
            .take(256)
            .position(|&b| b == 0)
            .ok_or_else(|| format!("{what} is not NUL-terminated within 255 bytes"))?;
        let s = std::str::from_utf8(&rest[..len]).map_err(|_| format!("{what} is not UTF-8"))?;
        self.at += len + 1;
        Ok(s)
    }
}

/// A channel of a parsed header.
struct Channel {
    name: String,
    pixel_type: i32,
}

impl Channel {
    fn bytes(&self) -> usize {
        if self.pixel_type == EXR_HALF {
            2
        } else {
            4
        }
    }
}

fn parse_chlist(value: &[u8]) -> Result<Vec<Channel>, String> {
    let mut b = Bytes { data: value, at: 0 };
    let mut channels = Vec::new();
    loop {
        let name = b.name("a channel name")?;
        if name.is_empty() {
            return Ok(channels);
        }
        let pixel_type = b.i32("a channel's pixel type")?;
        b.take(4, "a channel's flags")?;
        let xs = b.i32("a channel's x sampling")?;
        let ys = b.i32("a channel's y sampling")?;
        match pixel_type {
            EXR_HALF | EXR_FLOAT => {}
            EXR_UINT => {
                return Err(format!(
                    "channel {name} is UINT; only HALF and FLOAT are read"
                ))
            }
            t => return Err(format!("channel {name} has unknown pixel type {t}")),
        }
        if (xs, ys) != (1, 1) {
            return Err(format!(
                "channel {name} is subsampled ({xs}, {ys}); only full-resolution channels are read"
            ));
        }
        channels.push(Channel {
            name: name.to_string(),
            pixel_type,
        });
    }
}

/// IEEE half to f32 (exact).
#[must_use]
pub fn half_to_f32(h: u16) -> f32 {
    let sign = if h & 0x8000 == 0 { 1.0 } else { -1.0 };
    let exp = i32::from((h >> 10) & 0x1f);
    let frac = f32::from(h & 0x3ff);
    match exp {
        0 => sign * frac * (-24f32).exp2(),
        31 if frac == 0.0 => sign * f32::INFINITY,
        31 => f32::NAN,
        e => sign * (1.0 + frac / 1024.0) * ((e - 15) as f32).exp2(),
    }
}

fn decode_exr(data: &[u8]) -> Result<(u32, u32, Vec<[f32; 4]>), String> {
    let mut b = Bytes { data, at: 0 };
    if b.array::<4>("the magic number")? != EXR_MAGIC {
        return Err("not an OpenEXR file (bad magic number)".into());
    }
    let version = u32::from_le_bytes(b.array::<4>("the version")?);
    if version & 0xff != 2 {
        return Err(format!(
            "OpenEXR version {} is not supported",
            version & 0xff
        ));
    }
    if version & 0x200 != 0 {
        return Err("tiled OpenEXR files are not supported (scanline only)".into());
    }
    if version & 0x800 != 0 {
        return Err("deep OpenEXR files are not supported".into());
    }
    if version & 0x1000 != 0 {
        return Err("multi-part OpenEXR files are not supported".into());
    }
    let mut channels = None;
    let mut compression = None;
    let mut window = None;
    loop {
        let name = b.name("an attribute name")?;
        if name.is_empty() {
            break;
        }
        let ty = b.name("an attribute type")?;
        let size = usize::try_from(b.i32("an attribute size")?)
            .map_err(|_| format!("attribute {name} has a negative size"))?;
        let value = b.take(size, "an attribute value")?;
        match (name, ty) {
            ("channels", "chlist") => channels = Some(parse_chlist(value)?),
            ("compression", "compression") => compression = value.first().copied(),
            ("dataWindow", "box2i") if value.len() == 16 => {
                let v = |k: usize| {
                    let mut a = [0u8; 4];
                    a.copy_from_slice(&value[4 * k..4 * k + 4]);
                    i64::from(i32::from_le_bytes(a))
                };
                window = Some([v(0), v(1), v(2), v(3)]);
            }
            _ => {}
        }
    }
    let channels = channels.ok_or("the header has no channels attribute")?;
    match compression {
        Some(0) => {}
        Some(c) => {
            return Err(format!(
                "compression {c} is not supported (only uncompressed)"
            ))
        }
        None => return Err("the header has no compression attribute".into()),
    }
    let [x0, y0, x1, y1] = window.ok_or("the header has no dataWindow attribute")?;
    let (w, h) = (x1 - x0 + 1, y1 - y0 + 1);
    // Each side is below 2^33, so the product cannot overflow once both are checked.
    if w < 1
        || h < 1
        || w as u64 > MAX_PIXELS
        || h as u64 > MAX_PIXELS
        || (w * h) as u64 > MAX_PIXELS
    {
        return Err(format!("data window {w}×{h} is empty or too large"));
    }
    let find = |n: &str| channels.iter().position(|c| c.name == n);
    let [r, g, bl] = ["R", "G", "B"].map(find);
    let (Some(r), Some(g), Some(bl)) = (r, g, bl) else {
        return Err("the file lacks one of the channels R, G, B".into());
    };
    let a = find("A");
    // Offsets of each channel inside a line, in header order.
    let (w, h) = (w as usize, h as usize);
    let mut starts = Vec::with_capacity(channels.len());
    let mut line_bytes = 0usize;
    for c in &channels {
        starts.push(line_bytes);
        line_bytes = line_bytes.saturating_add(c.bytes() * w);
    }
    // The offset table and the data must fit in the file before anything is allocated.
    if h.saturating_mul(line_bytes.saturating_add(16)) > data.len() {
        return Err(format!(
            "file of {} bytes is too short for {w}×{h} pixels",
            data.len()
        ));
    }
    let mut offsets = Vec::with_capacity(h);
    for _ in 0..h {
        offsets.push(u64::from_le_bytes(b.array::<8>("the offset table")?));
    }
    let mut rgba = vec![[0f32, 0.0, 0.0, 1.0]; w * h];
    let mut seen = vec![false; h];
    for off in offsets {
        let at = usize::try_from(off).map_err(|_| "offset out of range".to_string())?;
        let mut blk = Bytes { data, at };
        let y = i64::from(blk.i32("a scanline's y")?) - y0;
        let size = blk.i32("a scanline's size")?;
        let row = usize::try_from(y)
            .ok()
            .filter(|&y| y < h)
            .ok_or_else(|| format!("scanline y = {} is outside the data window", y + y0))?;
        if usize::try_from(size).ok() != Some(line_bytes) {
            return Err(format!(
                "scanline {row} holds {size} bytes, not {line_bytes}"
            ));
        }
        if std::mem::replace(&mut seen[row], true) {
            return Err(format!("scanline {row} appears twice"));
        }
        let line = blk.take(line_bytes, "a scanline")?;
        let read = |ch: usize, i: usize| -> f32 {
            let c = &channels[ch];
            let p = starts[ch] + i * c.bytes();
            if c.pixel_type == EXR_HALF {
                half_to_f32(u16::from_le_bytes([line[p], line[p + 1]]))
            } else {
                f32::from_le_bytes([line[p], line[p + 1], line[p + 2], line[p + 3]])
            }
        };
        for (i, px) in rgba[row * w..(row + 1) * w].iter_mut().enumerate() {
            *px = [
                read(r, i),
                read(g, i),
                read(bl, i),
                a.map_or(1.0, |a| read(a, i)),
            ];
        }
    }
    Ok((w as u32, h as u32, rgba))
}

// ---------------------------------------------------------------------------------------
// Comparison

/// Image comparison for tests and the benchmark: over all pixels and the 4 channels of
/// premultiplied RGBA.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImageDiff {
    /// The largest absolute difference of one channel of one pixel (infinite where exactly
    /// one of the two values is NaN, 0 where both are).
    pub max_abs: f64,
    /// Root mean square difference over all pixels and channels.
    pub rmse: f64,
    /// 20·log10(1 / rmse): infinite when the images are equal.
    pub psnr: f64,
    /// (column, row) of a pixel holding `max_abs` (the first in row order).
    pub worst_pixel: (u32, u32),
}

/// |a − b| of two channel values with the NaN conventions of [`ImageDiff::max_abs`].
fn channel_diff(a: f32, b: f32) -> f64 {
    match (a.is_nan(), b.is_nan()) {
        (true, true) => 0.0,
        (false, false) => (f64::from(a) - f64::from(b)).abs(),
        _ => f64::INFINITY,
    }
}

fn same_size(a: &Image, b: &Image) -> Result<(), RenderError> {
    if (a.width, a.height) == (b.width, b.height) {
        Ok(())
    } else {
        Err(RenderError::BadOptions(format!(
            "cannot compare a {}×{} image with a {}×{} one",
            a.width, a.height, b.width, b.height
        )))
    }
}

/// Compares two images of the same size channel by channel (premultiplied RGBA).
///
/// # Errors
/// [`RenderError::BadOptions`] when the sizes differ.
pub fn compare(a: &Image, b: &Image) -> Result<ImageDiff, RenderError> {
    same_size(a, b)?;
    let mut max_abs = 0.0f64;
    let mut worst = 0usize;
    let mut sum = 0.0f64;
    for (k, (p, q)) in a.data.iter().zip(&b.data).enumerate() {
        for c in 0..4 {
            let d = channel_diff(p[c], q[c]);
            sum += d * d;
            if d > max_abs {
                max_abs = d;
                worst = k;
            }
        }
    }
    let rmse = (sum / (4 * a.data.len()) as f64).sqrt();
    let psnr = if rmse == 0.0 {
        f64::INFINITY
    } else {
        -20.0 * rmse.log10()
    };
    let w = a.width as usize;
    Ok(ImageDiff {
        max_abs,
        rmse,
        psnr,
        worst_pixel: ((worst % w) as u32, (worst / w) as u32),
    })
}

/// An error map: per pixel |a − b| maximised over the 4 channels, scaled so that the
/// largest is white, as an opaque grey image (all black when the images are equal; a
/// pixel with an infinite difference is white and finite ones are then black).
///
/// # Errors
/// [`RenderError::BadOptions`] when the sizes differ.
pub fn error_map(a: &Image, b: &Image) -> Result<Image, RenderError> {
    same_size(a, b)?;
    let errs: Vec<f64> = a
        .data
        .iter()
        .zip(&b.data)
        .map(|(p, q)| (0..4).map(|c| channel_diff(p[c], q[c])).fold(0.0, f64::max))
        .collect();
    let top = errs.iter().copied().fold(0.0, f64::max);
    let data = errs
        .iter()
        .map(|&e| {
            let v = if top == 0.0 {
                0.0
            } else if top.is_infinite() {
                if e.is_infinite() {
                    1.0
                } else {
                    0.0
                }
            } else {
                (e / top) as f32
            };
            [v, v, v, 1.0]
        })
        .collect();
    Image::from_pixels(a.width, a.height, data)
}

#[cfg(test)]
mod tests;
