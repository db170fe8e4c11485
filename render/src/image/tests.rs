use super::*;

fn sample() -> Image {
    let mut im = Image::new(3, 2).expect("valid size");
    for (k, p) in im.pixels_mut().iter_mut().enumerate() {
        let t = k as f32 / 5.0;
        *p = [0.1 * t, 0.2 + 0.1 * t, 0.9 - 0.3 * t, 0.25 * t];
    }
    im
}

fn decode_png(path: &Path) -> (png::OutputInfo, Vec<u8>) {
    let file = std::fs::File::open(path).expect("png exists");
    let dec = png::Decoder::new(std::io::BufReader::new(file));
    let mut reader = dec.read_info().expect("png header");
    let mut buf = vec![0; reader.output_buffer_size().expect("size")];
    let info = reader.next_frame(&mut buf).expect("png frame");
    buf.truncate(info.buffer_size());
    (info, buf)
}

#[test]
fn sizes_are_checked() {
    assert!(Image::new(0, 5).is_err());
    assert!(Image::new(5, 0).is_err());
    assert!(Image::new(u32::MAX, u32::MAX).is_err());
    assert!(Image::new(1 << 14, (1 << 14) + 1).is_err());
    assert!(Image::from_pixels(2, 2, vec![[0.0; 4]; 3]).is_err());
    let im = Image::new(4, 3).expect("valid");
    assert_eq!((im.width(), im.height(), im.pixels().len()), (4, 3, 12));
    assert_eq!(im.get(3, 2), [0.0; 4]);
    assert_eq!(im.get(4, 0), [0.0; 4]);
}

#[test]
fn get_is_column_then_row() {
    let mut im = Image::new(3, 2).expect("valid");
    im.pixels_mut()[3 + 2] = [1.0, 2.0, 3.0, 0.5];
    assert_eq!(im.get(2, 1), [1.0, 2.0, 3.0, 0.5]);
}

#[test]
fn compositing_adds_the_transmitted_background() {
    let im = Image::from_pixels(1, 1, vec![[0.25, 0.5, 0.0, 0.75]]).expect("valid");
    let c = im.composited([1.0, 0.5, 0.2]);
    // I = E + (1 − a)·bg with T = 0.25.
    assert_eq!(c[0], [0.5, 0.625, 0.05, 0.75]);
}

#[test]
fn png_round_trip_linear_clamps_and_rounds() {
    let px = vec![
        [0.5, 0.0, 1.0, 1.0],      // opaque: bytes of E
        [2.0, -1.0, 0.2, 1.0],     // clamped
        [0.0, 0.0, 0.0, 0.0],      // transparent: the background
        [f32::NAN, 0.1, 0.1, 1.0], // NaN → 0
    ];
    let im = Image::from_pixels(2, 2, px).expect("valid");
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("a.PNG");
    im.write(&path, [0.2, 0.4, 0.6], None).expect("written");
    let (info, bytes) = decode_png(&path);
    assert_eq!((info.width, info.height), (2, 2));
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    assert_eq!(
        bytes,
        vec![128, 0, 255, 255, 0, 51, 51, 102, 153, 0, 26, 26]
    );
    assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 1);
}

#[test]
fn png_exposure_uses_the_srgb_curve() {
    // Known sRGB encodings: 0.18 → 0.4614 (118), 0.5 → 0.7354 (188), 0.001 → 0.01292 (3).
    assert!((srgb_encode(0.18) - 0.461_356_129_4).abs() < 1e-9);
    assert!((srgb_encode(0.5) - 0.735_356_983_1).abs() < 1e-9);
    assert!((srgb_encode(0.001) - 0.012_92).abs() < 1e-15);
    assert!((srgb_encode(1.0) - 1.0).abs() < 1e-15);
    // The two branches meet at the knee.
    let k = 0.003_130_8;
    assert!((12.92 * k - (1.055 * f64::powf(k, 1.0 / 2.4) - 0.055)).abs() < 1e-7);
    let im = Image::from_pixels(
        4,
        1,
        vec![
            [0.09, 0.25, 0.0005, 1.0], // ×2 (ev = 1): 0.18, 0.5, 0.001
            [0.6, 1.0, 0.0, 1.0],      // ×2: clamped to 1
            [0.0; 4],
            [0.0, 0.0, 0.0, 1.0],
        ],
    )
    .expect("valid");
    let b = im.png_bytes([0.0; 3], Some(1.0)).expect("finite");
    assert_eq!(&b[..6], &[118, 188, 3, 255, 255, 0]);
    assert!(im.png_bytes([0.0; 3], Some(f64::NAN)).is_err());
    assert!(im.png_bytes([0.0; 3], Some(f64::INFINITY)).is_err());
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("e.png");
    im.write_png(&path, [0.0; 3], Some(1.0)).expect("written");
    assert_eq!(decode_png(&path).1, b);
}

