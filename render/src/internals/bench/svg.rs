//! `bench.svg`: a log–log scatter of error (RMSE) against seconds, written by hand.
//!
//! One panel per shape, one colour per setting family, one marker per mesh size; decade
//! ticks on both axes; a legend below. Every point is a `<path class="point">` with a
//! `<title>` naming it, so viewers show what a point is on hover.

use std::fmt::Write as _;

use super::{Family, Outcome, Report};

/// RMSE values below this are drawn at it (the reference's error is 0).
pub const ERROR_FLOOR: f64 = 1e-12;

/// Seconds below this are drawn at it.
pub const SECONDS_FLOOR: f64 = 1e-6;

/// One point of the scatter.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// Index into the panel names.
    pub panel: usize,
    /// Index into the series (colours).
    pub series: usize,
    /// Index into the marker names.
    pub marker: usize,
    /// Seconds (x).
    pub x: f64,
    /// Error (y).
    pub y: f64,
    /// The hover text.
    pub label: String,
}

/// What to draw.
#[derive(Clone, Debug, PartialEq)]
pub struct Scatter {
    /// The title above the panels.
    pub title: String,
    /// The x axis's label.
    pub x_label: String,
    /// The y axis's label.
    pub y_label: String,
    /// Panel titles.
    pub panels: Vec<String>,
    /// Series names (one colour each).
    pub series: Vec<String>,
    /// Marker names (one shape each).
    pub markers: Vec<String>,
    /// The points.
    pub points: Vec<Point>,
}

const COLORS: [&str; 12] = [
    "#000000", "#1f77b4", "#17becf", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b",
    "#e377c2", "#7f7f7f", "#bcbd22", "#393b79",
];

const PANEL_W: f64 = 330.0;
const PANEL_H: f64 = 270.0;
const LEFT: f64 = 70.0;
const GAP: f64 = 40.0;
const TOP: f64 = 50.0;
const BOTTOM: f64 = 50.0;
const LEGEND_ROW: f64 = 20.0;

/// Text with the five XML special characters escaped and control characters (not allowed
/// in XML 1.0) replaced by spaces.
#[must_use]
pub fn escape(s: &str) -> String {
    quick_xml::escape::escape(s.replace(char::is_control, " ")).into_owned()
}

/// The decades `[lo, hi]` (as exponents) covering positive `values`, at least one wide.
fn decades(values: impl Iterator<Item = f64>) -> (i32, i32) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && *v > 0.0) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0, 1);
    }
    let a = lo.log10().floor().clamp(-300.0, 300.0) as i32;
    let b = hi.log10().ceil().clamp(-300.0, 300.0) as i32;
    if b > a {
        (a, b)
    } else {
        (a, a + 1)
    }
}

/// A marker shape `k` centred at (x, y) as path data.
fn marker(k: usize, x: f64, y: f64) -> String {
    let r = 4.5;
    match k % 6 {
        0 => format!(
            "M{:.1},{y:.1}a{r},{r} 0 1,0 {:.1},0a{r},{r} 0 1,0 {:.1},0Z",
            x - r,
            2.0 * r,
            -2.0 * r
        ),
        1 => format!(
            "M{:.1},{:.1}h{:.1}v{:.1}h{:.1}Z",
            x - r,
            y - r,
            2.0 * r,
            2.0 * r,
            -2.0 * r
        ),
        2 => format!(
            "M{x:.1},{:.1}L{:.1},{:.1}L{:.1},{:.1}Z",
            y - r,
            x + r,
            y + r,
            x - r,
            y + r
        ),
        3 => format!(
            "M{x:.1},{:.1}L{:.1},{y:.1}L{x:.1},{:.1}L{:.1},{y:.1}Z",
            y - r,
            x + r,
            y + r,
            x - r
        ),
        4 => format!(
            "M{x:.1},{:.1}L{:.1},{:.1}L{:.1},{:.1}Z",
            y + r,
            x + r,
            y - r,
            x - r,
            y - r
        ),
        _ => format!(
            "M{:.1},{y:.1}h{:.1}M{x:.1},{:.1}v{:.1}",
            x - r,
            2.0 * r,
            y - r,
            2.0 * r
        ),
    }
}

