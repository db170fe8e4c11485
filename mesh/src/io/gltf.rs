//! glTF 2.0 (`.gltf` JSON and `.glb` binary): triangle surfaces, lines and points.
//!
//! The `gltf` crate parses and validates the JSON; buffers, accessors and the GLB container
//! are read here, with every offset, stride and count checked against the data, so that no
//! input can make the reader panic or allocate without bound.
//!
//! - Buffers: the GLB binary chunk, embedded base64 `data:` URIs, or (through [`read_file`]
//!   only) files next to the `.gltf`. [`read`] has bytes only, so an external buffer there is
//!   an [`ImportError::Unsupported`] error that says to read the file instead.
//! - The scene: the default scene (else the first; else every root node; else every mesh
//!   untransformed). Each node's world matrix (its parents' transforms times its own) is
//!   applied to the positions; normals go through the inverse transpose and are normalised,
//!   tangents through the matrix. A mesh used by several nodes appears once per node.
//! - Primitives: `TRIANGLES`, `TRIANGLE_STRIP` and `TRIANGLE_FAN` become triangles, `LINES`
//!   lines, `LINE_STRIP` and `LINE_LOOP` one poly-line each, `POINTS` points without cells.
//!   All primitives of all nodes are merged into one mesh; their points are not merged.
//! - Attributes become point fields: `NORMAL` → `normals`, `TANGENT` → `tangents`,
//!   `COLOR_0` → `colors`, `TEXCOORD_0` → `texcoords`, `COLOR_n` / `TEXCOORD_n` → `color_n` /
//!   `texcoord_n`, `JOINTS_n` / `WEIGHTS_n` → `joints_n` / `weights_n`. Normalised integers are
//!   scaled as the specification says. Where a primitive lacks an attribute another has, its
//!   points get NaN. Application-specific attributes (`_NAME`) are dropped.
//! - Not applied: skins and morph targets (the stored bind pose is read). Files that require
//!   Draco or meshopt compression or GPU instancing are refused; other required extensions
//!   (materials, textures, `KHR_mesh_quantization`, …) do not change what is read.
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::path::Path;

use base64::Engine as _;
use gltf::json;
use gltf::json::accessor::{ComponentType, Type};
use gltf::json::validation::Checked;
use gltf::mesh::Mode;
use gltf::{Document, Semantic};

use crate::cells::{CellType, MixedMesh};
use crate::error::{ImportError, Location};
use crate::field::Field;
use crate::io::Dataset;

type Mat4 = [[f64; 4]; 4];

const IDENTITY: Mat4 = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
];

fn bad(path: &Path, at: Location, reason: impl Into<String>) -> ImportError {
    ImportError::malformed(path, at, reason)
}

/// Reads a `.gltf` / `.glb` file's bytes. Buffers must be in the GLB binary chunk or
/// embedded as `data:` URIs.
///
/// # Errors
/// [`ImportError::Malformed`] for a broken container, invalid JSON or a glTF document that
/// does not validate, and accessors that do not fit their buffers; [`ImportError::Unsupported`]
/// for external buffers (use [`read_file`]), glTF 1.0 and required compression extensions.
pub fn read(path: &Path, bytes: &[u8]) -> Result<Dataset, ImportError> {
    read_with(path, bytes, None)
}

/// Reads a `.gltf`/`.glb` file and the buffers it refers to (files are looked up next to
/// it).
///
/// # Errors
/// As [`read`], and [`ImportError::Io`] for a file that cannot be read.
pub fn read_file(path: &Path) -> Result<Dataset, ImportError> {
    let bytes = crate::io::read_file_bytes(path)?;
    let dir = path
        .parent()
        .map_or_else(|| Path::new(".").to_path_buf(), Path::to_path_buf);
    read_with(path, &bytes, Some(&dir))
}

