use super::*;

/// Two tets sharing a face, with point fields `t` (scalar), `v` (vector), `c` (constant)
/// and cell fields `k` (scalar), `w` (vector).
fn mesh() -> TetMesh {
    let pts = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 1.0, 1.0],
    ];
    let mut m = TetMesh::new(pts, vec![[0, 1, 2, 3], [1, 2, 3, 4]]).expect("valid mesh");
    m.insert_point_field(Field::scalar("t", vec![0.0, 1.0, 2.0, 3.0, 4.0]).expect("f"))
        .expect("fits");
    m.insert_point_field(
        Field::new(
            "v",
            3,
            vec![
                3.0, 4.0, 0.0, 0.0, 0.0, 1.0, 1.0, 2.0, 2.0, 0.0, 0.0, 0.0, 6.0, 0.0, 8.0,
            ],
        )
        .expect("f"),
    )
    .expect("fits");
    m.insert_point_field(Field::scalar("c", vec![2.5; 5]).expect("f"))
        .expect("fits");
    m.insert_cell_field(Field::scalar("k", vec![-1.0, 3.0]).expect("f"))
        .expect("fits");
    m.insert_cell_field(Field::new("w", 3, vec![0.0, 3.0, 4.0, 1.0, 0.0, 0.0]).expect("f"))
        .expect("fits");
    m
}

