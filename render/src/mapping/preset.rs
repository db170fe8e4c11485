//! ParaView colour-map presets: the JSON form (the schema of ParaView's
//! `Remoting/Views/ColorMaps.json`, as `vtkSMTransferFunctionProxy` exports it) and the
//! legacy XML form.
//!
//! What is read, per preset:
//! - `Name`; `ColorSpace` ([`ColorSpace::parse`]); `NanColor`; `UseLogScale`; `HSVWrap`
//!   (default on, as in VTK);
//! - `RGBPoints` `[x, r, g, b, …]`: the colour control points, kept as given (colours must
//!   be finite and ≥ 0);
//! - `Points` `[x, alpha, midpoint, sharpness, …]`: the opacity control points. Alphas are
//!   clamped to [0, 1], midpoints to [1e-5, 1 − 1e-5] and sharpness to [0, 1]. See
//!   [`opacity_pwl`] for how the curve becomes piecewise linear.
//! - Presets with `IndexedColors` and no `RGBPoints` (categorical maps) are skipped with a
//!   warning; `Annotations` and metadata are ignored.
//!
//! The legacy XML form is `<ColorMaps><ColorMap name=".." space=".."><Point x o r g b/>…
//! <NaN r g b/></ColorMap>…</ColorMaps>` (or a lone `<ColorMap>`); the `o` attributes, when
//! present on every point, make a linear opacity function.
//!
//! **Duplicate abscissae.** ParaView allows two control points at the same x to make a
//! jump. A run of equal abscissae keeps its first and last point (the ones in between are
//! invisible in a jump); the last is moved to x + δ with δ = 10⁻⁶ of the preset's span (or
//! of max(|x|, 1) when the span is 0), at most a quarter of the gap to the next point. At the
//! end of the list the first of the run is moved back by δ instead. So a jump becomes a
//! ramp of relative width 10⁻⁶. Decreasing abscissae are an error.

use std::path::Path;

use super::colorspace::{refine, to_rgb_pwl, ColorSpace, STAGE_TOLERANCE};
use crate::tf::Pwl;
use crate::RenderError;

/// A parsed preset.
#[derive(Clone, Debug, PartialEq)]
pub struct Preset {
    /// The preset's name (`"preset N"`, counting from 0, when the file gives none).
    pub name: String,
    /// The colour control points as given (duplicates nudged), to be interpolated in
    /// `color_space`: [`Preset::rgb`] gives the RGB function the renderer integrates.
    pub color: Pwl<3>,
    /// The opacity function, already piecewise linear ([`opacity_pwl`]), if the preset has
    /// `Points`.
    pub opacity: Option<Pwl<1>>,
    /// How colours are interpolated between control points.
    pub color_space: ColorSpace,
    /// The colour of NaN values (unused by the renderer: NaN data is refused).
    pub nan_color: Option<[f64; 3]>,
    /// Whether the preset maps the logarithm of the scalar (see [`super::Mapping`]).
    pub log_scale: bool,
    /// Whether HSV interpolation takes the short way round the hue circle.
    pub hsv_wrap: bool,
}

impl Preset {
    /// The colour as an RGB piecewise-linear function ([`super::colorspace::to_rgb_pwl`]):
    /// exact for [`ColorSpace::Rgb`], within [`super::colorspace::COLOR_TOLERANCE`] for HSV, Lab and Diverging,
    /// a near-step for Step.
    ///
    /// # Errors
    /// [`RenderError::BadTransferFunction`] (not expected for a parsed preset).
    pub fn rgb(&self) -> Result<Pwl<3>, RenderError> {
        to_rgb_pwl(
            self.color.xs(),
            self.color.ys(),
            self.color_space,
            self.hsv_wrap,
        )
    }
}

fn bad(msg: impl Into<String>) -> RenderError {
    RenderError::BadTransferFunction(msg.into())
}

/// Reads every preset of a ParaView preset file (JSON array or object, or legacy XML).
///
/// # Errors
/// [`RenderError::BadTransferFunction`] naming the file when it cannot be read or parsed.
pub fn read_presets(path: &Path) -> Result<Vec<Preset>, RenderError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| bad(format!("cannot read {}: {e}", path.display())))?;
    parse_presets(&text).map_err(|e| match e {
        RenderError::BadTransferFunction(m) => bad(format!("{}: {m}", path.display())),
        e => e,
    })
}