/// Splits a GLB container into its JSON and binary chunks.
fn split_glb<'a>(
    path: &Path,
    bytes: &'a [u8],
) -> Result<(&'a [u8], Option<&'a [u8]>), ImportError> {
    let u32_at = |at: usize| {
        bytes
            .get(at..at + 4)
            .and_then(|b| b.try_into().ok())
            .map(u32::from_le_bytes)
    };
    let version = u32_at(4).ok_or_else(|| bad(path, Location::Byte(4), "truncated GLB header"))?;
    if version != 2 {
        return Err(ImportError::unsupported(
            path,
            Location::Byte(4),
            format!("GLB version {version} (only glTF 2.0 is read)"),
        ));
    }
    let length =
        u32_at(8).ok_or_else(|| bad(path, Location::Byte(8), "truncated GLB header"))? as usize;
    if length < 12 || length > bytes.len() {
        return Err(bad(
            path,
            Location::Byte(8),
            format!(
                "the GLB header says {length} bytes, the file has {}",
                bytes.len()
            ),
        ));
    }
    if length < bytes.len() {
        log::warn!(
            "{}: {} bytes after the GLB container ignored",
            path.display(),
            bytes.len() - length
        );
    }
    let mut at = 12usize;
    let mut json_chunk = None;
    let mut bin_chunk = None;
    while at < length {
        let (Some(len), Some(kind)) = (u32_at(at), u32_at(at + 4)) else {
            return Err(bad(
                path,
                Location::Byte(at as u64),
                "truncated GLB chunk header",
            ));
        };
        let start = at + 8;
        let end = start
            .checked_add(len as usize)
            .filter(|&e| e <= length)
            .ok_or_else(|| {
                bad(
                    path,
                    Location::Byte(at as u64),
                    format!("GLB chunk of {len} bytes runs past the end of the container"),
                )
            })?;
        let data = &bytes[start..end];
        match &kind.to_le_bytes() {
            b"JSON" if json_chunk.is_none() => {
                if at != 12 {
                    return Err(bad(
                        path,
                        Location::Byte(at as u64),
                        "the JSON chunk must come first",
                    ));
                }
                json_chunk = Some(data);
            }
            b"BIN\0" if bin_chunk.is_none() && json_chunk.is_some() => bin_chunk = Some(data),
            _ => log::debug!("{}: GLB chunk at byte {at} skipped", path.display()),
        }
        // Chunks are padded to 4 bytes.
        at = end.next_multiple_of(4).min(length);
    }
    let json_chunk =
        json_chunk.ok_or_else(|| bad(path, Location::Byte(12), "GLB without a JSON chunk"))?;
    Ok((json_chunk, bin_chunk))
}

/// Application-specific attributes (`_NAME`) would fail validation without the crate's
/// `extras` feature; they are dropped here. A POSITION accessor without `min`/`max` (which
/// the specification requires but some writers omit) gets placeholders: tetvis does not use
/// them.
///
/// It also checks that every POSITION attribute names an existing accessor: the `gltf-json`
/// validation indexes the accessor list with it unchecked.
fn patch_json(v: &mut json::Value) -> Result<(), String> {
    let mut positions = Vec::new();
    if let Some(meshes) = v.get_mut("meshes").and_then(json::Value::as_array_mut) {
        for m in meshes {
            let Some(prims) = m.get_mut("primitives").and_then(json::Value::as_array_mut) else {
                continue;
            };
            for p in prims {
                if let Some(attrs) = p.get_mut("attributes").and_then(json::Value::as_object_mut) {
                    let custom: Vec<String> = attrs
                        .keys()
                        .filter(|k| k.starts_with('_'))
                        .cloned()
                        .collect();
                    for k in custom {
                        attrs.remove(&k);
                    }
                    if let Some(i) = attrs.get("POSITION") {
                        positions.push(
                            i.as_u64()
                                .ok_or("a POSITION attribute is not an accessor index")?,
                        );
                    }
                }
            }
        }
    }
    let mut no_accessors = Vec::new();
    let accessors = v
        .get_mut("accessors")
        .and_then(json::Value::as_array_mut)
        .unwrap_or(&mut no_accessors);
    for i in positions {
        let Some(a) = usize::try_from(i).ok().and_then(|i| accessors.get_mut(i)) else {
            return Err(format!("POSITION names accessor {i}, which does not exist"));
        };
        if let Some(a) = a.as_object_mut() {
            for key in ["min", "max"] {
                let ok = a
                    .get(key)
                    .and_then(json::Value::as_array)
                    .is_some_and(|x| x.len() == 3);
                if !ok {
                    a.insert(key.to_string(), json::Value::from(vec![0.0; 3]));
                }
            }
        }
    }
    Ok(())
}

fn parse_document(path: &Path, json_bytes: &[u8], base: u64) -> Result<Document, ImportError> {
    let mut value: json::Value = json::deserialize::from_slice(json_bytes).map_err(|e| {
        let at = if base == 0 {
            Location::Line(e.line() as u64)
        } else {
            Location::Byte(base)
        };
        bad(path, at, format!("invalid glTF JSON: {e}"))
    })?;
    if let Some(v) = value
        .pointer("/asset/version")
        .and_then(json::Value::as_str)
    {
        if !v.starts_with("2.") {
            return Err(ImportError::unsupported(
                path,
                Location::File,
                format!("glTF version {v} (only 2.x is read)"),
            ));
        }
    }
    // Required extensions: those that change the geometry are refused; the others (materials,
    // textures, lights, quantised attributes, which the accessor reader decodes anyway) do not
    // matter for geometry and are removed, since the validator refuses every extension it was
    // not built with.
    if let Some(req) = value
        .get("extensionsRequired")
        .and_then(json::Value::as_array)
    {
        for ext in req.iter().filter_map(json::Value::as_str) {
            let what = match ext {
                "KHR_draco_mesh_compression"
                | "EXT_meshopt_compression"
                | "KHR_meshopt_compression" => "compressed geometry",
                "EXT_mesh_gpu_instancing" => "GPU instancing",
                _ => continue,
            };
            return Err(ImportError::unsupported(
                path,
                Location::File,
                format!("required extension {ext} ({what})"),
            ));
        }
    }
    if let Some(obj) = value.as_object_mut() {
        obj.remove("extensionsRequired");
    }
    patch_json(&mut value)
        .map_err(|e| bad(path, Location::File, format!("invalid glTF document: {e}")))?;
    let root: json::Root = json::deserialize::from_value(value)
        .map_err(|e| bad(path, Location::File, format!("invalid glTF document: {e}")))?;
    // The validation of `gltf-json` 1.4 indexes one list unchecked (see `patch_json`); in
    // case another such spot exists, a panic in it is turned into an error too.
    let validated =
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| Document::from_json(root)))
            .map_err(|_| {
                bad(
                    path,
                    Location::File,
                    "invalid glTF document (the validator failed on it)",
                )
            })?;
    validated.map_err(|e| {
        let detail = match &e {
            gltf::Error::Validation(list) => list
                .iter()
                .take(5)
                .map(|(p, err)| format!("{p}: {err}"))
                .collect::<Vec<_>>()
                .join("; "),
            other => other.to_string(),
        };
        bad(
            path,
            Location::File,
            format!("invalid glTF document: {detail}"),
        )
    })
}

fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let h = std::str::from_utf8(b.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(h, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

fn load_buffers<'a>(
    path: &Path,
    doc: &Document,
    bin: Option<&'a [u8]>,
    dir: Option<&Path>,
) -> Result<Vec<Cow<'a, [u8]>>, ImportError> {
    let mut out = Vec::new();
    for (i, b) in doc.as_json().buffers.iter().enumerate() {
        let data: Cow<'a, [u8]> = match b.uri.as_deref() {
            None => Cow::Borrowed(bin.ok_or_else(|| {
                bad(
                    path,
                    Location::File,
                    format!("buffer {i} refers to the GLB binary chunk, which is missing"),
                )
            })?),
            Some(uri) if uri.starts_with("data:") => {
                let (head, payload) = uri.split_once(',').ok_or_else(|| {
                    bad(
                        path,
                        Location::File,
                        format!("buffer {i}: malformed data URI"),
                    )
                })?;
                if !head.ends_with(";base64") {
                    return Err(ImportError::unsupported(
                        path,
                        Location::File,
                        format!("buffer {i}: data URI that is not base64"),
                    ));
                }
                Cow::Owned(
                    base64::engine::general_purpose::STANDARD
                        .decode(payload.trim())
                        .map_err(|e| {
                            bad(path, Location::File, format!("buffer {i}: bad base64: {e}"))
                        })?,
                )
            }
            Some(uri) => {
                let Some(dir) = dir else {
                    return Err(ImportError::unsupported(
                        path,
                        Location::File,
                        format!(
                            "buffer {i} is the external file `{uri}`; read the .gltf from disk \
                             (gltf::read_file) so that it can be found"
                        ),
                    ));
                };
                if uri.contains("://") || uri.starts_with('/') || uri.starts_with('\\') {
                    return Err(ImportError::unsupported(
                        path,
                        Location::File,
                        format!("buffer {i}: URI `{uri}` is not a relative file name"),
                    ));
                }
                let name = percent_decode(uri).ok_or_else(|| {
                    bad(path, Location::File, format!("buffer {i}: bad URI `{uri}`"))
                })?;
                Cow::Owned(crate::io::read_file_bytes(&dir.join(name))?)
            }
        };
        let want = b.byte_length.0;
        if (data.len() as u64) < want {
            return Err(bad(
                path,
                Location::File,
                format!(
                    "buffer {i} has {} bytes, the document says {want}",
                    data.len()
                ),
            ));
        }
        out.push(data);
    }
    Ok(out)
}

/// Reads accessors with every bound checked.
struct Accessors<'d, 'b> {
    path: &'d Path,
    root: &'d json::Root,
    buffers: &'d [Cow<'b, [u8]>],
    /// Bound on values made from nothing (accessors without a buffer view).
    budget: usize,
}

fn comp_size(c: ComponentType) -> usize {
    match c {
        ComponentType::I8 | ComponentType::U8 => 1,
        ComponentType::I16 | ComponentType::U16 => 2,
        ComponentType::U32 | ComponentType::F32 => 4,
    }
}

