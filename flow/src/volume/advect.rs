//! Advecting a point through a velocity field by an exact amount of time, with the
//! streamline module's Runge–Kutta steps ([`Walker::rk4_step`], [`Walker::dp_step`]).

use std::fmt;
use std::str::FromStr;

use glam::DVec3;

use crate::field::VectorSource;
use crate::integrate::{positive, Fail, Parameter, TraceOptions, Walker};
use crate::FlowError;

/// How flow-volume points are advected.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Advection {
    /// Classical RK4: one step per time step, or steps of at most `max_step`.
    Rk4 {
        /// The largest step (time units); `None`: the time step itself.
        max_step: Option<f64>,
    },
    /// Dormand–Prince 5(4), local error per step ≤ `tol` × the field's length unit, the
    /// last step of each time step clipped to end on it.
    Adaptive {
        /// The relative tolerance.
        tol: f64,
    },
}

impl Default for Advection {
    fn default() -> Self {
        Self::Rk4 { max_step: None }
    }
}

impl fmt::Display for Advection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Rk4 { max_step: None } => write!(f, "rk4"),
            Self::Rk4 { max_step: Some(h) } => write!(f, "rk4:{h}"),
            Self::Adaptive { tol } => write!(f, "adaptive:{tol}"),
        }
    }
}

impl FromStr for Advection {
    type Err = FlowError;
    /// `rk4`, `rk4:H` or `adaptive:TOL`.
    fn from_str(s: &str) -> Result<Self, FlowError> {
        const WHAT: &str = "integrator";
        match s.split_once(':') {
            None if s.trim() == "rk4" => Ok(Self::Rk4 { max_step: None }),
            None if s.trim() == "adaptive" => Ok(Self::Adaptive { tol: 1e-6 }),
            Some(("rk4", a)) => Ok(Self::Rk4 {
                max_step: Some(positive(WHAT, s, a)?),
            }),
            Some(("adaptive", a)) => Ok(Self::Adaptive {
                tol: positive(WHAT, s, a)?,
            }),
            _ => Err(FlowError::parse(
                WHAT,
                s,
                "expected rk4, rk4:H (largest step) or adaptive:TOL",
            )),
        }
    }
}

/// Why a point stopped moving.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Halt {
    /// It left the domain.
    Boundary,
    /// The velocity is zero there, or reversed within a step (a sink or a source).
    Stagnation,
}

/// Where a moving point is: its position, the velocity there (once known), the adaptive
/// controller's next step, and the source's cursor.
#[derive(Clone, Debug)]
pub(crate) struct Mover<C> {
    pub p: DVec3,
    pub k: Option<DVec3>,
    pub guess: f64,
    pub cursor: C,
}

impl<C: Default> Mover<C> {
    pub fn at(p: DVec3) -> Self {
        Self {
            p,
            k: None,
            guess: 0.0,
            cursor: C::default(),
        }
    }
}

/// Moves points by given times.
pub(crate) struct Advector<'s, S: VectorSource> {
    walker: Walker<'s, S>,
    mode: Advection,
    tol: f64,
}

impl<'s, S: VectorSource> Advector<'s, S> {
    pub fn new(source: &'s S, mode: Advection) -> Self {
        let opts = TraceOptions::DEFAULT.with_parameter(Parameter::Time);
        let tol = match mode {
            Advection::Adaptive { tol } => tol * source.scale(),
            Advection::Rk4 { .. } => 0.0,
        };
        Self {
            walker: Walker {
                source,
                opts,
                sign: 1.0,
            },
            mode,
            tol,
        }
    }

    fn velocity(&self, m: &mut Mover<S::Cursor>) -> Result<DVec3, Halt> {
        match m.k {
            Some(k) => Ok(k),
            None => {
                let k = self.walker.f(m.p, &mut m.cursor).map_err(halt)?;
                m.k = Some(k);
                Ok(k)
            }
        }
    }

    /// Moves `m` on by time `h` > 0.
    pub fn advance(&self, m: &mut Mover<S::Cursor>, h: f64) -> Result<(), Halt> {
        match self.mode {
            Advection::Rk4 { max_step } => {
                let n = max_step.map_or(1.0, |s| (h / s).ceil().max(1.0));
                let sub = h / n;
                for _ in 0..n as u64 {
                    let k1 = self.velocity(m)?;
                    let (q, kq, _, turned) = self
                        .walker
                        .rk4_step(m.p, k1, sub, &mut m.cursor)
                        .map_err(halt)?;
                    if turned {
                        return Err(Halt::Stagnation);
                    }
                    m.p = q;
                    m.k = Some(kq);
                }
                Ok(())
            }
            Advection::Adaptive { .. } => self.adaptive(m, h),
        }
    }

    fn adaptive(&self, m: &mut Mover<S::Cursor>, h: f64) -> Result<(), Halt> {
        let floor = h * (-20f64).exp2();
        let mut hh = if m.guess > 0.0 { m.guess } else { h };
        let mut t = 0.0;
        while t < h {
            let last = hh >= h - t;
            let s = if last { h - t } else { hh };
            let k1 = self.velocity(m)?;
            match self.walker.dp_step(m.p, k1, s, &mut m.cursor) {
                Ok((q, kq, err, turned)) => {
                    if (err > self.tol || turned) && s > floor {
                        hh = (s * (0.9 * (self.tol / err).powf(0.2)).clamp(0.2, 0.5)).max(floor);
                        continue;
                    }
                    if turned {
                        return Err(Halt::Stagnation);
                    }
                    let grow = if err > 0.0 {
                        (0.9 * (self.tol / err).powf(0.2)).clamp(0.2, 5.0)
                    } else {
                        5.0
                    };
                    if !last || s >= hh {
                        hh = s * grow;
                    }
                    m.p = q;
                    m.k = Some(kq);
                    t = if last { h } else { t + s };
                }
                Err(_) if s > floor => hh = 0.5 * s,
                Err(f) => return Err(halt(f)),
            }
        }
        m.guess = hh;
        Ok(())
    }
}

fn halt(f: Fail) -> Halt {
    match f {
        Fail::Outside => Halt::Boundary,
        Fail::Zero => Halt::Stagnation,
    }
}
