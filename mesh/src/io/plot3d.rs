//! PLOT3D whole single-grid 3D files: a grid file (`…xyz.bin`, `.x`) and its Q (solution)
//! file (`…q.bin`, `.q`).
//!
//! # Layout
//! A grid file is a header of three int32 `(ni, nj, nk)`, then `x[]`, `y[]`, `z[]` with i
//! fastest, and optionally an int32 `IBLANK[]`. A Q file has the same header, four reals
//! (free-stream Mach number, angle of attack, Reynolds number, time) and then `5 × N` reals:
//! density, the three momentum components and the stagnation energy, each as a whole block.
//!
//! The classic files (NASA's Blunt Fin, LOx Post, combustor) are big-endian float32 without
//! Fortran record markers. The reader also takes:
//! - little-endian files: the header is read both ways and the byte order whose dimensions
//!   explain the file's size wins (big-endian on a tie);
//! - Fortran unformatted files, with a 4-byte record length before and after each record;
//! - float64 coordinates and Q values, told apart by the file size;
//! - a leading grid count of 1 (the multi-grid layout with a single grid).
//!
//! Multi-grid files with more than one grid, 2D files and ASCII ("formatted") files are not
//! read. Bytes after the expected layout are tolerated with a `log::warn` (bluntfinq.bin has
//! 484 trailing zero bytes).
//!
//! # IBLANK
//! As in VTK's `vtkMultiBlockPLOT3DReader`, only IBLANK = 0 blanks a point; negative values
//! (interface / overlap points of overset meshes) and positive values are visible. When the
//! file has IBLANK, [`Grid::visible`] is set from it and the raw values are also kept as the
//! point field `iblank`.
//!
//! # Q fields
//! `density` (scalar), `momentum` (vector), `energy` (scalar) and `velocity` =
//! momentum / density (vector). Where the density is 0 or not finite the velocity is NaN.
//! The free-stream values have no place in a [`Grid`]; [`read_q`] returns them as a
//! [`Freestream`], and [`read_files`] logs them.
use std::path::{Path, PathBuf};

use crate::error::{ImportError, Location};
use crate::field::Field;
use crate::grid::{Grid, GridGeometry};
use crate::io::Dataset;

/// The four free-stream values at the start of a Q file.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Freestream {
    /// Free-stream Mach number.
    pub mach: f64,
    /// Angle of attack (degrees).
    pub alpha: f64,
    /// Reynolds number.
    pub reynolds: f64,
    /// Time.
    pub time: f64,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum Endian {
    Big,
    Little,
}

impl Endian {
    const fn name(self) -> &'static str {
        match self {
            Self::Big => "big-endian",
            Self::Little => "little-endian",
        }
    }
}