/// Parses presets from text: XML when it starts with `<`, JSON otherwise.
///
/// # Errors
/// [`RenderError::BadTransferFunction`] for malformed text, a preset without colour points,
/// values that are not finite, negative colours, decreasing abscissae, or a file with no
/// usable preset.
pub fn parse_presets(text: &str) -> Result<Vec<Preset>, RenderError> {
    let t = text.trim_start_matches('\u{feff}').trim_start();
    let (presets, skipped) = if t.starts_with('<') {
        (parse_xml(t)?, 0)
    } else {
        parse_json(t)?
    };
    if presets.is_empty() {
        return Err(bad(if skipped > 0 {
            format!("no usable preset ({skipped} categorical presets are not supported)")
        } else {
            "no preset in the text".to_string()
        }));
    }
    Ok(presets)
}

/// Picks a preset by name (case-insensitive), or the first one when `name` is None.
///
/// # Errors
/// [`RenderError::BadTransferFunction`] listing the names available.
pub fn choose<'a>(presets: &'a [Preset], name: Option<&str>) -> Result<&'a Preset, RenderError> {
    let found = match name {
        None => presets.first(),
        Some(n) => presets.iter().find(|p| p.name.eq_ignore_ascii_case(n)),
    };
    found.ok_or_else(|| {
        let names: Vec<&str> = presets.iter().map(|p| p.name.as_str()).collect();
        bad(format!(
            "no preset {} (available: {})",
            name.map_or_else(|| "at all".to_string(), |n| format!("{n:?}")),
            if names.is_empty() {
                "none".to_string()
            } else {
                names.join(", ")
            }
        ))
    })
}

// ---------------------------------------------------------------------------------------
// Control points

/// Removes and nudges duplicate abscissae as the module docs say. `what` names the list in
/// errors.
pub(crate) fn nudge_duplicates<T: Copy>(
    pts: Vec<(f64, T)>,
    what: &str,
) -> Result<Vec<(f64, T)>, RenderError> {
    if pts.is_empty() {
        return Err(bad(format!("{what}: no control points")));
    }
    if let Some(i) = pts.iter().position(|p| !p.0.is_finite()) {
        return Err(bad(format!(
            "{what}: control point {i} has a non-finite abscissa"
        )));
    }
    if let Some(i) = pts.windows(2).position(|w| w[1].0 < w[0].0) {
        return Err(bad(format!(
            "{what}: control points {i} and {} decrease ({} then {})",
            i + 1,
            pts[i].0,
            pts[i + 1].0
        )));
    }
    let span = pts[pts.len() - 1].0 - pts[0].0;
    // Runs of equal abscissae: keep the first and last of each.
    let mut runs: Vec<Vec<(f64, T)>> = Vec::new();
    for p in pts {
        match runs.last_mut() {
            Some(r) if r[0].0 == p.0 => {
                if r.len() == 2 {
                    r[1] = p;
                } else {
                    r.push(p);
                }
            }
            _ => runs.push(vec![p]),
        }
    }
    let n = runs.len();
    let xs: Vec<f64> = runs.iter().map(|r| r[0].0).collect();
    let mut out = Vec::with_capacity(2 * n);
    for (k, run) in runs.into_iter().enumerate() {
        let x = xs[k];
        let delta = 1e-6 * if span > 0.0 { span } else { x.abs().max(1.0) };
        if run.len() == 1 {
            out.push(run[0]);
        } else if k + 1 < n {
            let d = delta.min(0.25 * (xs[k + 1] - x));
            out.push(run[0]);
            out.push((x + d, run[1].1));
        } else {
            let d = if k > 0 {
                delta.min(0.25 * (x - xs[k - 1]))
            } else {
                delta
            };
            out.push((x - d, run[0].1));
            out.push(run[1]);
        }
    }
    // Rounding can still leave equal neighbours for spans near the f64 resolution.
    if out.windows(2).any(|w| w[0].0 >= w[1].0) {
        return Err(bad(format!(
            "{what}: control points too close together to be told apart"
        )));
    }
    Ok(out)
}

