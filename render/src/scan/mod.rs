//! Coherent scan conversion (Max–Hanrahan–Crawfis 1990; REFERENCES §4): `Method::ScanConvert`,
//! with contour surfaces intermixed.

pub mod contour;

use crate::ordered::{CellScene, Painter, Tile};
use crate::RenderError;
use contour::ResolvedContours;

/// Composites cells by exact scan conversion of their front and back faces.
pub(crate) struct ScanPainter<'a> {
    _scene: &'a CellScene<'a>,
    _contours: &'a [ResolvedContours<'a>],
}

impl<'a> ScanPainter<'a> {
    /// Prepares scan conversion for one frame.
    pub(crate) fn new(
        scene: &'a CellScene<'a>,
        contours: &'a [ResolvedContours<'a>],
    ) -> Result<Self, RenderError> {
        Ok(Self {
            _scene: scene,
            _contours: contours,
        })
    }
}

impl Painter for ScanPainter<'_> {
    fn paint(&self, _cell: u32, _tile: &mut Tile<'_>) {}
}