/// How one file is laid out, found by [`probe`].
#[derive(Copy, Clone, Debug)]
struct Layout {
    endian: Endian,
    fortran: bool,
    dims: [usize; 3],
    /// Bytes per real: 4 or 8.
    real: usize,
    /// Grid files: whether an IBLANK block follows the coordinates.
    iblank: bool,
    /// Q files: where the four free-stream reals start.
    freestream_at: usize,
    /// Where the main data block (coordinates, or Q values) starts.
    data_at: usize,
    /// Where the expected layout ends.
    end: usize,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum Kind {
    Grid,
    Q,
}

fn u32_at(bytes: &[u8], at: usize, e: Endian) -> Option<u32> {
    let b: [u8; 4] = bytes.get(at..at.checked_add(4)?)?.try_into().ok()?;
    Some(match e {
        Endian::Big => u32::from_be_bytes(b),
        Endian::Little => u32::from_le_bytes(b),
    })
}

fn i32_at(bytes: &[u8], at: usize, e: Endian) -> Option<i32> {
    u32_at(bytes, at, e).map(|v| v as i32)
}

fn real_at(bytes: &[u8], at: usize, size: usize, e: Endian) -> Option<f64> {
    if size == 4 {
        return u32_at(bytes, at, e).map(|v| f64::from(f32::from_bits(v)));
    }
    let b: [u8; 8] = bytes.get(at..at.checked_add(8)?)?.try_into().ok()?;
    Some(match e {
        Endian::Big => f64::from_be_bytes(b),
        Endian::Little => f64::from_le_bytes(b),
    })
}

/// The dimensions at `at` if all three are positive and their product fits in u32.
fn dims_at(bytes: &[u8], at: usize, e: Endian) -> Option<([usize; 3], usize)> {
    let mut d = [0usize; 3];
    for (k, v) in d.iter_mut().enumerate() {
        let x = i32_at(bytes, at + 4 * k, e)?;
        *v = usize::try_from(x).ok().filter(|&v| v > 0)?;
    }
    let n = d[0].checked_mul(d[1])?.checked_mul(d[2])?;
    (n <= u32::MAX as usize).then_some((d, n))
}

/// Every reading of `bytes` as a `kind` file that fits, best first: the one that explains the
/// most bytes, then big-endian, then without record markers.
fn candidates(bytes: &[u8], kind: Kind) -> Vec<Layout> {
    let mut out = Vec::new();
    for endian in [Endian::Big, Endian::Little] {
        for fortran in [false, true] {
            for multigrid in [false, true] {
                probe_one(bytes, kind, endian, fortran, multigrid, &mut out);
            }
        }
    }
    out.sort_by_key(|l| (bytes.len() - l.end, l.endian != Endian::Big, l.fortran));
    out
}

fn probe_one(
    bytes: &[u8],
    kind: Kind,
    endian: Endian,
    fortran: bool,
    multigrid: bool,
    out: &mut Vec<Layout>,
) {
    let size = bytes.len();
    let rd = |at: usize| u32_at(bytes, at, endian);
    // The header: [ngrid] ni nj nk, each record framed by markers when `fortran`.
    let mut at = 0usize;
    if multigrid {
        if fortran {
            if rd(0) != Some(4) || rd(8) != Some(4) {
                return;
            }
            if rd(4) != Some(1) {
                return;
            }
            at = 12;
        } else {
            if rd(0) != Some(1) {
                return;
            }
            at = 4;
        }
    }
    if fortran {
        if rd(at) != Some(12) || rd(at + 16) != Some(12) {
            return;
        }
        at += 4;
    }
    let Some((dims, n)) = dims_at(bytes, at, endian) else {
        return;
    };
    at += 12;
    if fortran {
        at += 4;
    }
    let n = n as u64;
    let mut push = |real: usize, iblank: bool, freestream_at: usize, data_at: usize, end: usize| {
        if end <= size {
            out.push(Layout {
                endian,
                fortran,
                dims,
                real,
                iblank,
                freestream_at,
                data_at,
                end,
            });
        }
    };
    match kind {
        Kind::Grid => {
            for (real, iblank) in [(4usize, false), (4, true), (8, false), (8, true)] {
                let body = n * (3 * real as u64 + if iblank { 4 } else { 0 });
                let Ok(body) = usize::try_from(body) else {
                    continue;
                };
                if fortran {
                    // The record length says which of the four it is.
                    if rd(at).map(|m| m as usize) != Some(body) {
                        continue;
                    }
                    let Some(close) = at.checked_add(4).and_then(|a| a.checked_add(body)) else {
                        continue;
                    };
                    if rd(close).map(|m| m as usize) != Some(body) {
                        continue;
                    }
                    push(real, iblank, 0, at + 4, close + 4);
                } else if let Some(end) = at.checked_add(body) {
                    push(real, iblank, 0, at, end);
                }
            }
        }
        Kind::Q => {
            for real in [4usize, 8] {
                let fs = 4 * real;
                let Ok(body) = usize::try_from(n * 5 * real as u64) else {
                    continue;
                };
                if fortran {
                    if rd(at).map(|m| m as usize) != Some(fs)
                        || rd(at + 4 + fs).map(|m| m as usize) != Some(fs)
                    {
                        continue;
                    }
                    let data = at + fs + 8;
                    if rd(data).map(|m| m as usize) != Some(body) {
                        continue;
                    }
                    let Some(close) = data.checked_add(4).and_then(|a| a.checked_add(body)) else {
                        continue;
                    };
                    if rd(close).map(|m| m as usize) != Some(body) {
                        continue;
                    }
                    push(real, false, at + 4, data + 4, close + 4);
                } else if let Some(end) = (at + fs).checked_add(body) {
                    push(real, false, at, at + fs, end);
                }
            }
        }
    }
}

/// Whether the IBLANK block of a candidate holds small integers, not all zero (it does in real
/// files; read from coordinates or trailing padding it would not).
fn iblank_plausible(bytes: &[u8], l: &Layout, n: usize) -> bool {
    let start = l.data_at + 3 * n * l.real;
    let mut any_nonzero = false;
    let small = (0..n).all(|i| {
        i32_at(bytes, start + 4 * i, l.endian).is_some_and(|v| {
            any_nonzero |= v != 0;
            (-1_000_000..=1_000_000).contains(&v)
        })
    });
    small && any_nonzero
}

/// The grid count and byte order if `bytes` is exactly a multi-grid file (more than one grid,
/// no record markers) with float32 or float64 coordinates, with or without IBLANK.
fn multigrid_fit(bytes: &[u8]) -> Option<(usize, Endian)> {
    for e in [Endian::Big, Endian::Little] {
        let Some(g) = i32_at(bytes, 0, e).and_then(|g| usize::try_from(g).ok()) else {
            continue;
        };
        if !(2..=100_000).contains(&g) || 4 + 12 * g > bytes.len() {
            continue;
        }
        let mut total = 0u64;
        let mut ok = true;
        for k in 0..g {
            match dims_at(bytes, 4 + 12 * k, e) {
                Some((_, n)) => total += n as u64,
                None => {
                    ok = false;
                    break;
                }
            }
        }
        let head = 4 + 12 * g as u64;
        if ok
            && [12u64, 16, 24, 28]
                .iter()
                .any(|&b| head + total * b == bytes.len() as u64)
        {
            return Some((g, e));
        }
    }
    None
}

fn no_layout(path: &Path, bytes: &[u8], kind: Kind) -> ImportError {
    let what = match kind {
        Kind::Grid => "grid (xyz)",
        Kind::Q => "Q (solution)",
    };
    if bytes.len() < 12 {
        return ImportError::malformed(
            path,
            Location::Byte(bytes.len() as u64),
            format!(
                "truncated: a PLOT3D {what} file starts with a 12-byte header, the file has {} bytes",
                bytes.len()
            ),
        );
    }
    let describe = |e: Endian| {
        let d: Vec<String> = (0..3)
            .map(|k| i32_at(bytes, 4 * k, e).map_or_else(String::new, |v| v.to_string()))
            .collect();
        let need = dims_at(bytes, 0, e).map_or_else(String::new, |(_, n)| {
            let n = n as u64;
            match kind {
                Kind::Grid => format!(
                    ", which needs {} bytes with float32 coordinates",
                    12 + 12 * n
                ),
                Kind::Q => format!(", which needs {} bytes with float32 values", 28 + 20 * n),
            }
        });
        format!("{} header ({}, {}, {}){need}", e.name(), d[0], d[1], d[2])
    };
    ImportError::malformed(
        path,
        Location::Byte(0),
        format!(
            "not a whole single-grid 3D PLOT3D {what} file: the {} and the {} do not explain \
             its {} bytes (truncated, or another layout)",
            describe(Endian::Big),
            describe(Endian::Little),
            bytes.len()
        ),
    )
}

fn warn_trailing(path: &Path, bytes: &[u8], l: &Layout) {
    if l.end < bytes.len() {
        let extra = &bytes[l.end..];
        let zeros = extra.iter().all(|&b| b == 0);
        log::warn!(
            "{}: {} bytes after the PLOT3D data (from byte {}){} ignored",
            path.display(),
            extra.len(),
            l.end,
            if zeros { ", all zero," } else { "" }
        );
    }
}

fn read_block(bytes: &[u8], at: usize, n: usize, l: &Layout) -> Option<Vec<f64>> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        out.push(real_at(bytes, at + i * l.real, l.real, l.endian)?);
    }
    Some(out)
}