/// One opacity control point: x, alpha, midpoint, sharpness.
pub type OpacityPoint = [f64; 4];

/// The value of VTK's piecewise function between `p` and the next point `q` at fraction
/// `s` ∈ [0, 1] of the interval, from our reading of `vtkPiecewiseFunction` (checked
/// against VTK 9.7, fixture `presets/vtk_reference.json`):
///
/// 1. the midpoint `m` of `p` moves the half-way point: `s' = s/(2m)` for `s < m`, else
///    `s' = ½ + (s − m)/(2(1 − m))`;
/// 2. sharpness `σ` of `p`: σ < 0.01 is linear in `s'` (`y_p + s'(y_q − y_p)`); otherwise
///    `s'` is first pushed towards the ends, `s'' = ½(2s')^(1+10σ)` below ½ and
///    `1 − ½(2(1 − s'))^(1+10σ)` above, and the value is the cubic Hermite curve from `y_p`
///    to `y_q` at `s''` with both end slopes `(1 − σ)(y_q − y_p)`, clamped to the range of
///    `y_p` and `y_q`. (σ = 1 is thus a steep but continuous S-curve with flat ends, not a
///    jump.)
#[must_use]
pub fn piecewise_value(p: OpacityPoint, q: OpacityPoint, s: f64) -> f64 {
    let (y1, y2, m, sharp) = (p[1], q[1], p[2], p[3]);
    let s = s.clamp(0.0, 1.0);
    let s = if s < m {
        0.5 * s / m
    } else {
        0.5 + 0.5 * (s - m) / (1.0 - m)
    };
    if sharp < 0.01 {
        return y1 + s * (y2 - y1);
    }
    let e = 1.0 + 10.0 * sharp;
    let s = if s < 0.5 {
        0.5 * (2.0 * s).powf(e)
    } else {
        1.0 - 0.5 * (2.0 * (1.0 - s)).powf(e)
    };
    let (ss, sss) = (s * s, s * s * s);
    let h1 = 2.0 * sss - 3.0 * ss + 1.0;
    let h2 = -2.0 * sss + 3.0 * ss;
    let h3 = sss - 2.0 * ss + s;
    let h4 = sss - ss;
    let slope = (1.0 - sharp) * (y2 - y1);
    let v = h1 * y1 + h2 * y2 + (h3 + h4) * slope;
    v.clamp(y1.min(y2), y1.max(y2))
}

/// The opacity points as a piecewise-linear function:
/// - midpoint ½ and sharpness < 0.01 (ParaView's default 0.5, 0): the points, exactly;
/// - sharpness < 0.01 with another midpoint: one extra point at the midpoint with the mean
///   value (exact: the curve is two linear pieces);
/// - otherwise bisection points until the linear pieces follow [`piecewise_value`] within
///   [`STAGE_TOLERANCE`] (so within [`super::colorspace::COLOR_TOLERANCE`]).
///
/// # Errors
/// [`RenderError::BadTransferFunction`] for no points, non-finite values or decreasing x.
pub fn opacity_pwl(points: &[OpacityPoint]) -> Result<Pwl<1>, RenderError> {
    if let Some(i) = points.iter().position(|p| p.iter().any(|v| !v.is_finite())) {
        return Err(bad(format!("opacity point {i} is not finite")));
    }
    let pts: Vec<(f64, [f64; 3])> = points
        .iter()
        .map(|p| {
            (
                p[0],
                [
                    p[1].clamp(0.0, 1.0),
                    p[2].clamp(1e-5, 1.0 - 1e-5),
                    p[3].clamp(0.0, 1.0),
                ],
            )
        })
        .collect();
    let pts = nudge_duplicates(pts, "opacity")?;
    let mut out: Vec<(f64, [f64; 1])> = Vec::with_capacity(pts.len());
    for k in 0..pts.len() {
        let (x1, [y1, m, sharp]) = pts[k];
        out.push((x1, [y1]));
        let Some(&(x2, [y2, _, _])) = pts.get(k + 1) else {
            break;
        };
        let dx = x2 - x1;
        let xm = x1 + m * dx;
        if sharp < 0.01 {
            if m != 0.5 && xm > x1 && xm < x2 {
                out.push((xm, [0.5 * (y1 + y2)]));
            }
        } else {
            let (p, q) = ([x1, y1, m, sharp], [x2, y2, 0.5, 0.0]);
            let f = |x: f64| [piecewise_value(p, q, (x - x1) / dx)];
            if refine((x1, [y1]), (x2, [y2]), &f, STAGE_TOLERANCE, &mut out) {
                log::warn!("an opacity curve needed more than 2^14 pieces in an interval");
            }
        }
    }
    let (xs, ys) = out.into_iter().unzip();
    Pwl::new(xs, ys)
}