#[test]
fn exr_round_trip_is_bit_exact() {
    let mut im = sample();
    im.pixels_mut()[1] = [f32::MIN_POSITIVE, -0.0, 1e30, 1.0];
    im.pixels_mut()[2] = [f32::MAX, 1e-40, 3.0, 0.0];
    let bg = [0.0, 0.0, 0.0];
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("x.exr");
    im.write(&path, bg, None).expect("written");
    let (w, h, rgba) = Image::read_exr(&path).expect("read back");
    assert_eq!((w, h), (3, 2));
    let want = im.composited(bg);
    for (p, q) in rgba.iter().zip(&want) {
        assert_eq!(p.map(f32::to_bits), q.map(f32::to_bits));
    }
    // With a background: R,G,B = E + T·bg and A = a.
    im.write_exr(&path, [0.5, 0.25, 1.0]).expect("rewritten");
    let (_, _, rgba) = Image::read_exr(&path).expect("read back");
    assert_eq!(rgba, im.composited([0.5, 0.25, 1.0]));
}

#[test]
fn exr_header_bytes_follow_the_format() {
    let im =
        Image::from_pixels(2, 1, vec![[1.0, 2.0, 3.0, 0.5], [4.0, 5.0, 6.0, 1.0]]).expect("valid");
    let mut bytes = Vec::new();
    write_exr_to(&im, [0.0; 3], &mut bytes).expect("encoded");
    assert_eq!(&bytes[..8], &[0x76, 0x2f, 0x31, 0x01, 2, 0, 0, 0]);
    // Attribute names in order, each followed by its type.
    let find = |needle: &[u8], from: usize| {
        bytes[from..]
            .windows(needle.len())
            .position(|w| w == needle)
            .map(|k| k + from)
    };
    let mut at = 8;
    for (name, ty) in [
        ("channels", "chlist"),
        ("compression", "compression"),
        ("dataWindow", "box2i"),
        ("displayWindow", "box2i"),
        ("lineOrder", "lineOrder"),
        ("pixelAspectRatio", "float"),
        ("screenWindowCenter", "v2f"),
        ("screenWindowWidth", "float"),
    ] {
        let key = format!("{name}\0{ty}\0");
        assert_eq!(find(key.as_bytes(), at), Some(at), "{name} next");
        at += key.len();
        let size = i32::from_le_bytes(bytes[at..at + 4].try_into().expect("4"));
        if name != "screenWindowWidth" {
            at += 4 + size as usize;
        }
    }
    // chlist: 4 channels × (2 + 16) + 1 = 73 bytes, A first.
    let k = find(b"chlist\0", 0).expect("chlist") + 7;
    assert_eq!(&bytes[k..k + 4], &73i32.to_le_bytes());
    assert_eq!(&bytes[k + 4..k + 6], b"A\0");
    assert_eq!(&bytes[k + 6..k + 10], &2i32.to_le_bytes()); // FLOAT
    assert_eq!(&bytes[k + 4 + 18..k + 4 + 20], b"B\0");
    // Header ends after screenWindowWidth's 4-byte value; then one offset.
    let header_end = at + 4 + 4 + 1;
    assert_eq!(bytes[header_end - 1], 0);
    let off = u64::from_le_bytes(bytes[header_end..header_end + 8].try_into().expect("8"));
    assert_eq!(off as usize, header_end + 8);
    let blk = &bytes[header_end + 8..];
    assert_eq!(&blk[..4], &0i32.to_le_bytes());
    assert_eq!(&blk[4..8], &32i32.to_le_bytes());
    let f = |k: usize| f32::from_le_bytes(blk[8 + 4 * k..12 + 4 * k].try_into().expect("4"));
    // A A B B G G R R.
    assert_eq!(
        (0..8).map(f).collect::<Vec<_>>(),
        [0.5, 1.0, 3.0, 6.0, 2.0, 5.0, 1.0, 4.0]
    );
    assert_eq!(blk.len(), 8 + 32);
}

