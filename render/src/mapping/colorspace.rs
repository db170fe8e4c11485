//! Colour spaces of ParaView presets, and their conversion to RGB piecewise-linear functions.
//!
//! The renderer integrates only piecewise-linear RGB exactly ([`crate::optics`]), so a preset
//! interpolated in another space is turned into an RGB [`Pwl`] whose control points include
//! the preset's own, with extra points inside each interval placed by bisection until the
//! RGB-linear pieces differ from the true colour-space interpolation by at most
//! [`COLOR_TOLERANCE`] in every channel ([`to_rgb_pwl`]).
//!
//! Conversions follow VTK's `vtkMath` conventions: sRGB primaries with the sRGB transfer
//! curve, XYZ with the D65 white (0.9505, 1.0, 1.089), CIE L\*a\*b\*; HSV with hue in [0, 1].
//! "Diverging" is Moreland's Msh interpolation (Moreland, *Diverging Color Maps for
//! Scientific Visualization*, ISVC 2009): two saturated end colours whose hues differ by more
//! than 60° pass through an unsaturated white of magnitude max(M₀, M₁, 88) at the middle, and
//! an unsaturated end takes a hue spun from the saturated end. Out-of-gamut Lab and Msh
//! results are clipped as VTK clips them ([`gamut_clip`]); every interpolated colour is then
//! clamped to [0, 1] per channel. Checked against VTK 9.7's `vtkColorTransferFunction`
//! (fixture `presets/vtk_reference.json`): differences ≤ 5e-4 (the rest of the 1e-3 budget is
//! the RGB approximation; VTK prints its XYZ-to-RGB matrix to 4 digits, tetvis uses the exact
//! inverse of the forward matrix so that control-point colours come back exactly).

use crate::tf::Pwl;
use crate::RenderError;

/// The interpolation space of a preset's colour points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColorSpace {
    /// Linear in RGB: kept exactly.
    Rgb,
    /// Linear in HSV (hue the short way round when the preset's `HSVWrap` is on).
    Hsv,
    /// Linear in CIE L\*a\*b\* (also used for ParaView's "Lab/CIEDE2000", which VTK
    /// interpolates along a CIEDE2000 path; tetvis uses plain Lab there).
    Lab,
    /// Moreland's diverging Msh interpolation.
    Diverging,
    /// Piecewise constant: above a control point and up to the next one the colour is the
    /// next one's (VTK's step colour space).
    Step,
}

impl ColorSpace {
    /// Parses ParaView's `ColorSpace` string (case-insensitive).
    ///
    /// # Errors
    /// [`RenderError::BadTransferFunction`] naming the supported spaces.
    pub fn parse(s: &str) -> Result<Self, RenderError> {
        match s.to_ascii_lowercase().as_str() {
            "rgb" => Ok(Self::Rgb),
            "hsv" => Ok(Self::Hsv),
            "lab" | "cielab" | "lab/ciede2000" => Ok(Self::Lab),
            "diverging" => Ok(Self::Diverging),
            "step" => Ok(Self::Step),
            _ => Err(RenderError::BadTransferFunction(format!(
                "unknown colour space {s:?} (supported: RGB, HSV, Lab, Lab/CIEDE2000, Diverging, Step)"
            ))),
        }
    }
}

/// The largest difference, per channel, between the RGB [`Pwl`] made by [`to_rgb_pwl`] and
/// the true colour-space interpolation it stands for.
pub const COLOR_TOLERANCE: f64 = 1e-3;

/// The target of one bisection stage (0.45·[`COLOR_TOLERANCE`]): the checks at 7 points per
/// piece can miss a little (measured up to 5% over on random colours), and a log-scale map
/// stacks two stages, so two stages stay within [`COLOR_TOLERANCE`].
pub const STAGE_TOLERANCE: f64 = 0.45 * COLOR_TOLERANCE;

/// The deepest bisection of one interval (at most 2^14 pieces per preset interval).
pub(crate) const MAX_DEPTH: u32 = 14;

/// The most points [`refine`] lets a function reach (2^20): past it, pieces are accepted
/// as they are (with a warning), so no input makes memory grow without bound.
pub(crate) const MAX_POINTS: usize = 1 << 20;