/// The colour function from `(x, rgb)` points.
fn color_pwl(pts: Vec<(f64, [f64; 3])>, name: &str) -> Result<Pwl<3>, RenderError> {
    if let Some(i) = pts
        .iter()
        .position(|p| p.1.iter().any(|v| !v.is_finite() || *v < 0.0))
    {
        return Err(bad(format!(
            "preset {name:?}: colour point {i} is not finite or negative"
        )));
    }
    let pts = nudge_duplicates(pts, &format!("preset {name:?} colours"))?;
    let (xs, ys) = pts.into_iter().unzip();
    Pwl::new(xs, ys)
}

// ---------------------------------------------------------------------------------------
// JSON

fn numbers(v: &serde_json::Value, key: &str, name: &str) -> Result<Vec<f64>, RenderError> {
    let arr = v
        .as_array()
        .ok_or_else(|| bad(format!("preset {name:?}: {key} is not an array")))?;
    arr.iter()
        .enumerate()
        .map(|(i, x)| {
            x.as_f64()
                .ok_or_else(|| bad(format!("preset {name:?}: {key}[{i}] is not a number")))
        })
        .collect()
}

fn tuples<const K: usize>(
    flat: &[f64],
    key: &str,
    name: &str,
) -> Result<Vec<[f64; K]>, RenderError> {
    if flat.is_empty() || !flat.len().is_multiple_of(K) {
        return Err(bad(format!(
            "preset {name:?}: {key} holds {} numbers, not a positive multiple of {K}",
            flat.len()
        )));
    }
    Ok(flat
        .chunks_exact(K)
        .map(|c| std::array::from_fn(|k| c[k]))
        .collect())
}

fn parse_json(text: &str) -> Result<(Vec<Preset>, usize), RenderError> {
    let v: serde_json::Value =
        serde_json::from_str(text).map_err(|e| bad(format!("malformed JSON: {e}")))?;
    let items: Vec<&serde_json::Value> = match &v {
        serde_json::Value::Array(a) => a.iter().collect(),
        serde_json::Value::Object(_) => vec![&v],
        _ => return Err(bad("a preset file holds a JSON array or object")),
    };
    let mut out = Vec::new();
    let mut skipped = 0;
    for (i, item) in items.into_iter().enumerate() {
        let obj = item
            .as_object()
            .ok_or_else(|| bad(format!("preset {i} is not a JSON object")))?;
        let name = obj
            .get("Name")
            .and_then(|n| n.as_str())
            .map_or_else(|| format!("preset {i}"), str::to_string);
        let Some(rgb) = obj.get("RGBPoints") else {
            if obj.contains_key("IndexedColors") {
                log::warn!("skipping categorical preset {name:?} (IndexedColors)");
                skipped += 1;
                continue;
            }
            return Err(bad(format!("preset {name:?} has no RGBPoints")));
        };
        let rgb = tuples::<4>(&numbers(rgb, "RGBPoints", &name)?, "RGBPoints", &name)?;
        let color = color_pwl(
            rgb.iter().map(|p| (p[0], [p[1], p[2], p[3]])).collect(),
            &name,
        )?;
        let opacity = match obj.get("Points") {
            None => None,
            Some(p) => Some(
                opacity_pwl(&tuples::<4>(
                    &numbers(p, "Points", &name)?,
                    "Points",
                    &name,
                )?)
                .map_err(|e| bad(format!("preset {name:?}: {e}")))?,
            ),
        };
        let color_space = match obj.get("ColorSpace") {
            None => ColorSpace::Rgb,
            Some(s) => ColorSpace::parse(
                s.as_str()
                    .ok_or_else(|| bad(format!("preset {name:?}: ColorSpace is not a string")))?,
            )?,
        };
        let nan_color = match obj.get("NanColor") {
            None => None,
            Some(c) => {
                let c = numbers(c, "NanColor", &name)?;
                match c[..] {
                    [r, g, b, ..] => Some([r, g, b]),
                    _ => return Err(bad(format!("preset {name:?}: NanColor needs 3 numbers"))),
                }
            }
        };
        let flag = |key: &str, default: bool| match obj.get(key) {
            None => Ok(default),
            Some(serde_json::Value::Bool(b)) => Ok(*b),
            Some(serde_json::Value::Number(n)) => Ok(n.as_f64() != Some(0.0)),
            Some(_) => Err(bad(format!("preset {name:?}: {key} is not a boolean"))),
        };
        out.push(Preset {
            log_scale: flag("UseLogScale", false)?,
            hsv_wrap: flag("HSVWrap", true)?,
            name,
            color,
            opacity,
            color_space,
            nan_color,
        });
    }
    Ok((out, skipped))
}