fn decode(c: ComponentType, b: &[u8], normalized: bool) -> f64 {
    let g = |k: usize| b.get(k).copied().unwrap_or(0);
    match c {
        ComponentType::I8 => {
            let v = f64::from(g(0) as i8);
            if normalized {
                (v / 127.0).max(-1.0)
            } else {
                v
            }
        }
        ComponentType::U8 => {
            let v = f64::from(g(0));
            if normalized {
                v / 255.0
            } else {
                v
            }
        }
        ComponentType::I16 => {
            let v = f64::from(i16::from_le_bytes([g(0), g(1)]));
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        ComponentType::U16 => {
            let v = f64::from(u16::from_le_bytes([g(0), g(1)]));
            if normalized {
                v / 65535.0
            } else {
                v
            }
        }
        ComponentType::U32 => f64::from(u32::from_le_bytes([g(0), g(1), g(2), g(3)])),
        ComponentType::F32 => f64::from(f32::from_le_bytes([g(0), g(1), g(2), g(3)])),
    }
}

impl Accessors<'_, '_> {
    fn err(&self, i: usize, reason: impl std::fmt::Display) -> ImportError {
        bad(self.path, Location::File, format!("accessor {i}: {reason}"))
    }

    /// The bytes of buffer view `v`.
    fn view(&self, i: usize, v: usize) -> Result<(&[u8], Option<usize>), ImportError> {
        let view = self
            .root
            .buffer_views
            .get(v)
            .ok_or_else(|| self.err(i, format!("no buffer view {v}")))?;
        let buf = self
            .buffers
            .get(view.buffer.value())
            .ok_or_else(|| self.err(i, format!("view {v}: no buffer {}", view.buffer.value())))?;
        let start = view.byte_offset.map_or(0, |o| o.0);
        let len = view.byte_length.0;
        let data = usize::try_from(start)
            .ok()
            .zip(usize::try_from(len).ok())
            .and_then(|(s, l)| buf.get(s..s.checked_add(l)?))
            .ok_or_else(|| {
                self.err(
                    i,
                    format!(
                        "view {v} ({len} bytes at {start}) runs past its buffer of {} bytes",
                        buf.len()
                    ),
                )
            })?;
        Ok((data, view.byte_stride.map(|s| s.0).filter(|&s| s > 0)))
    }

    /// `count` elements of `elem` bytes from a view, at `offset`, with `stride`.
    fn elements<'s>(
        &self,
        i: usize,
        data: &'s [u8],
        offset: u64,
        stride: usize,
        elem: usize,
        count: usize,
    ) -> Result<impl Iterator<Item = &'s [u8]> + 's, ImportError> {
        if count > 0 {
            let need = usize::try_from(offset).ok().and_then(|o| {
                stride
                    .checked_mul(count - 1)?
                    .checked_add(elem)?
                    .checked_add(o)
            });
            if need.is_none_or(|n| n > data.len()) {
                return Err(self.err(
                    i,
                    format!("{count} elements of {elem} bytes (stride {stride}, offset {offset}) do not fit in the view's {} bytes", data.len()),
                ));
            }
        }
        let o = usize::try_from(offset).unwrap_or(0);
        Ok((0..count).filter_map(move |k| data.get(o + k * stride..o + k * stride + elem)))
    }

    /// Accessor `i` as f64 values, `components` per element.
    fn read(&mut self, i: usize) -> Result<(Vec<f64>, usize), ImportError> {
        let a = self
            .root
            .accessors
            .get(i)
            .ok_or_else(|| self.err(i, "no such accessor"))?;
        let Checked::Valid(ct) = a.component_type else {
            return Err(self.err(i, "invalid component type"));
        };
        let ct = ct.0;
        let comps = match a.type_ {
            Checked::Valid(Type::Scalar) => 1,
            Checked::Valid(Type::Vec2) => 2,
            Checked::Valid(Type::Vec3) => 3,
            Checked::Valid(Type::Vec4) => 4,
            Checked::Valid(t) => {
                return Err(ImportError::unsupported(
                    self.path,
                    Location::File,
                    format!("accessor {i}: matrix type {t:?}"),
                ))
            }
            Checked::Invalid => return Err(self.err(i, "invalid type")),
        };
        let cs = comp_size(ct);
        let elem = cs * comps;
        let count_u = a.count.0;
        let norm = a.normalized;
        let mut out: Vec<f64>;
        if let Some(v) = a.buffer_view {
            let (data, stride) = self.view(i, v.value())?;
            let stride = stride.unwrap_or(elem);
            if stride < elem {
                return Err(self.err(
                    i,
                    format!("stride {stride} is smaller than an element ({elem} bytes)"),
                ));
            }
            let count = usize::try_from(count_u)
                .ok()
                .filter(|&c| c <= data.len())
                .ok_or_else(|| self.err(i, format!("count {count_u} does not fit its view")))?;
            let offset = a.byte_offset.map_or(0, |o| o.0);
            out = Vec::with_capacity(count * comps);
            for e in self.elements(i, data, offset, stride, elem, count)? {
                for c in 0..comps {
                    out.push(decode(ct, &e[c * cs..], norm));
                }
            }
            if out.len() != count * comps {
                return Err(self.err(i, "elements out of range"));
            }
        } else {
            let n = usize::try_from(count_u)
                .ok()
                .and_then(|c| c.checked_mul(comps))
                .filter(|&n| n <= self.budget)
                .ok_or_else(|| {
                    self.err(i, format!("count {count_u} without a buffer view is larger than the data could describe"))
                })?;
            self.budget -= n;
            out = vec![0.0; n];
        }
        if let Some(s) = &a.sparse {
            let count = usize::try_from(s.count.0).unwrap_or(usize::MAX);
            let Checked::Valid(it) = s.indices.component_type else {
                return Err(self.err(i, "invalid sparse index type"));
            };
            let it = it.0;
            if !matches!(
                it,
                ComponentType::U8 | ComponentType::U16 | ComponentType::U32
            ) {
                return Err(self.err(i, "sparse indices must be unsigned integers"));
            }
            let (idata, _) = self.view(i, s.indices.buffer_view.value())?;
            let (vdata, _) = self.view(i, s.values.buffer_view.value())?;
            if count > idata.len() {
                return Err(self.err(i, format!("sparse count {count} does not fit its view")));
            }
            let isz = comp_size(it);
            let idx: Vec<&[u8]> = self
                .elements(i, idata, s.indices.byte_offset.0, isz, isz, count)?
                .collect();
            let vals: Vec<&[u8]> = self
                .elements(i, vdata, s.values.byte_offset.0, elem, elem, count)?
                .collect();
            for (ib, vb) in idx.iter().zip(&vals) {
                let k = decode(it, ib, false) as usize;
                let slot = out
                    .get_mut(k * comps..(k + 1) * comps)
                    .ok_or_else(|| self.err(i, format!("sparse index {k} out of range")))?;
                for (c, x) in slot.iter_mut().enumerate() {
                    *x = decode(ct, &vb[c * cs..], norm);
                }
            }
        }
        Ok((out, comps))
    }
}