/// The width of the ramp standing for a step, as a fraction of its interval.
pub const STEP_WIDTH: f64 = 1e-6;

/// HSV (all in [0, 1]) of an RGB colour.
#[must_use]
pub fn rgb_to_hsv([r, g, b]: [f64; 3]) -> [f64; 3] {
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let d = max - min;
    let v = max;
    let s = if max > 0.0 { d / max } else { 0.0 };
    if d <= 0.0 {
        return [0.0, s, v];
    }
    let h = if r == max {
        (g - b) / d / 6.0
    } else if g == max {
        (2.0 + (b - r) / d) / 6.0
    } else {
        (4.0 + (r - g) / d) / 6.0
    };
    [if h < 0.0 { h + 1.0 } else { h }, s, v]
}

/// RGB of an HSV colour (hue taken modulo 1).
#[must_use]
pub fn hsv_to_rgb([h, s, v]: [f64; 3]) -> [f64; 3] {
    let h6 = h.rem_euclid(1.0) * 6.0;
    let sector = h6.floor();
    let f = h6 - sector;
    let (p, q, t) = (v * (1.0 - s), v * (1.0 - s * f), v * (1.0 - s * (1.0 - f)));
    match sector as i32 {
        0 => [v, t, p],
        1 => [q, v, p],
        2 => [p, v, t],
        3 => [p, q, v],
        4 => [t, p, v],
        _ => [v, p, q],
    }
}

const WHITE: [f64; 3] = [0.9505, 1.0, 1.089];