// ---------------------------------------------------------------------------------------
// Legacy XML

/// The attributes of an element as (name, value) pairs.
fn xml_attrs(e: &quick_xml::events::BytesStart<'_>) -> Result<Vec<(String, String)>, RenderError> {
    e.attributes()
        .map(|a| {
            let a = a.map_err(|err| bad(format!("malformed XML attribute: {err}")))?;
            let key = String::from_utf8_lossy(a.key.as_ref()).into_owned();
            let value = a
                .unescape_value()
                .map_err(|err| bad(format!("malformed XML attribute value: {err}")))?
                .into_owned();
            Ok((key, value))
        })
        .collect()
}

fn xml_number(
    attrs: &[(String, String)],
    key: &str,
    what: &str,
) -> Result<Option<f64>, RenderError> {
    match attrs.iter().find(|(k, _)| k.eq_ignore_ascii_case(key)) {
        None => Ok(None),
        Some((_, v)) => v
            .trim()
            .parse::<f64>()
            .map(Some)
            .map_err(|_| bad(format!("{what}: attribute {key}={v:?} is not a number"))),
    }
}

/// A colour map being read from XML.
struct XmlMap {
    name: String,
    space: ColorSpace,
    points: Vec<(f64, [f64; 3])>,
    alphas: Vec<Option<f64>>,
    nan: Option<[f64; 3]>,
}

impl XmlMap {
    fn finish(self) -> Result<Preset, RenderError> {
        let name = self.name;
        if self.points.is_empty() {
            return Err(bad(format!("colour map {name:?} has no Point elements")));
        }
        let opacity = if self.alphas.iter().all(Option::is_some) {
            let pts: Vec<OpacityPoint> = self
                .points
                .iter()
                .zip(&self.alphas)
                .map(|(p, a)| [p.0, a.unwrap_or(1.0), 0.5, 0.0])
                .collect();
            Some(opacity_pwl(&pts).map_err(|e| bad(format!("colour map {name:?}: {e}")))?)
        } else {
            None
        };
        Ok(Preset {
            color: color_pwl(self.points, &name)?,
            name,
            opacity,
            color_space: self.space,
            nan_color: self.nan,
            log_scale: false,
            hsv_wrap: true,
        })
    }
}