fn mul(a: &Mat4, b: &Mat4) -> Mat4 {
    // Column-major: m[col][row].
    let mut r = [[0.0; 4]; 4];
    for (c, col) in r.iter_mut().enumerate() {
        for (row, x) in col.iter_mut().enumerate() {
            *x = (0..4).map(|k| a[k][row] * b[c][k]).sum();
        }
    }
    r
}

fn to_f64(m: [[f32; 4]; 4]) -> Mat4 {
    m.map(|c| c.map(f64::from))
}

fn apply_point(m: &Mat4, p: [f64; 3]) -> [f64; 3] {
    let mut r = [0.0; 3];
    for (row, x) in r.iter_mut().enumerate() {
        *x = m[0][row] * p[0] + m[1][row] * p[1] + m[2][row] * p[2] + m[3][row];
    }
    r
}

fn apply_linear(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    let mut r = [0.0; 3];
    for (row, x) in r.iter_mut().enumerate() {
        *x = m[0][row] * v[0] + m[1][row] * v[1] + m[2][row] * v[2];
    }
    r
}

/// The linear part and the normal matrix (inverse transpose, up to a positive factor).
fn linear_parts(m: &Mat4) -> ([[f64; 3]; 3], [[f64; 3]; 3]) {
    let a = [
        [m[0][0], m[0][1], m[0][2]],
        [m[1][0], m[1][1], m[1][2]],
        [m[2][0], m[2][1], m[2][2]],
    ];
    // Cofactor matrix: cof(A) = det(A) A^{-T}; column j of cof from columns of A.
    let cross = |u: [f64; 3], v: [f64; 3]| {
        [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ]
    };
    // A⁻¹ has the rows (a1 × a2, a2 × a0, a0 × a1) / det, so these are the columns of
    // cof(A) = det · A⁻ᵀ; multiplied by sign(det) they give A⁻ᵀ up to a positive factor.
    let mut n = [cross(a[1], a[2]), cross(a[2], a[0]), cross(a[0], a[1])];
    let det: f64 = (0..3).map(|k| a[0][k] * n[0][k]).sum();
    if det < 0.0 {
        for x in n.iter_mut().flatten() {
            *x = -*x;
        }
    }
    (a, n)
}

fn normalize(v: [f64; 3]) -> [f64; 3] {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if l > 0.0 && l.is_finite() {
        v.map(|x| x / l)
    } else {
        [f64::NAN; 3]
    }
}

fn field_name(s: &Semantic) -> Option<String> {
    Some(match s {
        Semantic::Positions => return None,
        Semantic::Normals => "normals".into(),
        Semantic::Tangents => "tangents".into(),
        Semantic::Colors(0) => "colors".into(),
        Semantic::Colors(n) => format!("color_{n}"),
        Semantic::TexCoords(0) => "texcoords".into(),
        Semantic::TexCoords(n) => format!("texcoord_{n}"),
        Semantic::Joints(n) => format!("joints_{n}"),
        Semantic::Weights(n) => format!("weights_{n}"),
    })
}

/// Point fields being gathered: name → (components, values); points before a field first
/// appeared, or in primitives without it, get NaN.
#[derive(Default)]
struct Attrs {
    fields: BTreeMap<String, (usize, Vec<f32>)>,
}

impl Attrs {
    fn pad_all(&mut self, points: usize) {
        for (c, v) in self.fields.values_mut() {
            v.resize(points * *c, f32::NAN);
        }
    }
}