/// CIE L\*a\*b\* of an sRGB colour.
#[must_use]
pub fn rgb_to_lab(rgb: [f64; 3]) -> [f64; 3] {
    let lin = rgb.map(|c| {
        if c > 0.04045 {
            ((c + 0.055) / 1.055).powf(2.4)
        } else {
            c / 12.92
        }
    });
    let [r, g, b] = lin;
    let xyz = [
        0.4124 * r + 0.3576 * g + 0.1805 * b,
        0.2126 * r + 0.7152 * g + 0.0722 * b,
        0.0193 * r + 0.1192 * g + 0.9505 * b,
    ];
    let f = |t: f64| {
        if t > 0.008856 {
            t.cbrt()
        } else {
            7.787 * t + 16.0 / 116.0
        }
    };
    let [fx, fy, fz] = [0, 1, 2].map(|k| f(xyz[k] / WHITE[k]));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

/// sRGB of a CIE L\*a\*b\* colour (not clamped).
#[must_use]
pub fn lab_to_rgb([l, a, b]: [f64; 3]) -> [f64; 3] {
    let fy = (l + 16.0) / 116.0;
    let fx = a / 500.0 + fy;
    let fz = fy - b / 200.0;
    let inv = |f: f64| {
        let f3 = f * f * f;
        if f3 > 0.008856 {
            f3
        } else {
            (f - 16.0 / 116.0) / 7.787
        }
    };
    let [x, y, z] = [inv(fx) * WHITE[0], inv(fy) * WHITE[1], inv(fz) * WHITE[2]];
    // The exact inverse of the forward matrix (VTK prints it rounded to 4 digits), so that
    // colours survive the round trip to rounding error.
    let lin = [
        3.240_625_477_320_053 * x - 1.537_207_972_210_318_7 * y - 0.498_628_598_698_247_9 * z,
        -0.968_930_714_729_319_4 * x + 1.875_756_060_885_241 * y + 0.041_517_523_842_953_94 * z,
        0.055_710_120_445_510_61 * x - 0.204_021_050_598_486_7 * y + 1.056_995_942_254_388_2 * z,
    ];
    lin.map(|c| {
        if c > 0.003_130_8 {
            1.055 * c.powf(1.0 / 2.4) - 0.055
        } else {
            12.92 * c
        }
    })
}

/// Moreland's Msh (magnitude, saturation angle, hue angle) of an sRGB colour.
#[must_use]
pub fn rgb_to_msh(rgb: [f64; 3]) -> [f64; 3] {
    let [l, a, b] = rgb_to_lab(rgb);
    let m = (l * l + a * a + b * b).sqrt();
    let s = if m > 0.001 {
        (l / m).clamp(-1.0, 1.0).acos()
    } else {
        0.0
    };
    let h = if s > 0.001 { b.atan2(a) } else { 0.0 };
    [m, s, h]
}

/// sRGB (not clamped) of an Msh colour.
#[must_use]
pub fn msh_to_rgb([m, s, h]: [f64; 3]) -> [f64; 3] {
    lab_to_rgb([m * s.cos(), m * s.sin() * h.cos(), m * s.sin() * h.sin()])
}

/// VTK's clip of an out-of-gamut sRGB colour (after `vtkMath::XYZToRGB`): divided by its
/// largest channel when that exceeds 1, then negative channels set to 0.
#[must_use]
pub fn gamut_clip(c: [f64; 3]) -> [f64; 3] {
    let max = c[0].max(c[1]).max(c[2]);
    let c = if max > 1.0 { c.map(|v| v / max) } else { c };
    c.map(|v| v.max(0.0))
}

/// The hue an unsaturated colour of magnitude `m_unsat` takes next to the saturated `msh`.
fn adjust_hue([m, s, h]: [f64; 3], m_unsat: f64) -> f64 {
    if m >= m_unsat || m <= 0.0 || s.sin() == 0.0 {
        return h;
    }
    let spin = s * (m_unsat * m_unsat - m * m).sqrt() / (m * s.sin());
    if h > -std::f64::consts::FRAC_PI_3 {
        h + spin
    } else {
        h - spin
    }
}

/// The angle between two hues, in [0, π].
fn hue_distance(a: f64, b: f64) -> f64 {
    let d = (a - b).abs().rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

fn lerp3(a: [f64; 3], b: [f64; 3], t: f64) -> [f64; 3] {
    std::array::from_fn(|k| a[k] + t * (b[k] - a[k]))
}

/// The colour at fraction `t` ∈ [0, 1] between `c0` and `c1` in `space`, clamped to [0, 1]
/// per channel. `hsv_wrap` makes HSV hues go the short way round.
#[must_use]
pub fn interpolate(
    space: ColorSpace,
    c0: [f64; 3],
    c1: [f64; 3],
    t: f64,
    hsv_wrap: bool,
) -> [f64; 3] {
    let c = match space {
        ColorSpace::Rgb => lerp3(c0, c1, t),
        ColorSpace::Step => {
            if t > 0.0 {
                c1
            } else {
                c0
            }
        }
        ColorSpace::Hsv => {
            let (mut h0, mut h1) = (rgb_to_hsv(c0), rgb_to_hsv(c1));
            if hsv_wrap && (h0[0] - h1[0]).abs() > 0.5 {
                if h0[0] > h1[0] {
                    h0[0] -= 1.0;
                } else {
                    h1[0] -= 1.0;
                }
            }
            hsv_to_rgb(lerp3(h0, h1, t))
        }
        ColorSpace::Lab => gamut_clip(lab_to_rgb(lerp3(rgb_to_lab(c0), rgb_to_lab(c1), t))),
        ColorSpace::Diverging => {
            let (mut m0, mut m1) = (rgb_to_msh(c0), rgb_to_msh(c1));
            let mut t = t;
            if m0[1] > 0.05
                && m1[1] > 0.05
                && hue_distance(m0[2], m1[2]) > std::f64::consts::FRAC_PI_3
            {
                let mid = [m0[0].max(m1[0]).max(88.0), 0.0, 0.0];
                if t < 0.5 {
                    m1 = mid;
                    t *= 2.0;
                } else {
                    m0 = mid;
                    t = 2.0 * t - 1.0;
                }
            }
            if m0[1] < 0.05 && m1[1] > 0.05 {
                m0[2] = adjust_hue(m1, m0[0]);
            } else if m1[1] < 0.05 && m0[1] > 0.05 {
                m1[2] = adjust_hue(m0, m1[0]);
            }
            gamut_clip(msh_to_rgb(lerp3(m0, m1, t)))
        }
    };
    c.map(|v| if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) })
}