/// `10^k` as tick text.
fn tick_label(k: i32) -> String {
    match k {
        0 => "1".into(),
        1 => "10".into(),
        _ => format!("1e{k}"),
    }
}

/// The SVG document of `s`.
#[must_use]
pub fn scatter(s: &Scatter) -> String {
    let panels = s.panels.len().max(1);
    let width = LEFT + panels as f64 * (PANEL_W + GAP);
    let legend_rows = 2.0 + (s.series.len().max(s.markers.len()) as f64 / 4.0).ceil();
    let height = TOP + PANEL_H + BOTTOM + legend_rows * LEGEND_ROW;
    let (x0, x1) = decades(s.points.iter().map(|p| p.x.max(SECONDS_FLOOR)));
    let (y0, y1) = decades(s.points.iter().map(|p| p.y.max(ERROR_FLOOR)));
    let px = |panel: usize, v: f64| {
        let t = (v.max(SECONDS_FLOOR).log10() - f64::from(x0)) / f64::from(x1 - x0);
        LEFT + panel as f64 * (PANEL_W + GAP) + t.clamp(0.0, 1.0) * PANEL_W
    };
    let py = |v: f64| {
        let t = (v.max(ERROR_FLOOR).log10() - f64::from(y0)) / f64::from(y1 - y0);
        TOP + (1.0 - t.clamp(0.0, 1.0)) * PANEL_H
    };
    let step = |a: i32, b: i32| ((b - a) / 8).max(1);
    let mut o = String::new();
    let _ = writeln!(
        o,
        r#"<?xml version="1.0" encoding="UTF-8"?>
<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.0} {height:.0}" font-family="sans-serif" font-size="11">
<rect width="100%" height="100%" fill="white"/>
<text x="{:.1}" y="20" font-size="14" text-anchor="middle">{}</text>"#,
        width / 2.0,
        escape(&s.title)
    );
    for (i, name) in s.panels.iter().enumerate() {
        let left = px(i, 10f64.powi(x0));
        let _ = writeln!(
            o,
            r#"<g class="panel"><rect x="{left:.1}" y="{TOP}" width="{PANEL_W}" height="{PANEL_H}" fill="none" stroke="black"/>
<text x="{:.1}" y="{:.1}" text-anchor="middle" font-size="12">{}</text>"#,
            left + PANEL_W / 2.0,
            TOP - 8.0,
            escape(name)
        );
        let mut k = x0;
        while k <= x1 {
            let x = px(i, 10f64.powi(k));
            let _ = writeln!(
                o,
                r##"<line x1="{x:.1}" y1="{TOP}" x2="{x:.1}" y2="{:.1}" stroke="#ddd"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
                TOP + PANEL_H,
                TOP + PANEL_H + 15.0,
                tick_label(k)
            );
            k += step(x0, x1);
        }
        let mut k = y0;
        while k <= y1 {
            let y = py(10f64.powi(k));
            let _ = writeln!(
                o,
                r##"<line x1="{left:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
                left + PANEL_W,
                left - 4.0,
                y + 4.0,
                tick_label(k)
            );
            k += step(y0, y1);
        }
        let _ = writeln!(
            o,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text></g>"#,
            left + PANEL_W / 2.0,
            TOP + PANEL_H + 32.0,
            escape(&s.x_label)
        );
    }
    let _ = writeln!(
        o,
        r#"<text transform="translate(16,{:.1}) rotate(-90)" text-anchor="middle">{}</text>"#,
        TOP + PANEL_H / 2.0,
        escape(&s.y_label)
    );
    for p in &s.points {
        let color = COLORS[p.series % COLORS.len()];
        let (fill, stroke) = if p.marker % 6 == 5 {
            ("none", color)
        } else {
            (color, "black")
        };
        let _ = writeln!(
            o,
            r#"<path class="point" d="{}" fill="{fill}" fill-opacity="0.8" stroke="{stroke}" stroke-width="0.6"><title>{}</title></path>"#,
            marker(p.marker, px(p.panel, p.x), py(p.y)),
            escape(&p.label)
        );
    }
    // Legend: colours, then markers.
    let mut y = TOP + PANEL_H + BOTTOM + 6.0;
    let mut x = LEFT;
    let _ = writeln!(o, r#"<g class="legend">"#);
    for (i, name) in s.series.iter().enumerate() {
        if x + 150.0 > width {
            x = LEFT;
            y += LEGEND_ROW;
        }
        let _ = writeln!(
            o,
            r#"<rect x="{x:.1}" y="{:.1}" width="10" height="10" fill="{}"/><text x="{:.1}" y="{y:.1}">{}</text>"#,
            y - 9.0,
            COLORS[i % COLORS.len()],
            x + 14.0,
            escape(name)
        );
        x += 150.0;
    }
    x = LEFT;
    y += LEGEND_ROW;
    for (i, name) in s.markers.iter().enumerate() {
        if x + 120.0 > width {
            x = LEFT;
            y += LEGEND_ROW;
        }
        let _ = writeln!(
            o,
            r#"<path d="{}" fill="{}" stroke="black" stroke-width="0.6"/><text x="{:.1}" y="{y:.1}">{}</text>"#,
            marker(i, x + 5.0, y - 4.0),
            if i % 6 == 5 { "none" } else { "#999" },
            x + 14.0,
            escape(name)
        );
        x += 120.0;
    }
    let _ = writeln!(o, "</g>\n</svg>");
    o
}