struct Builder<'d, 'b> {
    acc: Accessors<'d, 'b>,
    mesh: MixedMesh,
    attrs: Attrs,
    dropped_leftover: bool,
    /// Points still allowed: instancing a mesh from many nodes multiplies it, so the output
    /// is bounded by the input's size.
    points_left: usize,
    /// Indices still allowed, read or made into cells (the larger of the two per primitive):
    /// instancing multiplies cells as it multiplies points, and index lists are read again
    /// for every instance even where they make no cells (`POINTS`).
    indices_left: usize,
}

impl Builder<'_, '_> {
    fn primitive(&mut self, prim: &gltf::Primitive<'_>, world: &Mat4) -> Result<(), ImportError> {
        let path = self.acc.path;
        let Some(pos_acc) = prim.get(&Semantic::Positions) else {
            return Ok(());
        };
        let (pos, pc) = self.acc.read(pos_acc.index())?;
        if pc != 3 {
            return Err(bad(
                path,
                Location::File,
                format!("accessor {}: POSITION must be VEC3", pos_acc.index()),
            ));
        }
        let n = pos.len() / 3;
        self.points_left = self.points_left.checked_sub(n).ok_or_else(|| {
            ImportError::unsupported(
                path,
                Location::File,
                "the scene instances its meshes into more points than tetvis reads from a file \
                 of this size",
            )
        })?;
        let base = self.mesh.points.len();
        let base32 = u32::try_from(base + n)
            .map(|_| base as u32)
            .map_err(|_| bad(path, Location::File, "more than 2^32 points"))?;
        self.mesh.points.extend(
            pos.chunks_exact(3)
                .map(|p| apply_point(world, [p[0], p[1], p[2]])),
        );
        let (lin, nrm) = linear_parts(world);
        self.attrs.pad_all(base);
        for (sem, acc) in prim.attributes() {
            let Some(name) = field_name(&sem) else {
                continue;
            };
            let (mut vals, comps) = self.acc.read(acc.index())?;
            if vals.len() != n * comps {
                return Err(bad(
                    path,
                    Location::File,
                    format!(
                        "accessor {}: {} elements for {n} positions",
                        acc.index(),
                        vals.len() / comps.max(1)
                    ),
                ));
            }
            if matches!(sem, Semantic::Normals | Semantic::Tangents) && comps >= 3 {
                for t in vals.chunks_exact_mut(comps) {
                    let v = [t[0], t[1], t[2]];
                    let w = if matches!(sem, Semantic::Normals) {
                        normalize(apply_linear(&nrm, v))
                    } else {
                        apply_linear(&lin, v)
                    };
                    t[..3].copy_from_slice(&w);
                }
            }
            let entry = self
                .attrs
                .fields
                .entry(name.clone())
                .or_insert_with(|| (comps, Vec::new()));
            if entry.0 != comps {
                log::warn!(
                    "{}: attribute {name} has {comps} components here and {} elsewhere; dropped",
                    path.display(),
                    entry.0
                );
                entry.1.clear();
                entry.0 = 0;
                continue;
            }
            entry.1.resize(base * comps, f32::NAN);
            entry.1.extend(vals.iter().map(|&v| v as f32));
        }
        let indices: Vec<u32> = match prim.indices() {
            Some(ia) => {
                let (iv, ic) = self.acc.read(ia.index())?;
                if ic != 1 {
                    return Err(bad(
                        path,
                        Location::File,
                        format!("accessor {}: indices must be SCALAR", ia.index()),
                    ));
                }
                let mut out = Vec::with_capacity(iv.len());
                for v in iv {
                    if v < 0.0 || v.fract() != 0.0 || v >= n as f64 {
                        return Err(bad(
                            path,
                            Location::File,
                            format!(
                                "accessor {}: index {v} out of range ({n} vertices)",
                                ia.index()
                            ),
                        ));
                    }
                    out.push(base32 + v as u32);
                }
                out
            }
            None => (0..n as u32).map(|k| base32 + k).collect(),
        };
        let merr = |source| ImportError::Mesh {
            path: path.to_path_buf(),
            source,
        };
        let k = indices.len();
        // Connectivity entries the mode makes of k indices.
        let made = match prim.mode() {
            Mode::Points => 0,
            Mode::Lines | Mode::LineStrip => k,
            Mode::LineLoop => k + 1,
            Mode::Triangles => k - k % 3,
            Mode::TriangleStrip | Mode::TriangleFan => 3 * k.saturating_sub(2),
        };
        self.indices_left = self.indices_left.checked_sub(k.max(made)).ok_or_else(|| {
            ImportError::unsupported(
                path,
                Location::File,
                "the scene instances its meshes into more cells than tetvis reads from a file \
                 of this size",
            )
        })?;
        let m = &mut self.mesh;
        let mut leftover = false;
        match prim.mode() {
            Mode::Points => {}
            Mode::Lines => {
                leftover = !k.is_multiple_of(2);
                for c in indices.chunks_exact(2) {
                    m.push_cell(CellType::Line, c).map_err(merr)?;
                }
            }
            Mode::LineStrip => {
                if k >= 2 {
                    m.push_cell(CellType::PolyLine, &indices).map_err(merr)?;
                }
            }
            Mode::LineLoop => {
                if k >= 2 {
                    let mut l = indices.clone();
                    l.push(indices[0]);
                    m.push_cell(CellType::PolyLine, &l).map_err(merr)?;
                }
            }
            Mode::Triangles => {
                leftover = !k.is_multiple_of(3);
                for c in indices.chunks_exact(3) {
                    m.push_cell(CellType::Triangle, c).map_err(merr)?;
                }
            }
            Mode::TriangleStrip => {
                for i in 0..k.saturating_sub(2) {
                    let t = if i % 2 == 0 {
                        [indices[i], indices[i + 1], indices[i + 2]]
                    } else {
                        [indices[i], indices[i + 2], indices[i + 1]]
                    };
                    m.push_cell(CellType::Triangle, &t).map_err(merr)?;
                }
            }
            Mode::TriangleFan => {
                for i in 0..k.saturating_sub(2) {
                    m.push_cell(
                        CellType::Triangle,
                        &[indices[i + 1], indices[i + 2], indices[0]],
                    )
                    .map_err(merr)?;
                }
            }
        }
        if leftover && !self.dropped_leftover {
            log::warn!(
                "{}: indices left over after the last whole primitive ignored",
                path.display()
            );
            self.dropped_leftover = true;
        }
        Ok(())
    }
}