fn truncated(path: &Path, at: usize) -> ImportError {
    ImportError::malformed(path, Location::Byte(at as u64), "truncated PLOT3D data")
}

/// Reads a grid file's bytes into a [`Grid`] (see the module docs for the layouts).
///
/// # Errors
/// [`ImportError::Malformed`] when no layout explains the file's size,
/// [`ImportError::Unsupported`] for multi-grid files.
pub fn read_grid_struct(path: &Path, bytes: &[u8]) -> Result<Grid, ImportError> {
    let cands = candidates(bytes, Kind::Grid);
    let chosen = cands.iter().find(|l| {
        let n = l.dims.iter().product();
        !l.iblank || iblank_plausible(bytes, l, n)
    });
    // A layout that explains every byte is taken at once; one that leaves bytes over only when
    // the file is not exactly a Q file or a multi-grid file.
    if chosen.is_none_or(|l| l.end != bytes.len()) {
        // A Q file that explains more of the bytes than any grid layout (bluntfinq.bin has
        // 484 trailing zero bytes, and read as a grid it would leave 164 340) is a Q file.
        let left = |end: usize| bytes.len().saturating_sub(end);
        let grid_left = chosen.map_or(usize::MAX, |l| left(l.end));
        if candidates(bytes, Kind::Q)
            .iter()
            .any(|q| q.end == bytes.len() || left(q.end) < grid_left)
        {
            return Err(ImportError::malformed(
                path,
                Location::File,
                "this is a PLOT3D Q (solution) file, not a grid file: open the grid (…xyz…) \
                 file, which finds its Q file by name",
            ));
        }
        if let Some((g, e)) = multigrid_fit(bytes) {
            return Err(ImportError::unsupported(
                path,
                Location::Byte(0),
                format!(
                    "multi-grid PLOT3D file ({g} grids, {}); only single-grid files are read",
                    e.name()
                ),
            ));
        }
    }
    let Some(l) = chosen.copied() else {
        return Err(no_layout(path, bytes, Kind::Grid));
    };
    warn_trailing(path, bytes, &l);
    let n: usize = l.dims.iter().product();
    // The layout fits the file, so these reads are in bounds; `?` only as a guard.
    let block = n * l.real;
    let x = read_block(bytes, l.data_at, n, &l).ok_or_else(|| truncated(path, l.data_at))?;
    let y = read_block(bytes, l.data_at + block, n, &l)
        .ok_or_else(|| truncated(path, l.data_at + block))?;
    let z = read_block(bytes, l.data_at + 2 * block, n, &l)
        .ok_or_else(|| truncated(path, l.data_at + 2 * block))?;
    let points: Vec<[f64; 3]> = (0..n).map(|i| [x[i], y[i], z[i]]).collect();
    drop((x, y, z));
    let mut grid = Grid::new(l.dims, GridGeometry::Curvilinear { points }).map_err(|source| {
        ImportError::Mesh {
            path: path.to_path_buf(),
            source,
        }
    })?;
    if l.iblank {
        let at = l.data_at + 3 * block;
        let mut raw = Vec::with_capacity(n);
        for i in 0..n {
            raw.push(
                i32_at(bytes, at + 4 * i, l.endian).ok_or_else(|| truncated(path, at + 4 * i))?,
            );
        }
        grid.visible = Some(raw.iter().map(|&v| v != 0).collect());
        let field =
            Field::scalar("iblank", raw.iter().map(|&v| v as f32).collect()).map_err(|source| {
                ImportError::Mesh {
                    path: path.to_path_buf(),
                    source,
                }
            })?;
        grid.point_data.insert(field);
    }
    log::debug!(
        "{}: PLOT3D grid {:?}, {}, {}-byte reals{}{}",
        path.display(),
        l.dims,
        l.endian.name(),
        l.real,
        if l.iblank { ", IBLANK" } else { "" },
        if l.fortran { ", Fortran records" } else { "" }
    );
    Ok(grid)
}