fn parse_xml(text: &str) -> Result<Vec<Preset>, RenderError> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(text);
    let mut out = Vec::new();
    let mut current: Option<XmlMap> = None;
    loop {
        let ev = reader.read_event().map_err(|e| {
            bad(format!(
                "malformed XML at byte {}: {e}",
                reader.buffer_position()
            ))
        })?;
        let (e, empty) = match ev {
            Event::Eof => break,
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(e) => {
                if e.name().as_ref().eq_ignore_ascii_case(b"ColorMap") {
                    if let Some(m) = current.take() {
                        out.push(m.finish()?);
                    }
                }
                continue;
            }
            _ => continue,
        };
        let tag = e.name().as_ref().to_ascii_lowercase();
        match tag.as_slice() {
            b"colormap" => {
                if let Some(m) = current.take() {
                    out.push(m.finish()?);
                }
                let attrs = xml_attrs(&e)?;
                let get = |k: &str| {
                    attrs
                        .iter()
                        .find(|(a, _)| a.eq_ignore_ascii_case(k))
                        .map(|(_, v)| v.clone())
                };
                let name = get("name").unwrap_or_else(|| format!("preset {}", out.len()));
                let space = get("space").map_or(Ok(ColorSpace::Rgb), |s| ColorSpace::parse(&s))?;
                let m = XmlMap {
                    name,
                    space,
                    points: Vec::new(),
                    alphas: Vec::new(),
                    nan: None,
                };
                if empty {
                    out.push(m.finish()?);
                } else {
                    current = Some(m);
                }
            }
            b"point" | b"nan" => {
                let m = current
                    .as_mut()
                    .ok_or_else(|| bad("a Point or NaN element outside a ColorMap"))?;
                let attrs = xml_attrs(&e)?;
                let what = format!("colour map {:?}", m.name);
                let req = |k: &str| {
                    xml_number(&attrs, k, &what)?
                        .ok_or_else(|| bad(format!("{what}: a point lacks attribute {k}")))
                };
                let rgb = [req("r")?, req("g")?, req("b")?];
                if tag == b"nan" {
                    m.nan = Some(rgb);
                } else {
                    m.points.push((req("x")?, rgb));
                    m.alphas.push(xml_number(&attrs, "o", &what)?);
                }
            }
            _ => {}
        }
    }
    if let Some(m) = current.take() {
        return Err(bad(format!("colour map {:?} is not closed", m.name)));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixture(name: &str) -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../fixtures/render/presets")
            .join(name)
    }

    fn close<const N: usize>(a: [f64; N], b: [f64; N], tol: f64) -> bool {
        (0..N).all(|k| (a[k] - b[k]).abs() <= tol)
    }

    #[test]
    fn grey_ramp() {
        let p = read_presets(&fixture("grey_ramp.json")).expect("parses");
        assert_eq!(p.len(), 1);
        let g = &p[0];
        assert_eq!(g.name, "Grey Ramp");
        assert_eq!(g.color_space, ColorSpace::Rgb);
        assert_eq!(g.color.xs(), &[0.0, 1.0]);
        assert_eq!(g.color.eval(0.25), [0.25; 3]);
        assert!(g.opacity.is_none());
        assert!(!g.log_scale);
        assert_eq!(g.rgb().expect("rgb"), g.color);
    }

    #[test]
    fn multi_point_rgb_with_opacity() {
        let p = read_presets(&fixture("rgb_with_opacity.json")).expect("parses");
        let m = choose(&p, Some("MULTI rgb")).expect("by name, any case");
        assert_eq!(m.color.xs(), &[-1.0, 0.0, 0.5, 2.0]);
        assert_eq!(m.color.eval(-0.5), [0.5, 0.0, 0.5]);
        assert_eq!(m.nan_color, Some([1.0, 1.0, 0.0]));
        let o = m.opacity.as_ref().expect("opacity");
        // Plain linear points are kept exactly.
        assert_eq!(o.xs(), &[-1.0, 0.5, 2.0]);
        assert_eq!(o.eval(-0.25), [0.375]);
        // The second preset of the file, with midpoint and sharpness.
        let s = choose(&p, Some("Sharp Opacity")).expect("present");
        let pts = [[0.0, 0.0, 0.3, 0.5], [1.0, 1.0, 0.5, 0.0]];
        let o = s.opacity.as_ref().expect("opacity");
        let mut worst = 0.0f64;
        for j in 0..=5000 {
            let x = f64::from(j) / 5000.0;
            worst = worst.max((o.eval(x)[0] - piecewise_value(pts[0], pts[1], x)).abs());
        }
        assert!(worst <= 1e-3, "opacity bound {worst}");
        assert_eq!(choose(&p, None).expect("first").name, "Multi RGB");
        let err = choose(&p, Some("jet")).expect_err("absent").to_string();
        assert!(
            err.contains("Multi RGB") && err.contains("Sharp Opacity"),
            "{err}"
        );
    }

    #[test]
    fn hsv_preset() {
        let p = read_presets(&fixture("hsv_rainbow.json")).expect("parses");
        let h = &p[0];
        assert_eq!(h.color_space, ColorSpace::Hsv);
        let rgb = h.rgb().expect("rgb");
        // Blue (h = 2/3) to red (h = 0 ≡ 1): the short way passes magenta at the middle.
        assert!(
            close(rgb.eval(0.5), [1.0, 0.0, 1.0], 1e-3),
            "{:?}",
            rgb.eval(0.5)
        );
        for x in h.color.xs() {
            assert!(rgb.xs().contains(x));
        }
    }

    #[test]
    fn cool_to_warm_diverging() {
        let p = read_presets(&fixture("cool_to_warm.json")).expect("parses");
        let c = &p[0];
        assert_eq!(c.color_space, ColorSpace::Diverging);
        assert_eq!(c.color.xs(), &[0.0, 0.5, 1.0]);
        let rgb = c.rgb().expect("rgb");
        assert!(close(rgb.eval(0.5), [0.865; 3], 1e-9));
        assert!(close(
            rgb.eval(0.0),
            [0.23137254902, 0.298039215686, 0.752941176471],
            1e-9
        ));
        // Against Moreland's 8-bit table (its middle is 0.8667, not ParaView's 0.865).
        let text = std::fs::read_to_string(fixture("moreland_cool_warm_33.csv")).expect("csv");
        let mut worst = 0.0f64;
        for l in text.lines().filter(|l| !l.starts_with('#')) {
            let v: Vec<f64> = l.split(',').map(|s| s.trim().parse().expect("n")).collect();
            let got = rgb.eval(v[0] / 32.0);
            for k in 0..3 {
                worst = worst.max((got[k] - v[k + 1]).abs());
            }
        }
        assert!(
            worst < 0.02,
            "ParaView's cool to warm against Moreland's table: {worst}"
        );
    }

    #[test]
    fn legacy_xml() {
        let p = read_presets(&fixture("legacy.xml")).expect("parses");
        assert_eq!(p.len(), 2);
        assert_eq!(p[0].name, "Blue to Yellow");
        assert_eq!(p[0].color_space, ColorSpace::Lab);
        assert_eq!(p[0].nan_color, Some([1.0, 0.0, 0.0]));
        let o = p[0].opacity.as_ref().expect("o on every point");
        assert_eq!(o.eval(0.5), [0.5]);
        assert_eq!(p[1].color_space, ColorSpace::Rgb);
        assert!(p[1].opacity.is_none());
        assert_eq!(p[1].color.eval(5.0), [0.5, 0.5, 0.5]);
    }

    #[test]
    fn duplicate_abscissae_make_near_steps() {
        let p = parse_presets(
            r#"{"Name": "steps", "RGBPoints": [0, 0,0,0, 1, 0,0,0, 1, 1,1,1, 1, 0.5,0.5,0.5, 2, 1,1,1, 2, 0,0,0]}"#,
        )
        .expect("parses");
        let c = &p[0].color;
        assert_eq!(c.xs().len(), 5);
        assert_eq!(c.eval(0.999), [0.0; 3]);
        assert!(close(c.eval(1.0 + 3e-6), [0.5; 3], 1e-5));
        assert_eq!(c.xs()[2], 1.0 + 2e-6);
        assert_eq!(c.xs()[3], 2.0 - 2e-6);
        assert_eq!(c.eval(2.5), [0.0; 3]);
        let one = parse_presets(r#"{"RGBPoints": [3, 0,0,0, 3, 1,1,1]}"#).expect("parses");
        assert_eq!(one[0].color.xs(), &[3.0 - 3e-6, 3.0]);
        assert_eq!(one[0].name, "preset 0");
    }

    #[test]
    fn errors_are_reported() {
        for (text, want) in [
            ("[{\"Name\": \"x\", \"RGBPoints\": [0, 0, 0]", "malformed JSON"),
            ("[{\"Name\": \"x\", \"RGBPoints\": []}]", "multiple of 4"),
            ("[{\"Name\": \"x\"}]", "no RGBPoints"),
            ("[{\"Name\": \"x\", \"RGBPoints\": [1,0,0,0, 0,1,1,1]}]", "decrease"),
            ("[{\"Name\": \"x\", \"RGBPoints\": [0,0,0,\"a\"]}]", "not a number"),
            ("[{\"Name\": \"x\", \"RGBPoints\": [0,-1,0,0]}]", "negative"),
            ("[{\"Name\": \"x\", \"RGBPoints\": [0,0,0,0], \"ColorSpace\": \"XYZ\"}]", "colour space"),
            ("[{\"Name\": \"x\", \"RGBPoints\": [0,0,0,0], \"Points\": [0, 1, 0.5]}]", "multiple of 4"),
            ("[{\"Name\": \"x\", \"RGBPoints\": [0,0,0,0, 1,1e999,0,0]}]", "JSON"),
            ("[{\"IndexedColors\": [1, 0, 0]}]", "categorical"),
            ("[]", "no preset"),
            ("42", "array or object"),
            ("<ColorMaps><ColorMap name=\"a\"><Point x=\"nan\" r=\"0\" g=\"0\" b=\"0\"/></ColorMap></ColorMaps>", "non-finite"),
            ("<ColorMaps><ColorMap name=\"a\"><Point x=\"0\" r=\"0\" g=\"0\"/></ColorMap></ColorMaps>", "lacks attribute b"),
            ("<ColorMaps><ColorMap name=\"a\"></ColorMap></ColorMaps>", "no Point"),
            ("<ColorMaps><ColorMap name=\"a\"><Point x=\"0\" r=\"0\" g=\"0\" b=\"z\"/>", "not a number"),
            ("<ColorMaps><ColorMap name=\"a\"><Point x=\"0\" r=\"0\" g=\"0\" b=\"0\"/>", "not closed"),
            ("<ColorMaps><Point x=\"0\" r=\"0\" g=\"0\" b=\"0\"/></ColorMaps>", "outside"),
            ("<ColorMaps><ColorMap name=\"a></ColorMaps>", "XML"),
        ] {
            let err = parse_presets(text).expect_err(text).to_string();
            assert!(err.contains(want), "{text}: {err}");
        }
        let missing = read_presets(Path::new("/no/such/preset.json")).expect_err("missing");
        assert!(missing.to_string().contains("/no/such/preset.json"));
        assert!(opacity_pwl(&[[0.0, f64::NAN, 0.5, 0.0]]).is_err());
        assert!(opacity_pwl(&[]).is_err());
    }

    #[test]
    fn piecewise_value_special_cases() {
        let p = [0.0, 0.2, 0.5, 0.0];
        let q = [1.0, 0.8, 0.5, 0.0];
        assert!((piecewise_value(p, q, 0.25) - 0.35).abs() < 1e-15);
        // Midpoint 0.25: half way reached at s = 0.25.
        let pm = [0.0, 0.2, 0.25, 0.0];
        assert!((piecewise_value(pm, q, 0.25) - 0.5).abs() < 1e-15);
        let pw = opacity_pwl(&[pm, q]).expect("valid");
        assert_eq!(pw.xs(), &[0.0, 0.25, 1.0]);
        // Sharpness 1: flat ends, a steep S through the mean at the midpoint.
        let ps = [0.0, 0.2, 0.5, 1.0];
        assert!((piecewise_value(ps, q, 0.25) - 0.2).abs() < 1e-6);
        assert!((piecewise_value(ps, q, 0.5) - 0.5).abs() < 1e-12);
        assert!((piecewise_value(ps, q, 0.75) - 0.8).abs() < 1e-6);
        let st = opacity_pwl(&[ps, q]).expect("valid");
        for j in 0..=1000 {
            let s = f64::from(j) / 1000.0;
            assert!((st.eval(s)[0] - piecewise_value(ps, q, s)).abs() <= 1e-3);
        }
        // Sharpness in between: symmetric about the midpoint, ends kept, within range.
        let pc = [0.0, 0.2, 0.5, 0.6];
        assert!((piecewise_value(pc, q, 0.5) - 0.5).abs() < 1e-12);
        for j in 0..=100 {
            let s = f64::from(j) / 100.0;
            let v = piecewise_value(pc, q, s);
            assert!((0.2..=0.8).contains(&v));
            let mirror = piecewise_value(pc, q, 1.0 - s);
            assert!((v - 0.5 + (mirror - 0.5)).abs() < 1e-12);
        }
    }
}