#[test]
fn exr_reader_reads_half_and_rejects_what_it_cannot_read() {
    assert_eq!(half_to_f32(0x3c00), 1.0);
    assert_eq!(half_to_f32(0xc000), -2.0);
    assert_eq!(half_to_f32(0x7bff), 65504.0);
    assert_eq!(half_to_f32(0x0001), (-24f32).exp2());
    assert_eq!(half_to_f32(0x7c00), f32::INFINITY);
    assert!(half_to_f32(0x7e00).is_nan());
    // A hand-made 1×1 HALF file with R, G, B only.
    let mut f = EXR_MAGIC.to_vec();
    f.extend_from_slice(&2u32.to_le_bytes());
    let mut ch = Vec::new();
    for n in ["B", "G", "R"] {
        ch.extend_from_slice(n.as_bytes());
        ch.push(0);
        ch.extend_from_slice(&EXR_HALF.to_le_bytes());
        ch.extend_from_slice(&[0; 4]);
        ch.extend_from_slice(&1i32.to_le_bytes());
        ch.extend_from_slice(&1i32.to_le_bytes());
    }
    ch.push(0);
    attribute(&mut f, "channels", "chlist", &ch);
    attribute(&mut f, "compression", "compression", &[0]);
    attribute(&mut f, "dataWindow", "box2i", &box2i(1, 1));
    f.push(0);
    let off = (f.len() + 8) as u64;
    f.extend_from_slice(&off.to_le_bytes());
    f.extend_from_slice(&0i32.to_le_bytes());
    f.extend_from_slice(&6i32.to_le_bytes());
    for h in [0x3800u16, 0x3c00, 0x4000] {
        f.extend_from_slice(&h.to_le_bytes()); // B = 0.5, G = 1, R = 2
    }
    assert_eq!(decode_exr(&f), Ok((1, 1, vec![[2.0, 1.0, 0.5, 1.0]])));
    // Truncations never panic and always fail.
    for n in 0..f.len() {
        assert!(decode_exr(&f[..n]).is_err(), "prefix {n}");
    }
    let mut tiled = f.clone();
    tiled[5] |= 0x02;
    assert!(decode_exr(&tiled).expect_err("tiled").contains("tiled"));
    let mut zip = f.clone();
    let k = zip
        .windows(12)
        .position(|w| w == b"compression\0")
        .expect("attr")
        + 12
        + 12
        + 4;
    zip[k] = 3;
    assert!(decode_exr(&zip).expect_err("zip").contains("compression"));
    assert!(decode_exr(b"P6 not an exr").is_err());
    let dir = tempfile::tempdir().expect("tempdir");
    assert!(Image::read_exr(&dir.path().join("missing.exr")).is_err());
}

#[test]
fn exr_reader_survives_corrupted_files() {
    let im = sample();
    let mut good = Vec::new();
    write_exr_to(&im, [0.0; 3], &mut good).expect("encoded");
    // A fixed-seed generator: flip, set or smash bytes; the reader must only ever fail
    // cleanly or read a same-sized image.
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    for _ in 0..3000 {
        let mut f = good.clone();
        for _ in 0..1 + next() % 4 {
            let k = (next() % f.len() as u64) as usize;
            f[k] = match next() % 3 {
                0 => f[k] ^ (1 << (next() % 8)),
                1 => 0xff,
                _ => 0x7f,
            };
        }
        if let Ok((w, h, px)) = decode_exr(&f) {
            assert_eq!(px.len(), (w * h) as usize);
        }
    }
    // Huge windows are refused before anything is allocated.
    let k = good
        .windows(11)
        .position(|w| w == b"dataWindow\0")
        .expect("attr")
        + 11
        + 6
        + 4;
    let mut huge = good.clone();
    huge[k + 8..k + 16].copy_from_slice(&[0xff, 0xff, 0xff, 0x7f, 0xff, 0xff, 0xff, 0x7f]);
    huge[k..k + 8].copy_from_slice(&[0, 0, 0, 0x80, 0, 0, 0, 0x80]);
    assert!(decode_exr(&huge).is_err());
}