fn grey() -> Preset {
    parse_presets(r#"{"Name": "g", "RGBPoints": [0,0,0,0, 1,1,1,1]}"#)
        .expect("parses")
        .remove(0)
}

#[test]
fn constant_mapping() {
    let m = mesh();
    let map = Mapping::constant("t", [1.0, 0.5, 0.0], 2.0).expect("valid");
    let r = map.resolve(&m).expect("resolves");
    assert!(r.same_scalar);
    assert_eq!(
        r.opacity,
        Scalar::Point(Cow::Borrowed(&[0.0, 1.0, 2.0, 3.0, 4.0][..]))
    );
    assert!(matches!(&r.opacity, Scalar::Point(Cow::Borrowed(_))));
    assert_eq!(r.material, map.material);
    for bad in [
        Mapping::constant("t", [-1.0, 0.0, 0.0], 1.0),
        Mapping::constant("t", [f64::NAN, 0.0, 0.0], 1.0),
        Mapping::constant("t", [1.0; 3], -1.0),
        Mapping::constant("t", [1.0; 3], f64::INFINITY),
        Mapping::constant("", [1.0; 3], 1.0),
    ] {
        assert!(matches!(bad, Err(RenderError::BadMapping(_))));
    }
    let mut with_color = map.clone();
    with_color.color_field = Some("k".into());
    assert!(with_color.resolve(&m).is_err());
}

#[test]
fn preset_mapping_rescales_to_the_data() {
    let m = mesh();
    let map = Mapping::from_preset("t", &grey(), 3.0, None, None).expect("valid");
    let r = map.resolve(&m).expect("resolves");
    assert!(r.same_scalar);
    assert_eq!(r.color.range(), [0.0, 4.0]);
    let Material::Transfer {
        color,
        opacity,
        absorb,
    } = &r.material
    else {
        panic!("a transfer material");
    };
    assert_eq!(*absorb, 3.0);
    assert_eq!(color.xs(), &[0.0, 4.0]);
    assert_eq!(color.eval(1.0), [0.25; 3]);
    // No opacity points: a ramp 0 → 1 over the preset's range, rescaled alike.
    assert_eq!(opacity.xs(), &[0.0, 4.0]);
    assert_eq!(opacity.eval(2.0), [0.5]);
    // Fixed keeps the abscissae.
    let mut fixed = map.clone();
    fixed.rescale = Rescale::Fixed;
    let Material::Transfer { color, .. } = fixed.resolve(&m).expect("ok").material else {
        panic!("a transfer material");
    };
    assert_eq!(color.xs(), &[0.0, 1.0]);
    assert!(Mapping::from_preset("t", &grey(), -1.0, None, None).is_err());
    let mut negative = map.clone();
    negative.material = Material::Transfer {
        color: Pwl::constant([0.5; 3]),
        opacity: Pwl::constant([-1.0]),
        absorb: 1.0,
    };
    assert!(negative.resolve(&m).is_err());
}

#[test]
fn colour_and_opacity_fields_point_cell_and_vector() {
    let m = mesh();
    let map = Mapping::from_preset("t", &grey(), 1.0, Some("k"), Some("v")).expect("valid");
    let r = map.resolve(&m).expect("resolves");
    assert!(!r.same_scalar);
    assert_eq!(r.color, Scalar::Cell(Cow::Borrowed(&[-1.0, 3.0][..])));
    // |v| per point, computed.
    assert!(matches!(&r.opacity, Scalar::Point(Cow::Owned(_))));
    assert_eq!(r.opacity.values(), &[5.0, 1.0, 3.0, 0.0, 10.0]);
    let Material::Transfer { color, opacity, .. } = &r.material else {
        panic!("a transfer material");
    };
    assert_eq!(color.xs(), &[-1.0, 3.0]);
    assert_eq!(opacity.xs(), &[0.0, 10.0]);
    // A cell vector field, and the same field for both.
    let both = Mapping::from_preset("w", &grey(), 1.0, None, None).expect("valid");
    let r = both.resolve(&m).expect("resolves");
    assert!(r.same_scalar);
    assert_eq!(r.color.values(), &[5.0, 1.0]);
    assert!(matches!(r.color, Scalar::Cell(_)));
    let named = Mapping::from_preset("t", &grey(), 1.0, Some("t"), Some("t")).expect("valid");
    assert!(named.resolve(&m).expect("resolves").same_scalar);
    // Association prefixes.
    let pre = Mapping::from_preset("cell:k", &grey(), 1.0, None, None).expect("valid");
    assert!(matches!(
        pre.resolve(&m).expect("ok").color,
        Scalar::Cell(_)
    ));
}

#[test]
fn missing_fields_are_named_with_those_that_exist() {
    let m = mesh();
    let map = Mapping::from_preset("t", &grey(), 1.0, Some("pressure"), None).expect("valid");
    let err = map.resolve(&m).expect_err("missing").to_string();
    for want in [
        "\"pressure\"",
        "point fields: t, v (vector), c",
        "cell fields: k, w (vector)",
    ] {
        assert!(err.contains(want), "{err}");
    }
    let err = Mapping::constant("rho", [1.0; 3], 1.0)
        .expect("valid")
        .resolve(&m)
        .expect_err("missing")
        .to_string();
    assert!(err.contains("rho"), "{err}");
}

#[test]
fn nan_values_are_refused() {
    let mut m = mesh();
    m.insert_point_field(Field::scalar("n", vec![0.0, f32::NAN, 1.0, 1.0, 1.0]).expect("f"))
        .expect("fits");
    m.insert_cell_field(Field::new("big", 3, vec![3e38, 3e38, 0.0, 0.0, 0.0, 0.0]).expect("f"))
        .expect("fits");
    let err = Mapping::constant("n", [1.0; 3], 1.0)
        .expect("valid")
        .resolve(&m)
        .expect_err("NaN")
        .to_string();
    assert!(err.contains("NaN") && err.contains("point 1"), "{err}");
    let err = Mapping::constant("big", [1.0; 3], 1.0)
        .expect("valid")
        .resolve(&m)
        .expect_err("overflow")
        .to_string();
    assert!(err.contains("non-finite"), "{err}");
    assert!(Scalar::Point(Cow::Owned(vec![f32::NAN])).range()[0].is_nan());
    assert_eq!(
        Scalar::Cell(Cow::Owned(vec![2.0, f32::INFINITY, -1.0])).range(),
        [-1.0, 2.0]
    );
}

#[test]
fn constant_fields_widen_upward() {
    let m = mesh();
    let map = Mapping::from_preset("c", &grey(), 1.0, None, None).expect("valid");
    let r = map.resolve(&m).expect("a constant field must not fail");
    let Material::Transfer { color, opacity, .. } = &r.material else {
        panic!("a transfer material");
    };
    assert_eq!(color.xs()[0], 2.5);
    assert!(color.xs()[1] > 2.5 && color.xs()[1] < 2.5 + 1e-5);
    assert_eq!(color.eval(2.5), [0.0; 3]);
    assert_eq!(opacity.eval(2.5), [0.0]);
}

/// Largest difference between tetvis's piecewise-linear functions and VTK 9.7's own
/// transfer functions sampled by `fixtures/render/presets/make_vtk_reference.py`.
#[test]
fn agrees_with_vtk() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../fixtures/render/presets/vtk_reference.json"
    );
    let text = std::fs::read_to_string(path).expect("fixture");
    let v: serde_json::Value = serde_json::from_str(&text).expect("json");
    let num = |x: &serde_json::Value| x.as_f64().expect("number");
    let rows = |x: &serde_json::Value| -> Vec<Vec<f64>> {
        x.as_array()
            .expect("array")
            .iter()
            .map(|r| r.as_array().expect("row").iter().map(num).collect())
            .collect()
    };
    for case in v["color"].as_array().expect("colour cases") {
        let space = ColorSpace::parse(case["space"].as_str().expect("space")).expect("known");
        let pts = rows(&case["points"]);
        let xs: Vec<f64> = pts.iter().map(|p| p[0]).collect();
        let cs: Vec<[f64; 3]> = pts.iter().map(|p| [p[1], p[2], p[3]]).collect();
        let wrap = case["wrap"].as_bool().expect("wrap");
        let pwl = colorspace::to_rgb_pwl(&xs, &cs, space, wrap).expect("valid");
        let pwl = if case["log"].as_bool().expect("log") {
            fit(&pwl, [xs[0], xs[xs.len() - 1]], Rescale::Fixed, true).expect("log")
        } else {
            pwl
        };
        let mut worst = 0.0f64;
        for s in rows(&case["samples"]) {
            if space == ColorSpace::Step && xs.iter().any(|&x| (s[0] - x).abs() < 1e-3) {
                continue; // the near-step ramps sit right after the control points
            }
            let got = pwl.eval(s[0]);
            for k in 0..3 {
                worst = worst.max((got[k] - s[k + 1]).abs());
            }
        }
        eprintln!(
            "{space:?} {} points wrap {wrap}: worst {worst:.2e}, {} pieces",
            xs.len(),
            pwl.xs().len() - 1
        );
        assert!(worst <= 1e-3, "{space:?} {pts:?}: {worst}");
    }
    for case in v["opacity"].as_array().expect("opacity cases") {
        let pts: Vec<[f64; 4]> = rows(&case["points"])
            .iter()
            .map(|p| [p[0], p[1], p[2], p[3]])
            .collect();
        let pwl = preset::opacity_pwl(&pts).expect("valid");
        let mut worst = 0.0f64;
        for s in rows(&case["samples"]) {
            worst = worst.max((pwl.eval(s[0])[0] - s[1]).abs());
        }
        eprintln!(
            "opacity {pts:?}: worst {worst:.2e}, {} pieces",
            pwl.xs().len() - 1
        );
        assert!(worst <= 1e-3, "{pts:?}: {worst}");
    }
}