/// Reads a grid file's bytes alone, as a [`Dataset::Grid`] with curvilinear geometry.
///
/// # Errors
/// As [`read_grid_struct`].
pub fn read_grid(path: &Path, bytes: &[u8]) -> Result<Dataset, ImportError> {
    read_grid_struct(path, bytes).map(Dataset::Grid)
}

/// Reads a Q file's bytes and adds its fields (`density`, `momentum`, `energy`, `velocity`)
/// to `grid`, whose dimensions it must match. Returns the free-stream values.
///
/// # Errors
/// [`ImportError::Malformed`] when no layout explains the file's size or the dimensions
/// differ from the grid's.
pub fn read_q(path: &Path, bytes: &[u8], grid: &mut Grid) -> Result<Freestream, ImportError> {
    let cands = candidates(bytes, Kind::Q);
    let Some(l) = cands.first().copied() else {
        return Err(no_layout(path, bytes, Kind::Q));
    };
    if l.dims != grid.dims() {
        return Err(ImportError::malformed(
            path,
            Location::Byte(0),
            format!(
                "Q file dimensions {:?} differ from the grid's {:?}",
                l.dims,
                grid.dims()
            ),
        ));
    }
    warn_trailing(path, bytes, &l);
    let n: usize = l.dims.iter().product();
    let fs = read_block(bytes, l.freestream_at, 4, &l)
        .ok_or_else(|| truncated(path, l.freestream_at))?;
    let freestream = Freestream {
        mach: fs[0],
        alpha: fs[1],
        reynolds: fs[2],
        time: fs[3],
    };
    let block = n * l.real;
    let mut q = Vec::with_capacity(5);
    for c in 0..5 {
        let at = l.data_at + c * block;
        q.push(read_block(bytes, at, n, &l).ok_or_else(|| truncated(path, at))?);
    }
    let mesh = |source| ImportError::Mesh {
        path: path.to_path_buf(),
        source,
    };
    let (rho, mx, my, mz, e) = (&q[0], &q[1], &q[2], &q[3], &q[4]);
    let mut momentum = Vec::with_capacity(3 * n);
    let mut velocity = Vec::with_capacity(3 * n);
    for i in 0..n {
        let m = [mx[i], my[i], mz[i]];
        momentum.extend(m.map(|v| v as f32));
        let r = rho[i];
        if r != 0.0 && r.is_finite() {
            velocity.extend(m.map(|v| (v / r) as f32));
        } else {
            velocity.extend([f32::NAN; 3]);
        }
    }
    grid.point_data
        .insert(Field::scalar("density", rho.iter().map(|&v| v as f32).collect()).map_err(mesh)?);
    grid.point_data
        .insert(Field::new("momentum", 3, momentum).map_err(mesh)?);
    grid.point_data
        .insert(Field::scalar("energy", e.iter().map(|&v| v as f32).collect()).map_err(mesh)?);
    grid.point_data
        .insert(Field::new("velocity", 3, velocity).map_err(mesh)?);
    Ok(freestream)
}

