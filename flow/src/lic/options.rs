//! The options of [`lic`](super::lic), each readable from the text the CLI takes.

use std::fmt;
use std::str::FromStr;

use crate::integrate::positive;
use crate::{FlowError, Integrator};

/// The convolution kernel k(s) on [−L, L].
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Kernel {
    /// k = 1.
    Box,
    /// The Hanning ripple k(s) = ½(1 + cos(πs/L))·½(1 + cos(F·πs/L + φ)), for animation
    /// (advance φ each frame).
    Ripple {
        /// φ, in radians.
        phase: f64,
        /// F, the ripple's frequency (4 by default).
        freq: f64,
    },
}

impl Kernel {
    /// The ripple's default frequency.
    pub const DEFAULT_FREQ: f64 = 4.0;
}

impl fmt::Display for Kernel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Box => write!(f, "box"),
            Self::Ripple { phase, freq } => write!(f, "ripple:{phase},{freq}"),
        }
    }
}

impl FromStr for Kernel {
    type Err = FlowError;

    /// `box`, `ripple`, `ripple:PHASE` or `ripple:PHASE,F` (PHASE in radians, F > 0).
    fn from_str(s: &str) -> Result<Self, FlowError> {
        const WHAT: &str = "kernel";
        let (name, arg) = match s.split_once(':') {
            Some((n, a)) => (n.trim(), Some(a)),
            None => (s.trim(), None),
        };
        match (name, arg) {
            ("box", None) => Ok(Self::Box),
            ("ripple", None) => Ok(Self::Ripple {
                phase: 0.0,
                freq: Self::DEFAULT_FREQ,
            }),
            ("ripple", Some(a)) => {
                let (p, fr) = match a.split_once(',') {
                    Some((p, fr)) => (p, Some(fr)),
                    None => (a, None),
                };
                let phase = match p.trim().parse::<f64>() {
                    Ok(x) if x.is_finite() => x,
                    _ => {
                        return Err(FlowError::parse(
                            WHAT,
                            s,
                            format!("the phase {p:?} is not a finite number (radians)"),
                        ))
                    }
                };
                let freq = match fr {
                    Some(fr) => positive(WHAT, s, fr)?,
                    None => Self::DEFAULT_FREQ,
                };
                Ok(Self::Ripple { phase, freq })
            }
            _ => Err(FlowError::parse(
                WHAT,
                s,
                "expected box or ripple:PHASE[,F]",
            )),
        }
    }
}

/// What the convolution is divided by.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
pub enum Normalization {
    /// The kernel area the streamline actually traversed (keeps the input's range at
    /// boundaries and stagnation points).
    #[default]
    Variable,
    /// The full kernel area (truncated streamlines come out darker).
    Fixed,
}

/// How the convolution is computed.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
pub enum Method {
    /// One streamline per output point, integrated exactly against the texture.
    #[default]
    Exact,
    /// FastLIC (Stalling & Hege 1995): long streamlines, a sliding window, seeding by hit
    /// count.
    Fast,
}

/// What the noise texture is multiplied by.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
pub enum Weight {
    /// Nothing.
    #[default]
    None,
    /// |v|/max|v| at each grid point (the maximum over the input's points).
    Magnitude,
}

/// The kernel's half-length L.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Length {
    /// In world units.
    World(f64),
    /// In units of the smallest spacing of the output grid (`10v`).
    Spacings(f64),
}

impl Length {
    /// L in world units for an output grid whose smallest spacing is `spacing`.
    #[must_use]
    pub fn resolve(self, spacing: f64) -> f64 {
        match self {
            Self::World(l) => l,
            Self::Spacings(n) => n * spacing,
        }
    }
}

impl Default for Length {
    fn default() -> Self {
        Self::Spacings(10.0)
    }
}

impl fmt::Display for Length {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::World(l) => write!(f, "{l}"),
            Self::Spacings(n) => write!(f, "{n}v"),
        }
    }
}

impl FromStr for Length {
    type Err = FlowError;

    /// `L` (world units) or `Nv` (N spacings of the output grid), positive and finite.
    fn from_str(s: &str) -> Result<Self, FlowError> {
        const WHAT: &str = "length";
        let t = s.trim();
        match t.strip_suffix('v') {
            Some(n) => Ok(Self::Spacings(positive(WHAT, s, n)?)),
            None => Ok(Self::World(positive(WHAT, s, t)?)),
        }
    }
}

macro_rules! keyword_enum {
    ($t:ty, $what:literal, $($name:literal => $v:expr),+) => {
        impl FromStr for $t {
            type Err = FlowError;

            fn from_str(s: &str) -> Result<Self, FlowError> {
                match s.trim() {
                    $($name => Ok($v),)+
                    _ => Err(FlowError::parse(
                        $what,
                        s,
                        concat!("expected ", keyword_enum!(@list $($name),+)),
                    )),
                }
            }
        }

        impl fmt::Display for $t {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                $(if *self == $v { return write!(f, $name); })+
                Ok(())
            }
        }
    };
    (@list $first:literal $(, $rest:literal)*) => { concat!($first $(, " or ", $rest)*) };
}

keyword_enum!(Normalization, "normalization", "variable" => Normalization::Variable, "fixed" => Normalization::Fixed);
keyword_enum!(Method, "method", "exact" => Method::Exact, "fast" => Method::Fast);
keyword_enum!(Weight, "weight", "none" => Weight::None, "magnitude" => Weight::Magnitude);

/// Everything [`lic`](super::lic) needs besides the input.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct LicOptions {
    /// The input's 3-component point field.
    pub vector: String,
    /// The output grid's points per axis; `None`: the input grid itself when it is uniform,
    /// otherwise 128 points along the longest side of the box and proportionally fewer
    /// (at least 2) along the others.
    pub grid: Option<[usize; 3]>,
    /// The kernel's half-length L (default 10 spacings).
    pub length: Length,
    /// The kernel.
    pub kernel: Kernel,
    /// The normalization.
    pub normalization: Normalization,
    /// Exact or fast.
    pub method: Method,
    /// How streamlines are integrated.
    pub integrator: Integrator,
    /// The seed of the white noise.
    pub seed: u64,
    /// The noise's weight.
    pub weight: Weight,
    /// A point scalar of a grid input to convolve instead of noise (the default output grid
    /// only).
    pub input: Option<String>,
    /// `fast`: a new streamline starts at every point hit fewer times than this (≥ 1).
    pub min_hits: u32,
    /// The largest Runge–Kutta step in world units (`None`: the smallest output spacing).
    pub max_step: Option<f64>,
    /// The step budget per streamline direction (`None`: 1000 + 20·L over the smallest of
    /// the source's scale, the largest step and the RK4 step).
    pub max_steps: Option<usize>,
}

impl LicOptions {
    /// The default options for the vector field `vector`: the default grid, L = 10
    /// spacings, box kernel, variable normalization, exact, `adaptive:1e-6`, noise seed 1,
    /// no weight, minimum hits 1.
    #[must_use]
    pub fn new(vector: impl Into<String>) -> Self {
        Self {
            vector: vector.into(),
            grid: None,
            length: Length::default(),
            kernel: Kernel::Box,
            normalization: Normalization::Variable,
            method: Method::Exact,
            integrator: Integrator::DEFAULT,
            seed: 1,
            weight: Weight::None,
            input: None,
            min_hits: 1,
            max_step: None,
            max_steps: None,
        }
    }
}