#[test]
fn log_scale_is_linear_in_log10_within_the_bound() {
    let mut m = mesh();
    m.insert_point_field(Field::scalar("p", vec![0.01, 0.1, 1.0, 10.0, 100.0]).expect("f"))
        .expect("fits");
    let mut g = grey();
    g.log_scale = true;
    let map = Mapping::from_preset("p", &g, 1.0, None, None).expect("valid");
    let r = map.resolve(&m).expect("resolves");
    let Material::Transfer { color, .. } = &r.material else {
        panic!("a transfer material");
    };
    // The data are f32: 0.01 is 0.01 to 1e-9 only.
    assert!((color.xs()[0] - 0.01).abs() < 1e-9);
    assert!((color.xs()[color.xs().len() - 1] - 100.0).abs() < 1e-9);
    let mut worst = 0.0f64;
    for j in 0..=4000 {
        let l = -2.0 + 4.0 * f64::from(j) / 4000.0;
        let want = (l + 2.0) / 4.0;
        worst = worst.max((color.eval(10f64.powf(l))[0] - want).abs());
    }
    assert!(worst <= 0.5e-3, "log bound {worst}");
    assert!((color.eval(1.0)[0] - 0.5).abs() < 1e-7);
    // A range reaching 0 falls back to linear.
    let lin = Mapping::from_preset("t", &g, 1.0, None, None).expect("valid");
    let Material::Transfer { color, .. } = lin.resolve(&m).expect("ok").material else {
        panic!("a transfer material");
    };
    assert_eq!(color.xs(), &[0.0, 4.0]);
    // Fixed: abscissae stay, pieces become log-linear.
    let pts = parse_presets(r#"{"RGBPoints": [1,0,0,0, 1000,1,1,1], "UseLogScale": true}"#)
        .expect("parses");
    let mut fixed = Mapping::from_preset("p", &pts[0], 1.0, None, None).expect("valid");
    fixed.rescale = Rescale::Fixed;
    let Material::Transfer { color, .. } = fixed.resolve(&m).expect("ok").material else {
        panic!("a transfer material");
    };
    assert!((color.eval(10.0)[0] - 1.0 / 3.0).abs() < 0.5e-3);
    assert!((color.eval(100.0)[0] - 2.0 / 3.0).abs() < 0.5e-3);
}