/// The Q file that goes with a grid file by name: `xyz` replaced by `q` (`bluntfinxyz.bin`
/// → `bluntfinq.bin`), or the extension `.x` / `.xyz` / `.g` replaced by `.q`.
#[must_use]
pub fn q_sibling(path: &Path) -> Option<PathBuf> {
    let name = path.file_name()?.to_str()?;
    let mut tries = Vec::new();
    for (pat, rep) in [("xyz", "q"), ("XYZ", "Q")] {
        if let Some(i) = name.rfind(pat) {
            tries.push(format!("{}{rep}{}", &name[..i], &name[i + pat.len()..]));
        }
    }
    if let Some((stem, ext)) = name.rsplit_once('.') {
        if matches!(ext.to_ascii_lowercase().as_str(), "x" | "xyz" | "g" | "grd") {
            tries.push(format!("{stem}.q"));
        }
    }
    tries
        .into_iter()
        .filter(|t| t != name)
        .map(|t| path.with_file_name(t))
        .find(|p| p.is_file())
}

/// Reads a grid file and its Q file: `q` if given, else the sibling [`q_sibling`] finds (if
/// any). The Q fields become point fields of the grid.
///
/// # Errors
/// [`ImportError::Io`] when a file cannot be read, or what [`read_grid_struct`] and
/// [`read_q`] report.
pub fn read_files(path: &Path, q: Option<&Path>) -> Result<Dataset, ImportError> {
    let bytes = crate::io::read_file_bytes(path)?;
    let mut grid = read_grid_struct(path, &bytes)?;
    drop(bytes);
    let q = q.map(Path::to_path_buf).or_else(|| q_sibling(path));
    if let Some(q) = q {
        let qb = crate::io::read_file_bytes(&q)?;
        let fs = read_q(&q, &qb, &mut grid)?;
        log::info!(
            "{}: Q file {}: Mach {}, alpha {}, Re {}, time {}",
            path.display(),
            q.display(),
            fs.mach,
            fs.alpha,
            fs.reynolds,
            fs.time
        );
    }
    Ok(Dataset::Grid(grid))
}