#[test]
fn exr_reader_reads_files_written_by_openexr() {
    // Written by the OpenEXR 3.5.3 Python bindings (fixtures/render/SOURCE.md).
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures/render/image");
    for name in ["openexr_float_4x3.exr", "openexr_half_4x3.exr"] {
        let (w, h, rgba) = Image::read_exr(&Path::new(dir).join(name)).expect(name);
        assert_eq!((w, h), (4, 3));
        for j in 0..3 {
            for i in 0..4 {
                let (x, y) = (i as f32, j as f32);
                let want = [0.25 * x, 0.5 * y, 1.0 + x + y, 0.125 * (x + 1.0)];
                assert_eq!(rgba[j * 4 + i], want, "{name} ({i}, {j})");
            }
        }
    }
}

#[test]
fn failed_writes_leave_nothing_behind() {
    let im = sample();
    let dir = tempfile::tempdir().expect("tempdir");
    // A destination inside a missing folder, and one that is a folder.
    let missing = dir.path().join("no/such/dir/a.png");
    assert!(matches!(
        im.write(&missing, [0.0; 3], None),
        Err(RenderError::Write { .. })
    ));
    let sub = dir.path().join("sub.exr");
    std::fs::create_dir(&sub).expect("mkdir");
    assert!(im.write_exr(&sub, [0.0; 3]).is_err());
    assert!(im
        .write(&dir.path().join("a.tiff"), [0.0; 3], None)
        .is_err());
    assert!(im.write(&dir.path().join("noext"), [0.0; 3], None).is_err());
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .expect("dir")
        .map(|e| e.expect("entry").file_name())
        .collect();
    assert_eq!(names, vec![std::ffi::OsString::from("sub.exr")]);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let ro = dir.path().join("ro");
        std::fs::create_dir(&ro).expect("mkdir");
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).expect("chmod");
        // Root may write anyway; only check when the folder really is read-only.
        if std::fs::write(ro.join("probe"), b"x").is_err() {
            assert!(im.write_png(&ro.join("a.png"), [0.0; 3], None).is_err());
            assert!(im.write_exr(&ro.join("a.exr"), [0.0; 3]).is_err());
            assert_eq!(std::fs::read_dir(&ro).expect("dir").count(), 0);
        }
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).expect("chmod");
    }
}

#[test]
fn compare_and_error_map() {
    let a = sample();
    let same = compare(&a, &a).expect("same size");
    assert_eq!((same.max_abs, same.rmse), (0.0, 0.0));
    assert_eq!(same.psnr, f64::INFINITY);
    let mut b = a.clone();
    b.pixels_mut()[4][1] += 0.5; // column 1, row 1
    b.pixels_mut()[0][3] += 0.25;
    let d = compare(&a, &b).expect("same size");
    assert!((d.max_abs - 0.5).abs() < 1e-6);
    assert_eq!(d.worst_pixel, (1, 1));
    let want = ((0.25f64 * 0.25 + 0.5 * 0.5) / 24.0).sqrt();
    assert!((d.rmse - want).abs() < 1e-7);
    assert!((d.psnr - 20.0 * (1.0 / want).log10()).abs() < 1e-5);
    let m = error_map(&a, &b).expect("same size");
    assert_eq!(m.get(1, 1), [1.0, 1.0, 1.0, 1.0]);
    assert!((m.get(0, 0)[0] - 0.5).abs() < 1e-6);
    assert_eq!(m.get(2, 0), [0.0, 0.0, 0.0, 1.0]);
    assert!(compare(&a, &Image::new(2, 3).expect("valid")).is_err());
    assert!(error_map(&a, &Image::new(3, 3).expect("valid")).is_err());
    let mut n = a.clone();
    n.pixels_mut()[5][0] = f32::NAN;
    assert_eq!(compare(&a, &n).expect("same").max_abs, f64::INFINITY);
    assert_eq!(compare(&n, &n).expect("same").max_abs, 0.0);
}