/// Appends to `out` the points strictly inside `[x0, x1]` that make the linear pieces
/// between them and the two ends follow `f` within `tol` in every component, checked at 7
/// points inside each piece; bisection to depth [`MAX_DEPTH`] at most. `f(x0)` and `f(x1)`
/// are `y0` and `y1`. Returns whether the depth cap (or the [`MAX_POINTS`] budget of `out`)
/// was reached somewhere.
pub(crate) fn refine<const N: usize>(
    (x0, y0): (f64, [f64; N]),
    (x1, y1): (f64, [f64; N]),
    f: &dyn Fn(f64) -> [f64; N],
    tol: f64,
    out: &mut Vec<(f64, [f64; N])>,
) -> bool {
    // An explicit stack of pieces, right piece pushed first so that points come out in order.
    let mut stack = vec![((x0, y0), (x1, y1), 0u32)];
    let mut capped = false;
    while let Some(((a, ya), (b, yb), depth)) = stack.pop() {
        let good = (1..8).all(|k| {
            let w = f64::from(k) / 8.0;
            let x = a + w * (b - a);
            let y = f(x);
            (0..N).all(|c| (ya[c] + w * (yb[c] - ya[c]) - y[c]).abs() <= tol)
        });
        let m = 0.5 * (a + b);
        if good || m <= a || m >= b {
            if b < x1 {
                out.push((b, yb));
            }
            continue;
        }
        if depth >= MAX_DEPTH || out.len() >= MAX_POINTS {
            capped = true;
            if b < x1 {
                out.push((b, yb));
            }
            continue;
        }
        let ym = f(m);
        stack.push(((m, ym), (b, yb), depth + 1));
        stack.push(((a, ya), (m, ym), depth + 1));
    }
    capped
}