/// Writes a single-grid file and a Q file in a chosen byte order, for tests and fuzzing.
#[cfg(test)]
pub(crate) mod testdata {
    /// Encodes ints and f32s in one byte order.
    pub fn encode(be: bool, ints: &[i32], reals: &[f32]) -> Vec<u8> {
        let mut v = Vec::new();
        for &i in ints {
            v.extend(if be { i.to_be_bytes() } else { i.to_le_bytes() });
        }
        for &r in reals {
            v.extend(if be { r.to_be_bytes() } else { r.to_le_bytes() });
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::testdata::encode;
    use super::*;

    fn grid_2x2x2(be: bool) -> Vec<u8> {
        let mut reals = Vec::new();
        for axis in 0..3 {
            for p in 0..8u32 {
                reals.push(((p >> axis) & 1) as f32 + 10.0 * axis as f32);
            }
        }
        encode(be, &[2, 2, 2], &reals)
    }

    #[test]
    fn both_byte_orders() -> Result<(), ImportError> {
        for be in [true, false] {
            let g = read_grid_struct(Path::new("g.bin"), &grid_2x2x2(be))?;
            assert_eq!(g.dims(), [2, 2, 2]);
            assert_eq!(g.point(1, 1, 0), [1.0, 11.0, 20.0]);
            assert_eq!(g.point(0, 1, 1), [0.0, 11.0, 21.0]);
            assert!(g.visible.is_none());
        }
        Ok(())
    }

    #[test]
    fn fortran_records_and_f64() -> Result<(), ImportError> {
        // Little-endian, Fortran records, float64, IBLANK.
        let n = 8usize;
        let mut v = Vec::new();
        let put = |v: &mut Vec<u8>, x: u32| v.extend(x.to_le_bytes());
        put(&mut v, 12);
        for d in [2u32, 2, 2] {
            put(&mut v, d);
        }
        put(&mut v, 12);
        let body = (n * 28) as u32;
        put(&mut v, body);
        for axis in 0..3 {
            for p in 0..n {
                v.extend((p as f64 + 0.5 + axis as f64 * 100.0).to_le_bytes());
            }
        }
        for p in 0..n {
            put(&mut v, u32::from(p != 3));
        }
        put(&mut v, body);
        let g = read_grid_struct(Path::new("g.x"), &v)?;
        assert_eq!(g.point(1, 0, 0), [1.5, 101.5, 201.5]);
        let vis = g.visible.clone().unwrap_or_default();
        assert_eq!(vis.iter().filter(|&&b| !b).count(), 1);
        assert!(!vis[3]);
        assert_eq!(g.point_data.get("iblank").map(|f| f.values()[3]), Some(0.0));
        Ok(())
    }

    #[test]
    fn q_fields_and_zero_density() -> Result<(), ImportError> {
        let mut g = read_grid_struct(Path::new("g.bin"), &grid_2x2x2(true))?;
        let mut reals = vec![0.5, 1.0, 1e6, 2.0];
        let rho = [2.0f32, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 4.0];
        reals.extend(rho);
        for c in 0..3 {
            reals.extend((0..8).map(|i| (i + 10 * c) as f32));
        }
        reals.extend([7.0f32; 8]);
        let q = encode(true, &[2, 2, 2], &reals);
        let fs = read_q(Path::new("q.bin"), &q, &mut g)?;
        assert_eq!(fs.mach, 0.5);
        assert_eq!(fs.reynolds, 1e6);
        let vel = g.point_data.get("velocity").map(|f| f.tuple(0).to_vec());
        assert_eq!(vel, Some(vec![0.0, 5.0, 10.0]));
        let v1 = g.point_data.get("velocity").map(|f| f.tuple(1)[0]);
        assert!(v1.is_some_and(f32::is_nan));
        let m7 = g.point_data.get("momentum").map(|f| f.tuple(7).to_vec());
        assert_eq!(m7, Some(vec![7.0, 17.0, 27.0]));
        // Wrong dimensions.
        let q2 = encode(true, &[2, 2, 1], &reals[..4 + 20]);
        assert!(read_q(Path::new("q.bin"), &q2, &mut g).is_err());
        Ok(())
    }

    #[test]
    fn malformed_headers() {
        let p = Path::new("bad.bin");
        for bytes in [
            Vec::new(),
            vec![0u8; 5],
            encode(true, &[1_000_000, 1_000_000, 1_000_000], &[]),
            encode(true, &[-2, 2, 2], &[0.0; 24]),
            encode(true, &[0, 2, 2], &[]),
            grid_2x2x2(true)[..50].to_vec(),
        ] {
            let e = read_grid(p, &bytes);
            let msg = e
                .err()
                .map(|e| e.to_string())
                .unwrap_or_else(|| format!("{bytes:?}"));
            assert!(msg.contains("bad.bin"), "{msg}");
        }
        let multi = encode(true, &[3, 2, 2, 2, 2, 2, 2, 2, 2, 2], &[0.0; 72]);
        let msg = read_grid(p, &multi)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(msg.contains("multi-grid"), "{msg}");
    }

    #[test]
    fn q_file_opened_as_grid_says_so() {
        let q = encode(true, &[2, 2, 2], &[0.0; 4 + 40]);
        let msg = read_grid(Path::new("q.bin"), &q)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(msg.contains("Q (solution)"), "{msg}");
    }

    #[test]
    fn trailing_bytes_are_tolerated() -> Result<(), ImportError> {
        let mut b = grid_2x2x2(false);
        b.extend([0u8; 7]);
        let g = read_grid_struct(Path::new("g.bin"), &b)?;
        assert_eq!(g.point(1, 1, 1), [1.0, 11.0, 21.0]);
        Ok(())
    }
}
