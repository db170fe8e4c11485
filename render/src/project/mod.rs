//! Projected tetrahedra (Shirley–Tuchman 1990; REFERENCES §3): `Method::ProjectedTetrahedra`.

use crate::ordered::{CellScene, Painter, Tile};
use crate::RenderError;

/// How PT turns optical depth into transparency per pixel.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum PtExp {
    /// `exp` per pixel of the interpolated extinction times thickness (perspective-correct).
    #[default]
    Exact,
    /// The seed paper's 1D texture of transparency addressed by optical depth.
    Table {
        /// Entries of the table (≥ 2).
        entries: u32,
    },
    /// Transparency computed at the vertices and interpolated (the seed's artifacts).
    Linear,
}

/// Composites cells by projected tetrahedra.
pub(crate) struct PtPainter<'a> {
    _scene: &'a CellScene<'a>,
    _exp: PtExp,
}

impl<'a> PtPainter<'a> {
    /// Prepares PT for one frame.
    pub(crate) fn new(scene: &'a CellScene<'a>, exp: PtExp) -> Result<Self, RenderError> {
        Ok(Self {
            _scene: scene,
            _exp: exp,
        })
    }
}

impl Painter for PtPainter<'_> {
    fn paint(&self, _cell: u32, _tile: &mut Tile<'_>) {}
}

impl std::fmt::Display for PtExp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Exact => f.write_str("exact"),
            Self::Table { entries } => write!(f, "table:{entries}"),
            Self::Linear => f.write_str("linear"),
        }
    }
}

impl std::str::FromStr for PtExp {
    type Err = RenderError;

    /// `exact`, `table:N` (N from 2 to 2^24) or `linear`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || {
            RenderError::BadOptions(format!(
                "unknown PT exponential {s:?} (expected exact, table:N with N from 2 to \
                 16777216, or linear)"
            ))
        };
        match s {
            "exact" => Ok(Self::Exact),
            "linear" => Ok(Self::Linear),
            _ => {
                let n: u32 = s
                    .strip_prefix("table:")
                    .and_then(|n| n.parse().ok())
                    .ok_or_else(bad)?;
                if (2..=1 << 24).contains(&n) {
                    Ok(Self::Table { entries: n })
                } else {
                    Err(bad())
                }
            }
        }
    }
}