fn read_with(path: &Path, bytes: &[u8], dir: Option<&Path>) -> Result<Dataset, ImportError> {
    let (json_bytes, bin, base) = if bytes.starts_with(b"glTF") {
        let (j, b) = split_glb(path, bytes)?;
        (j, b, 20)
    } else {
        (bytes, None, 0)
    };
    let doc = parse_document(path, json_bytes, base)?;
    let buffers = load_buffers(path, &doc, bin, dir)?;
    let total: usize = buffers.iter().map(|b| b.len()).sum();
    let mut b = Builder {
        acc: Accessors {
            path,
            root: doc.as_json(),
            buffers: &buffers,
            budget: total.saturating_mul(64).saturating_add(1 << 20),
        },
        mesh: MixedMesh::new(),
        attrs: Attrs::default(),
        dropped_leftover: false,
        points_left: total
            .saturating_add(json_bytes.len())
            .saturating_mul(8)
            .saturating_add(1 << 24),
        indices_left: total
            .saturating_add(json_bytes.len())
            .saturating_mul(8)
            .saturating_add(1 << 24),
    };
    let scene = doc.default_scene().or_else(|| doc.scenes().next());
    let mut roots: Vec<gltf::Node<'_>> = match &scene {
        Some(s) => s.nodes().collect(),
        None => {
            let mut child = vec![false; doc.nodes().len()];
            for n in doc.nodes() {
                for c in n.children() {
                    if let Some(x) = child.get_mut(c.index()) {
                        *x = true;
                    }
                }
            }
            doc.nodes()
                .filter(|n| !child.get(n.index()).copied().unwrap_or(false))
                .collect()
        }
    };
    if doc.nodes().len() == 0 {
        for mesh in doc.meshes() {
            for p in mesh.primitives() {
                b.primitive(&p, &IDENTITY)?;
            }
        }
    }
    // Depth-first over the node trees; a node is visited at most once, so a cyclic document
    // cannot loop.
    let mut visited = vec![false; doc.nodes().len()];
    roots.reverse();
    let mut stack: Vec<(gltf::Node<'_>, Mat4)> = roots.into_iter().map(|n| (n, IDENTITY)).collect();
    while let Some((node, parent)) = stack.pop() {
        match visited.get_mut(node.index()) {
            Some(v) if !*v => *v = true,
            _ => continue,
        }
        let world = mul(&parent, &to_f64(node.transform().matrix()));
        if let Some(mesh) = node.mesh() {
            for p in mesh.primitives() {
                b.primitive(&p, &world)?;
            }
        }
        let kids: Vec<_> = node.children().collect();
        for c in kids.into_iter().rev() {
            stack.push((c, world));
        }
    }
    let npts = b.mesh.points.len();
    b.attrs.pad_all(npts);
    let mut mesh = b.mesh;
    let merr = |source| ImportError::Mesh {
        path: path.to_path_buf(),
        source,
    };
    for (name, (comps, vals)) in b.attrs.fields {
        if comps > 0 {
            mesh.point_data
                .insert(Field::new(name, comps, vals).map_err(merr)?);
        }
    }
    mesh.check().map_err(merr)?;
    Ok(Dataset::Unstructured(mesh))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mesh(r: Result<Dataset, ImportError>) -> Result<MixedMesh, String> {
        match r {
            Ok(Dataset::Unstructured(m)) => Ok(m),
            Ok(_) => Err("grid".into()),
            Err(e) => Err(e.to_string()),
        }
    }

    /// A triangle (3 f32 positions) in a data URI, with a given node and extra JSON.
    fn doc(node: &str, accessor_extra: &str) -> String {
        let mut data = Vec::new();
        for v in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
            data.extend(v.to_le_bytes());
        }
        let b64 = base64::engine::general_purpose::STANDARD.encode(&data);
        format!(
            r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],
            "nodes":[{node}],"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"_ID":0}}}}]}}],
            "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"{accessor_extra}}}],
            "bufferViews":[{{"buffer":0,"byteLength":36}}],
            "buffers":[{{"byteLength":36,"uri":"data:application/octet-stream;base64,{b64}"}}]}}"#
        )
    }

    #[test]
    fn decomposed_transform_and_missing_min_max() -> Result<(), String> {
        // Rotate 90° about z, then translate by (10, 0, 0); scale 2.
        let s = std::f32::consts::FRAC_1_SQRT_2;
        let node = format!(
            r#"{{"mesh":0,"translation":[10,0,0],"rotation":[0,0,{s},{s}],"scale":[2,2,2]}}"#
        );
        let m = mesh(read(Path::new("t.gltf"), doc(&node, "").as_bytes()))?;
        assert_eq!(m.types, vec![CellType::Triangle]);
        let p = m.points[1];
        assert!(
            (p[0] - 10.0).abs() < 1e-6 && (p[1] - 2.0).abs() < 1e-6 && p[2].abs() < 1e-6,
            "{p:?}"
        );
        Ok(())
    }

    #[test]
    fn malformed() {
        let e = |b: &[u8]| {
            mesh(read(Path::new("bad.gltf"), b))
                .err()
                .unwrap_or_default()
        };
        assert!(e(b"").contains("bad.gltf"));
        assert!(e(b"{").contains("bad.gltf, line 1"));
        assert!(e(b"{}").contains("bad.gltf"));
        assert!(e(b"glTF").contains("byte 4"));
        assert!(e(b"glTF\x02\0\0\0\x05\0\0\0").contains("byte 8"));
        assert!(e(b"glTF\x01\0\0\0\x0c\0\0\0").contains("unsupported"));
        assert!(e(b"glTF\x02\0\0\0\x18\0\0\0\xff\0\0\0JSON{}  ").contains("byte 12"));
        let huge = doc(r#"{"mesh":0}"#, "").replace(r#""count":3"#, r#""count":1000000000000"#);
        assert!(
            e(huge.as_bytes()).contains("accessor 0"),
            "{}",
            e(huge.as_bytes())
        );
        let off = doc(r#"{"mesh":0}"#, r#","byteOffset":8"#);
        assert!(e(off.as_bytes()).contains("accessor 0"));
        let no_view = doc(r#"{"mesh":0}"#, "").replace(r#""bufferView":0,"#, "");
        assert!(
            e(no_view.as_bytes()).contains("bufferView"),
            "{}",
            e(no_view.as_bytes())
        );
        let sparse = doc(
            r#"{"mesh":0}"#,
            r#","sparse":{"count":1,"indices":{"bufferView":0,"componentType":5125},"values":{"bufferView":0}}"#,
        )
        .replace(r#""bufferView":0,"componentType":5126"#, r#""componentType":5126"#);
        let ok = mesh(read(Path::new("s.gltf"), sparse.as_bytes()));
        assert_eq!(ok.map(|m| m.points), Ok(vec![[0.0; 3]; 3]));
        let sparse_huge = sparse.replace(r#""count":3"#, r#""count":100000000000"#);
        assert!(
            e(sparse_huge.as_bytes()).contains("accessor 0"),
            "{}",
            e(sparse_huge.as_bytes())
        );
        let ext = doc(r#"{"mesh":0}"#, "").replace(
            r#""byteLength":36,"uri":"data:application/octet-stream;base64,"#,
            r#""byteLength":36,"uri":"tri.bin","x":""#,
        );
        assert!(
            e(ext.as_bytes()).contains("read_file"),
            "{}",
            e(ext.as_bytes())
        );
        let draco = doc(r#"{"mesh":0}"#, "").replacen(
            '{',
            r#"{"extensionsRequired":["KHR_draco_mesh_compression"],"#,
            1,
        );
        assert!(
            e(draco.as_bytes()).contains("unsupported"),
            "{}",
            e(draco.as_bytes())
        );
        let quant = doc(r#"{"mesh":0}"#, "").replacen('{', r#"{"extensionsRequired":["KHR_mesh_quantization"],"extensionsUsed":["KHR_mesh_quantization"],"#, 1);
        assert!(mesh(read(Path::new("q.gltf"), quant.as_bytes())).is_ok());
        let cyc = doc(r#"{"mesh":0,"children":[0]}"#, "");
        let r = mesh(read(Path::new("cyc.gltf"), cyc.as_bytes()));
        assert!(r.is_err() || r.is_ok_and(|m| m.num_cells() <= 1));
    }
}