/// The scatter of a report: RMSE (floored at [`ERROR_FLOOR`]) against median seconds.
#[must_use]
pub fn scatter_of(report: &Report) -> Scatter {
    let mut panels: Vec<String> = Vec::new();
    let mut markers: Vec<String> = Vec::new();
    let mut points = Vec::new();
    for m in &report.meshes {
        let panel_name = m
            .info
            .shape
            .map_or_else(|| m.info.name.clone(), |s| s.name().to_string());
        let panel = index_of(&mut panels, panel_name);
        let marker = index_of(&mut markers, m.info.label.clone());
        for r in &m.rows {
            if let Outcome::Done(d) = &r.outcome {
                let family = r.setting.family();
                points.push(Point {
                    panel,
                    series: Family::ALL.iter().position(|&f| f == family).unwrap_or(0),
                    marker,
                    x: d.median_s,
                    y: d.error.rmse.max(ERROR_FLOOR),
                    label: format!(
                        "{} {}: {:.4} s, RMSE {:.2e}",
                        m.info.name,
                        r.setting.name(),
                        d.median_s,
                        d.error.rmse
                    ),
                });
            }
        }
    }
    Scatter {
        title: format!(
            "tetvis bench: error against time ({0}×{0} pixels; RMSE floored at 1e-12)",
            report.size
        ),
        x_label: "median seconds per frame".into(),
        y_label: "RMSE against the reference (premultiplied RGBA)".into(),
        panels,
        series: Family::ALL.iter().map(|f| f.name().to_string()).collect(),
        markers: markers.iter().map(|m| format!("{m} cells")).collect(),
        points,
    }
}

fn index_of(v: &mut Vec<String>, name: String) -> usize {
    match v.iter().position(|x| *x == name) {
        Some(i) => i,
        None => {
            v.push(name);
            v.len() - 1
        }
    }
}

/// `bench.svg` of a report.
#[must_use]
pub fn to_svg(report: &Report) -> String {
    scatter(&scatter_of(report))
}

#[cfg(test)]
mod tests {
    use super::*;
    use quick_xml::events::Event;

