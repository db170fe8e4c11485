//! The camera options shared by `tetvis render` and `tetvis flowvol --render`.

use tetvis::mesh::Bounds;
use tetvis::render::{Camera, Projection};

use crate::view_args::parse_vec3;

/// `WIDTHxHEIGHT`, 1 to 8192 pixels each.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("'{s}' is not WIDTHxHEIGHT (e.g. 512x512)"))?;
    let p = |v: &str| -> Result<u32, String> {
        let n: u32 = v
            .trim()
            .parse()
            .map_err(|_| format!("'{v}' is not a pixel count"))?;
        if n == 0 || n > 8192 {
            return Err(format!("{n} pixels is outside 1..=8192"));
        }
        Ok(n)
    };
    Ok((p(w)?, p(h)?))
}

/// `auto` (the only camera preset).
fn parse_camera(s: &str) -> Result<String, String> {
    if s == "auto" {
        Ok(s.to_string())
    } else {
        Err(format!("unknown camera '{s}' (the preset is 'auto')"))
    }
}

/// Where the camera is and what it sees.
#[derive(clap::Args, Debug, Clone)]
pub struct CameraArgs {
    /// Eye position (perspective unless --ortho); the default frames the mesh (--camera auto).
    #[arg(long, value_parser = parse_vec3, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub eye: Option<[f64; 3]>,
    /// The point looked at (default: the centre of the mesh's bounds).
    #[arg(long, value_parser = parse_vec3, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub look_at: Option<[f64; 3]>,
    /// The image's up direction.
    #[arg(long, value_parser = parse_vec3, value_name = "X,Y,Z", allow_hyphen_values = true, default_value = "0,1,0")]
    pub up: [f64; 3],
    /// Vertical field of view in degrees (perspective).
    #[arg(long, value_name = "DEG", default_value_t = 30.0)]
    pub fov: f64,
    /// Orthographic projection with this world height of the image; rays start on the plane
    /// through the eye perpendicular to the view direction.
    #[arg(long, value_name = "HEIGHT")]
    pub ortho: Option<f64>,
    /// `auto`: frame the mesh's bounds (the default when --eye is not given).
    #[arg(long, value_parser = parse_camera, value_name = "auto", conflicts_with_all = ["eye", "look_at"])]
    pub camera: Option<String>,
    /// Image size.
    #[arg(long, value_parser = parse_size, default_value = "512x512", value_name = "WxH")]
    pub size: (u32, u32),
}

fn finite3(v: [f64; 3], what: &str) -> anyhow::Result<[f64; 3]> {
    anyhow::ensure!(
        v.iter().all(|x| x.is_finite()),
        "{what} {v:?} is not finite"
    );
    Ok(v)
}

impl CameraArgs {
    /// The camera for data within `bounds`.
    ///
    /// # Errors
    /// A camera the options do not define (eye at the look-at point, bad field of view).
    pub fn camera(&self, bounds: &Bounds) -> anyhow::Result<Camera> {
        let (w, h) = self.size;
        let bounds = *bounds;
        let centre: [f64; 3] = std::array::from_fn(|k| 0.5 * (bounds.min[k] + bounds.max[k]));
        let cam = match self.eye {
            None => {
                let auto = Camera::auto(&bounds, self.ortho.is_none(), w, h)?;
                match self.ortho {
                    Some(height) => Camera::new(
                        auto.eye(),
                        auto.look_at(),
                        auto.up(),
                        Projection::Orthographic { height },
                        w,
                        h,
                    )?,
                    None => auto,
                }
            }
            Some(eye) => {
                let projection = match self.ortho {
                    Some(height) => Projection::Orthographic { height },
                    None => Projection::Perspective { fov_deg: self.fov },
                };
                Camera::new(
                    finite3(eye, "--eye")?,
                    finite3(self.look_at.unwrap_or(centre), "--look-at")?,
                    finite3(self.up, "--up")?,
                    projection,
                    w,
                    h,
                )?
            }
        };
        Ok(cam)
    }
}