/// The RGB piecewise-linear function standing for the colour points `(xs, colors)`
/// interpolated in `space` (`xs` strictly increasing, colours in [0, 1]).
///
/// - [`ColorSpace::Rgb`]: the points themselves, exactly.
/// - [`ColorSpace::Hsv`], [`ColorSpace::Lab`], [`ColorSpace::Diverging`]: the points plus
///   bisection points inside each interval, within [`COLOR_TOLERANCE`] of the true
///   interpolation in every channel (a cap of 2^14 pieces per interval; reaching it is
///   logged as a warning).
/// - [`ColorSpace::Step`]: after each control point but the last, a ramp of
///   [`STEP_WIDTH`] of the interval up to the next point's colour, then that colour.
///
/// # Errors
/// [`RenderError::BadTransferFunction`] as [`Pwl::new`].
pub fn to_rgb_pwl(
    xs: &[f64],
    colors: &[[f64; 3]],
    space: ColorSpace,
    hsv_wrap: bool,
) -> Result<Pwl<3>, RenderError> {
    if space == ColorSpace::Rgb || xs.len() < 2 || xs.len() != colors.len() {
        return Pwl::new(xs.to_vec(), colors.to_vec());
    }
    let mut pts: Vec<(f64, [f64; 3])> = Vec::with_capacity(xs.len() * 4);
    let mut capped = false;
    let mut end = colors[colors.len() - 1];
    for k in 0..xs.len() - 1 {
        let (x0, x1, c0, c1) = (xs[k], xs[k + 1], colors[k], colors[k + 1]);
        pts.push((x0, c0));
        if space == ColorSpace::Step {
            let xs = x0 + STEP_WIDTH * (x1 - x0);
            if xs > x0 && xs < x1 && c0 != c1 {
                pts.push((xs, c1));
            }
            continue;
        }
        let f = |x: f64| interpolate(space, c0, c1, (x - x0) / (x1 - x0), hsv_wrap);
        // The end values themselves, as interpolated (clamped), so the pieces meet them.
        let (y0, y1) = (f(x0), f(x1));
        if let Some(last) = pts.last_mut() {
            last.1 = y0;
        }
        capped |= refine((x0, y0), (x1, y1), &f, STAGE_TOLERANCE, &mut pts);
        // The next interval starts at x1 with its own value (equal up to rounding).
        end = y1;
    }
    pts.push((xs[xs.len() - 1], end));
    if capped {
        log::warn!(
            "a {space:?} colour map reached the subdivision cap (2^{MAX_DEPTH} pieces per interval or {MAX_POINTS} points); \
             its RGB approximation may differ by more than {COLOR_TOLERANCE}"
        );
    }
    let (xs, ys) = pts.into_iter().unzip();
    Pwl::new(xs, ys)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hsv_round_trips_and_known_values() {
        assert_eq!(rgb_to_hsv([1.0, 0.0, 0.0]), [0.0, 1.0, 1.0]);
        assert!((rgb_to_hsv([0.0, 1.0, 0.0])[0] - 1.0 / 3.0).abs() < 1e-15);
        assert!((rgb_to_hsv([0.0, 0.0, 1.0])[0] - 2.0 / 3.0).abs() < 1e-15);
        assert_eq!(rgb_to_hsv([0.5, 0.5, 0.5]), [0.0, 0.0, 0.5]);
        for c in [
            [0.2, 0.7, 0.1],
            [0.9, 0.1, 0.6],
            [0.3, 0.3, 0.8],
            [1.0, 1.0, 0.0],
        ] {
            let back = hsv_to_rgb(rgb_to_hsv(c));
            for k in 0..3 {
                assert!((back[k] - c[k]).abs() < 1e-14, "{c:?} → {back:?}");
            }
        }
    }

    #[test]
    fn lab_known_values_and_round_trip() {
        // White is L = 100, a = b = 0 (to the rounding of the published matrix).
        let w = rgb_to_lab([1.0, 1.0, 1.0]);
        assert!(
            (w[0] - 100.0).abs() < 0.01 && w[1].abs() < 0.1 && w[2].abs() < 0.1,
            "{w:?}"
        );
        // sRGB red is about (53.24, 80.09, 67.20).
        let r = rgb_to_lab([1.0, 0.0, 0.0]);
        assert!(
            (r[0] - 53.24).abs() < 0.05 && (r[1] - 80.09).abs() < 0.2 && (r[2] - 67.20).abs() < 0.2,
            "{r:?}"
        );
        for c in [
            [0.2, 0.7, 0.1],
            [0.9, 0.1, 0.6],
            [0.02, 0.03, 0.01],
            [0.865, 0.865, 0.865],
        ] {
            let back = lab_to_rgb(rgb_to_lab(c));
            let m = msh_to_rgb(rgb_to_msh(c));
            for k in 0..3 {
                assert!((back[k] - c[k]).abs() < 1e-9, "{c:?} → {back:?}");
                assert!((m[k] - back[k]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn hsv_wrap_goes_the_short_way() {
        // Red (h = 0) to magenta (h = 5/6): the short way passes h = 11/12, not green.
        let mid = interpolate(ColorSpace::Hsv, [1.0, 0.0, 0.0], [1.0, 0.0, 1.0], 0.5, true);
        assert_eq!(mid, hsv_to_rgb([11.0 / 12.0, 1.0, 1.0]));
        let long = interpolate(
            ColorSpace::Hsv,
            [1.0, 0.0, 0.0],
            [1.0, 0.0, 1.0],
            0.5,
            false,
        );
        assert_eq!(long, hsv_to_rgb([5.0 / 12.0, 1.0, 1.0]));
    }

    /// Moreland's published 33-entry cool-to-warm table (8-bit), endpoints (59, 76, 192)
    /// and (180, 4, 38).
    fn moreland_table() -> Vec<[f64; 3]> {
        let text = include_str!("../../../fixtures/render/presets/moreland_cool_warm_33.csv");
        text.lines()
            .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
            .map(|l| {
                let v: Vec<f64> = l
                    .split(',')
                    .map(|s| s.trim().parse().expect("number"))
                    .collect();
                [v[1], v[2], v[3]]
            })
            .collect()
    }

    #[test]
    fn diverging_matches_morelands_table() {
        let table = moreland_table();
        assert_eq!(table.len(), 33);
        let (c0, c1) = (table[0], table[32]);
        let mut worst = 0.0f64;
        for (k, want) in table.iter().enumerate() {
            let t = k as f64 / 32.0;
            let got = interpolate(ColorSpace::Diverging, c0, c1, t, true);
            for c in 0..3 {
                worst = worst.max((got[c] - want[c]).abs());
            }
        }
        // 8-bit rounding of the table (0.5/255) and small differences of constants.
        assert!(worst < 1.5 / 255.0, "worst {worst}");
    }

    fn worst_error(pwl: &Pwl<3>, xs: &[f64], cs: &[[f64; 3]], space: ColorSpace) -> f64 {
        let mut worst = 0.0f64;
        for k in 0..xs.len() - 1 {
            for j in 0..=2000 {
                let t = f64::from(j) / 2000.0;
                let x = xs[k] + t * (xs[k + 1] - xs[k]);
                let want = interpolate(space, cs[k], cs[k + 1], t, true);
                let got = pwl.eval(x);
                for c in 0..3 {
                    worst = worst.max((got[c] - want[c]).abs());
                }
            }
        }
        worst
    }

    #[test]
    fn subdivision_stays_within_the_bound_and_keeps_the_points() {
        let xs = [0.0, 0.3, 1.0, 4.0];
        let cs = [
            [0.0, 0.0, 1.0],
            [0.9, 0.9, 0.9],
            [1.0, 0.0, 0.0],
            [0.1, 0.8, 0.2],
        ];
        for space in [ColorSpace::Hsv, ColorSpace::Lab, ColorSpace::Diverging] {
            let pwl = to_rgb_pwl(&xs, &cs, space, true).expect("valid");
            for x in xs {
                assert!(pwl.xs().contains(&x), "{space:?} keeps {x}");
            }
            let worst = worst_error(&pwl, &xs, &cs, space);
            assert!(worst <= COLOR_TOLERANCE, "{space:?}: {worst}");
            assert!(pwl.xs().len() < 400, "{space:?}: {} points", pwl.xs().len());
        }
        let rgb = to_rgb_pwl(&xs, &cs, ColorSpace::Rgb, true).expect("valid");
        assert_eq!((rgb.xs(), rgb.ys()), (&xs[..], &cs[..]));
    }

    #[test]
    fn the_bound_holds_for_random_colours() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut unit = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut worst = [0.0f64; 3];
        for case in 0..90 {
            let space = [ColorSpace::Hsv, ColorSpace::Lab, ColorSpace::Diverging][case % 3];
            let cs = [[unit(), unit(), unit()], [unit(), unit(), unit()]];
            let xs = [0.0, 0.5 + unit()];
            let pwl = to_rgb_pwl(&xs, &cs, space, case % 2 == 0).expect("valid");
            for j in 0..=1500 {
                let t = f64::from(j) / 1500.0;
                let want = interpolate(space, cs[0], cs[1], t, case % 2 == 0);
                let got = pwl.eval(xs[0] + t * (xs[1] - xs[0]));
                for c in 0..3 {
                    worst[case % 3] = worst[case % 3].max((got[c] - want[c]).abs());
                }
            }
        }
        assert!(worst.iter().all(|&w| w <= COLOR_TOLERANCE), "{worst:?}");
    }

    #[test]
    fn step_is_a_near_step() {
        let xs = [0.0, 1.0, 2.0];
        let cs = [[0.0; 3], [1.0; 3], [0.5; 3]];
        let pwl = to_rgb_pwl(&xs, &cs, ColorSpace::Step, true).expect("valid");
        assert_eq!(pwl.eval(0.0), [0.0; 3]);
        assert_eq!(pwl.eval(0.01), [1.0; 3]);
        assert_eq!(pwl.eval(1.0), [1.0; 3]);
        assert_eq!(pwl.eval(1.5), [0.5; 3]);
        assert_eq!(pwl.eval(3.0), [0.5; 3]);
        assert_eq!(pwl.xs().len(), 5);
    }

    #[test]
    fn refine_caps_its_depth() {
        // A discontinuous function cannot be followed: the cap stops the bisection.
        let f = |x: f64| [if x < 0.3 { 0.0 } else { 1.0 }];
        let mut out = Vec::new();
        assert!(refine((0.0, [0.0]), (1.0, [1.0]), &f, 1e-3, &mut out));
        assert!(out.len() <= 1 << MAX_DEPTH);
        assert!(out.windows(2).all(|w| w[0].0 < w[1].0));
    }
}