    /// Parses the document, checking it is well-formed; returns the number of points and
    /// their titles.
    fn parse(svg: &str) -> (usize, Vec<String>) {
        let mut r = quick_xml::Reader::from_str(svg);
        r.config_mut().check_end_names = true;
        let (mut points, mut titles, mut depth, mut in_title) = (0, Vec::new(), 0i32, false);
        loop {
            match r.read_event() {
                Ok(Event::Start(e)) => {
                    depth += 1;
                    let class = e
                        .try_get_attribute("class")
                        .ok()
                        .flatten()
                        .map(|a| a.value.into_owned());
                    if e.name().as_ref() == b"path" && class.as_deref() == Some(b"point") {
                        points += 1;
                    }
                    in_title = e.name().as_ref() == b"title";
                }
                Ok(Event::End(_)) => {
                    depth -= 1;
                    in_title = false;
                }
                Ok(Event::Text(t)) if in_title => {
                    titles.push(t.unescape().expect("text").into_owned());
                }
                Ok(Event::Eof) => break,
                Ok(_) => {}
                Err(e) => panic!("not well-formed: {e}"),
            }
        }
        assert_eq!(depth, 0, "unbalanced elements");
        (points, titles)
    }

    fn sample(n: usize) -> Scatter {
        Scatter {
            title: "t <&> \"q\"".into(),
            x_label: "s".into(),
            y_label: "e".into(),
            panels: vec!["ball".into(), "torus".into()],
            series: (0..7).map(|i| format!("family {i}")).collect(),
            markers: vec!["10k".into(), "100k".into(), "1m".into()],
            points: (0..n)
                .map(|i| Point {
                    panel: i % 2,
                    series: i % 7,
                    marker: i % 6,
                    x: 10f64.powf(-3.0 + i as f64 * 0.1),
                    y: if i == 0 {
                        0.0
                    } else {
                        10f64.powf(-9.0 + i as f64 * 0.2)
                    },
                    label: format!("point {i} & more"),
                })
                .collect(),
        }
    }

    #[test]
    fn the_svg_is_well_formed_and_has_every_point() {
        for n in [0, 1, 30] {
            let s = sample(n);
            let svg = scatter(&s);
            let (points, titles) = parse(&svg);
            assert_eq!(points, n);
            for i in 0..n {
                assert!(titles.contains(&format!("point {i} & more")), "{i}");
            }
            assert!(svg.contains("family 6"));
            assert!(svg.contains("1m"));
        }
    }

    #[test]
    fn points_land_inside_their_panel() {
        let s = sample(30);
        let svg = scatter(&s);
        // Every coordinate pair in a point's path lies within the panels' area (markers
        // of radius 4.5 around a point inside the frame).
        for line in svg.lines().filter(|l| l.contains("class=\"point\"")) {
            let d = line
                .split("d=\"")
                .nth(1)
                .and_then(|r| r.split('"').next())
                .expect("d");
            let first = d[1..].split(['a', 'h', 'L', 'v']).next().expect("move");
            let (x, y) = first.split_once(',').expect("pair");
            let (x, y): (f64, f64) = (x.parse().expect("x"), y.parse().expect("y"));
            assert!(
                (LEFT - 5.0..=LEFT + 2.0 * (PANEL_W + GAP)).contains(&x),
                "{line}"
            );
            assert!((TOP - 5.0..=TOP + PANEL_H + 5.0).contains(&y), "{line}");
        }
    }

    #[test]
    fn decades_cover_the_values() {
        assert_eq!(decades([0.02, 3.0].into_iter()), (-2, 1));
        assert_eq!(decades([1.0].into_iter()), (0, 1));
        assert_eq!(decades([f64::NAN, -1.0].into_iter()), (0, 1));
        assert_eq!(decades([1e-12, 1e-3].into_iter()), (-12, -3));
    }

    #[test]
    fn escaping_covers_the_specials() {
        assert_eq!(escape("a<b>&\"c'\n"), "a&lt;b&gt;&amp;&quot;c&apos; ");
    }
}
