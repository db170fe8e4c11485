//! Integrating a streamline: the variable-step Euler of Cabral & Leedom, fixed-step RK4, and
//! the adaptive Dormand–Prince 5(4) pair.
//!
//! A streamline solves dp/dτ = f(p) with f = v (parameter τ = time, a velocity field) or
//! f = v/|v| (τ = arc length, a direction field). The integrators:
//! - [`Integrator::Euler`]: from p, the straight step along f(p) to the face where the line
//!   leaves the current cell (the next cell-face plane of a grid, the exit face of a
//!   tetrahedron): Cabral & Leedom, "Imaging vector fields using line integral convolution",
//!   SIGGRAPH 1993. First order, but every step is one whole cell.
//! - [`Integrator::Rk4`]: the classical fourth-order Runge–Kutta method with a fixed step
//!   (halved only to approach the domain's boundary).
//! - [`Integrator::Adaptive`]: the embedded 5(4) pair of Dormand & Prince, "A family of
//!   embedded Runge–Kutta formulae", J. Comp. Appl. Math. 6 (1980), advancing with the
//!   fifth-order solution (local extrapolation, first-same-as-last) and keeping the local
//!   error estimate |y₅ − y₄| of every accepted step at most `tol × scale`, where `scale` is
//!   the source's length unit ([`VectorSource::scale`]). The step controller is the usual
//!   h ← h·min(5, max(0.2, 0.9·(tol·scale/err)^{1/5})) (Hairer, Nørsett & Wanner, *Solving
//!   ODEs I*, §II.4).
//!
//! A trace stops ([`Stop`]) at the domain's boundary, where the vector is zero or reverses
//! within one step (a step that passed a sink or a source; on a direction field the trace
//! would otherwise zig-zag across it at the smallest step until a budget ran out), at its
//! length budget (arc length) or at its step budget. The last step before the boundary is
//! clipped: a Runge–Kutta step that would leave is halved down to 2⁻¹² × scale, and the rest
//! is one straight step along f to the boundary, so the arc length a trace reports is its
//! arc length inside the domain to within that amount. A step that would pass the length
//! budget is cut on its chord at the budget exactly.

use std::fmt;
use std::str::FromStr;

use glam::DVec3;

use crate::field::VectorSource;
use crate::FlowError;

/// How streamlines are integrated.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Integrator {
    /// Variable-step Euler: one straight step to the next cell face (Cabral–Leedom).
    Euler,
    /// Classical RK4 with a fixed step (in units of the parameter).
    Rk4 {
        /// The step.
        step: f64,
    },
    /// Dormand–Prince 5(4) with local error per step ≤ `tol` × the source's scale.
    Adaptive {
        /// The relative tolerance.
        tol: f64,
    },
}

impl Integrator {
    /// `adaptive:1e-6`.
    pub const DEFAULT: Self = Self::Adaptive { tol: 1e-6 };

    /// Checks the step or tolerance.
    ///
    /// # Errors
    /// [`FlowError::BadOption`] for a step or tolerance that is not positive and finite.
    pub fn validate(&self) -> Result<(), FlowError> {
        match *self {
            Self::Euler => Ok(()),
            Self::Rk4 { step } if step > 0.0 && step.is_finite() => Ok(()),
            Self::Adaptive { tol } if tol > 0.0 && tol.is_finite() => Ok(()),
            Self::Rk4 { step } => Err(FlowError::BadOption(format!(
                "the RK4 step must be positive and finite, not {step}"
            ))),
            Self::Adaptive { tol } => Err(FlowError::BadOption(format!(
                "the adaptive tolerance must be positive and finite, not {tol}"
            ))),
        }
    }
}

impl Default for Integrator {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl fmt::Display for Integrator {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Euler => write!(f, "euler"),
            Self::Rk4 { step } => write!(f, "rk4:{step}"),
            Self::Adaptive { tol } => write!(f, "adaptive:{tol}"),
        }
    }
}

/// A positive finite number, or a parse error for `what`.
pub(crate) fn positive(what: &'static str, text: &str, value: &str) -> Result<f64, FlowError> {
    match value.trim().parse::<f64>() {
        Ok(x) if x > 0.0 && x.is_finite() => Ok(x),
        Ok(_) => Err(FlowError::parse(
            what,
            text,
            "the number must be positive and finite",
        )),
        Err(_) => Err(FlowError::parse(
            what,
            text,
            format!("{value:?} is not a number"),
        )),
    }
}

impl FromStr for Integrator {
    type Err = FlowError;

    /// `euler`, `rk4:H` (a fixed step H > 0) or `adaptive:TOL` (TOL > 0; `adaptive` alone
    /// is `adaptive:1e-6`).
    fn from_str(s: &str) -> Result<Self, FlowError> {
        const WHAT: &str = "integrator";
        let (name, arg) = match s.split_once(':') {
            Some((n, a)) => (n, Some(a)),
            None => (s, None),
        };
        match (name.trim(), arg) {
            ("euler", None) => Ok(Self::Euler),
            ("rk4", Some(a)) => Ok(Self::Rk4 {
                step: positive(WHAT, s, a)?,
            }),
            ("adaptive", None) => Ok(Self::DEFAULT),
            ("adaptive", Some(a)) => Ok(Self::Adaptive {
                tol: positive(WHAT, s, a)?,
            }),
            ("rk4", None) => Err(FlowError::parse(WHAT, s, "rk4 needs a step: rk4:H")),
            _ => Err(FlowError::parse(
                WHAT,
                s,
                "expected euler, rk4:H or adaptive:TOL",
            )),
        }
    }
}

/// What the streamline's parameter is.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
pub enum Parameter {
    /// Arc length: the field is a direction field, traced at unit speed (f = v/|v|).
    #[default]
    ArcLength,
    /// Time: the field is a velocity (f = v).
    Time,
}

/// Which way to trace from the seed.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
pub enum Direction {
    /// Along the field.
    Forward,
    /// Against the field.
    Backward,
    /// Both ways.
    #[default]
    Both,
}

/// Why a trace ended.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Stop {
    /// It reached the domain's boundary.
    Boundary,
    /// The vector was zero, or reversed within one step (the step passed a zero of the
    /// interpolated field, a sink or a source): a stagnation point.
    ZeroVector,
    /// It used its length budget.
    Length,
    /// It used its step budget.
    Steps,
}

impl Stop {
    /// `"boundary"`, `"zero-vector"`, `"length"` or `"steps"`.
    #[must_use]
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Boundary => "boundary",
            Self::ZeroVector => "zero-vector",
            Self::Length => "length",
            Self::Steps => "steps",
        }
    }
}

/// How to trace.
#[derive(Copy, Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct TraceOptions {
    /// The integrator.
    pub integrator: Integrator,
    /// Arc length or time.
    pub parameter: Parameter,
    /// Forward, backward or both.
    pub direction: Direction,
    /// The arc-length budget of each direction (world units; infinite: none).
    pub max_length: f64,
    /// The step budget of each direction.
    pub max_steps: usize,
    /// The largest Runge–Kutta step, in units of the parameter (infinite: none). Euler
    /// steps are whole cells and ignore it.
    pub max_step: f64,
}

impl TraceOptions {
    /// Adaptive 1e-6, arc length, both directions, no length budget, 100 000 steps.
    pub const DEFAULT: Self = Self {
        integrator: Integrator::DEFAULT,
        parameter: Parameter::ArcLength,
        direction: Direction::Both,
        max_length: f64::INFINITY,
        max_steps: 100_000,
        max_step: f64::INFINITY,
    };

    /// With this integrator.
    #[must_use]
    pub const fn with_integrator(mut self, integrator: Integrator) -> Self {
        self.integrator = integrator;
        self
    }

    /// With this parameter.
    #[must_use]
    pub const fn with_parameter(mut self, parameter: Parameter) -> Self {
        self.parameter = parameter;
        self
    }

    /// With this direction.
    #[must_use]
    pub const fn with_direction(mut self, direction: Direction) -> Self {
        self.direction = direction;
        self
    }

    /// With this arc-length budget per direction.
    #[must_use]
    pub const fn with_max_length(mut self, max_length: f64) -> Self {
        self.max_length = max_length;
        self
    }

    /// With this step budget per direction.
    #[must_use]
    pub const fn with_max_steps(mut self, max_steps: usize) -> Self {
        self.max_steps = max_steps;
        self
    }

    /// With this largest step.
    #[must_use]
    pub const fn with_max_step(mut self, max_step: f64) -> Self {
        self.max_step = max_step;
        self
    }

    /// Checks the integrator and the budgets.
    ///
    /// # Errors
    /// [`FlowError::BadOption`] for a bad step or tolerance, a length budget that is not
    /// positive (or is NaN), or a largest step that is not positive.
    pub fn validate(&self) -> Result<(), FlowError> {
        self.integrator.validate()?;
        if self.max_length.is_nan() || self.max_length <= 0.0 {
            return Err(FlowError::BadOption(format!(
                "the length budget must be positive, not {}",
                self.max_length
            )));
        }
        if self.max_step.is_nan() || self.max_step <= 0.0 {
            return Err(FlowError::BadOption(format!(
                "the largest step must be positive, not {}",
                self.max_step
            )));
        }
        Ok(())
    }
}

impl Default for TraceOptions {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// One step of a trace: the cubic Hermite curve from `a` to `b` with end tangents `ma`,
/// `mb` (f at the ends times the parameter step; equal to `b − a` for a straight step),
/// used over t ∈ [0, t1] (t1 < 1 where the step was cut at the length budget), which
/// covers the arc-length interval `[s0, s1]` (measured from the seed) linearly and ends at
/// parameter `tau`.
///
/// The curve interpolates the Runge–Kutta points and their tangents to fourth order, so
/// where it crosses a plane is known to the integrator's accuracy; the chord would be off by
/// h²κ/8, and where a streamline runs nearly along a plane that moves the crossing by
/// ~√(h²κ/8 · 1/κ).
#[derive(Copy, Clone, Debug, PartialEq)]
pub(crate) struct Piece {
    pub a: DVec3,
    pub b: DVec3,
    pub ma: DVec3,
    pub mb: DVec3,
    pub straight: bool,
    pub t1: f64,
    pub s0: f64,
    pub s1: f64,
    pub tau: f64,
}

impl Piece {
    /// The point at t ∈ [0, 1].
    #[inline]
    pub fn at(&self, t: f64) -> DVec3 {
        if self.straight {
            return self.a + (self.b - self.a) * t;
        }
        let [c0, c1, c2, c3] = self.power();
        c0 + (c1 + (c2 + c3 * t) * t) * t
    }

    /// The curve in the power basis: c0 + c1·t + c2·t² + c3·t³.
    #[inline]
    pub fn power(&self) -> [DVec3; 4] {
        let (a, b, ma, mb) = (self.a, self.b, self.ma, self.mb);
        [
            a,
            ma,
            (b - a) * 3.0 - ma * 2.0 - mb,
            (a - b) * 2.0 + ma + mb,
        ]
    }

    /// The end point.
    pub fn end(&self) -> DVec3 {
        if self.t1 == 1.0 {
            self.b
        } else {
            self.at(self.t1)
        }
    }
}

/// The field evaluation of a trace.
enum Eval {
    Vector(DVec3),
    Outside,
    Zero,
}

/// One direction of a trace, from a seed inside the domain.
pub(crate) struct Walker<'s, S: VectorSource> {
    pub source: &'s S,
    pub opts: TraceOptions,
    /// +1 forward, −1 backward.
    pub sign: f64,
}

/// The Dormand–Prince 5(4) tableau.
mod dp {
    pub const A2: [f64; 1] = [0.2];
    pub const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
    pub const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
    pub const A5: [f64; 4] = [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
    ];
    pub const A6: [f64; 5] = [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
    ];
    /// The fifth-order weights (also the seventh stage's row).
    pub const B: [f64; 6] = [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ];
    /// Fifth-order minus fourth-order weights, stages 1..7.
    pub const E: [f64; 7] = [
        71.0 / 57600.0,
        0.0,
        -71.0 / 16695.0,
        71.0 / 1920.0,
        -17253.0 / 339200.0,
        22.0 / 525.0,
        -1.0 / 40.0,
    ];
}

/// Why a Runge–Kutta step could not be taken.
#[derive(Copy, Clone, PartialEq, Eq)]
pub(crate) enum Fail {
    Outside,
    Zero,
}

impl<S: VectorSource> Walker<'_, S> {
    #[inline]
    fn eval(&self, p: DVec3, cur: &mut S::Cursor) -> Eval {
        match self.source.sample(p, cur) {
            None => Eval::Outside,
            Some(v) => {
                let v = v * self.sign;
                match self.opts.parameter {
                    Parameter::ArcLength => {
                        let n = v.length();
                        if n > 0.0 && n.is_finite() {
                            Eval::Vector(v / n)
                        } else {
                            Eval::Zero
                        }
                    }
                    Parameter::Time => {
                        if v == DVec3::ZERO {
                            Eval::Zero
                        } else {
                            Eval::Vector(v)
                        }
                    }
                }
            }
        }
    }

    #[inline]
    pub(crate) fn f(&self, p: DVec3, cur: &mut S::Cursor) -> Result<DVec3, Fail> {
        match self.eval(p, cur) {
            Eval::Vector(v) => Ok(v),
            Eval::Outside => Err(Fail::Outside),
            Eval::Zero => Err(Fail::Zero),
        }
    }

    /// Traces from `seed`, handing each piece to `sink`; returns why it stopped and the
    /// number of steps taken.
    pub fn run(
        &self,
        seed: DVec3,
        cur: &mut S::Cursor,
        sink: &mut impl FnMut(&Piece),
    ) -> (Stop, usize) {
        self.run_while(seed, cur, &mut |p: &Piece| {
            sink(p);
            true
        })
    }

    /// As [`Walker::run`], but the trace also ends (as [`Stop::Length`]) after a piece for
    /// which `sink` returns false.
    pub fn run_while(
        &self,
        seed: DVec3,
        cur: &mut S::Cursor,
        sink: &mut impl FnMut(&Piece) -> bool,
    ) -> (Stop, usize) {
        let k1 = match self.eval(seed, cur) {
            Eval::Vector(v) => v,
            Eval::Outside => return (Stop::Boundary, 0),
            Eval::Zero => return (Stop::ZeroVector, 0),
        };
        let mut st = State {
            p: seed,
            arc: 0.0,
            tau: 0.0,
            steps: 0,
        };
        let stop = match self.opts.integrator {
            Integrator::Euler => self.euler(&mut st, k1, cur, sink),
            Integrator::Rk4 { step } => self.runge_kutta(&mut st, k1, step, None, cur, sink),
            Integrator::Adaptive { tol } => {
                let h0 = match self.opts.parameter {
                    Parameter::ArcLength => self.source.scale(),
                    Parameter::Time => self.source.scale() / k1.length(),
                };
                self.runge_kutta(&mut st, k1, h0, Some(tol * self.source.scale()), cur, sink)
            }
        };
        (stop, st.steps)
    }

    /// Hands the step `a → b` (parameter step `dtau`, end tangents `m`, `None` for a
    /// straight step) to the sink, cut at the length budget; true when the budget is
    /// reached or the sink says stop.
    #[inline]
    fn advance(
        &self,
        st: &mut State,
        b: DVec3,
        dtau: f64,
        m: Option<[DVec3; 2]>,
        sink: &mut impl FnMut(&Piece) -> bool,
    ) -> bool {
        let a = st.p;
        let c = match self.opts.parameter {
            Parameter::ArcLength => dtau,
            Parameter::Time => (b - a).length(),
        };
        let [ma, mb] = m.unwrap_or([b - a; 2]);
        let mut piece = Piece {
            a,
            b,
            ma,
            mb,
            straight: m.is_none(),
            t1: 1.0,
            s0: st.arc,
            s1: st.arc + c,
            tau: st.tau + dtau,
        };
        let room = self.opts.max_length - st.arc;
        let cut = c >= room;
        if cut {
            let f = if c > 0.0 { room / c } else { 0.0 };
            piece.t1 = f;
            piece.s1 = self.opts.max_length;
            piece.tau = st.tau + dtau * f;
        }
        let go_on = sink(&piece);
        st.arc = piece.s1;
        st.tau = piece.tau;
        st.p = piece.end();
        cut || !go_on
    }

    fn euler(
        &self,
        st: &mut State,
        mut k: DVec3,
        cur: &mut S::Cursor,
        sink: &mut impl FnMut(&Piece) -> bool,
    ) -> Stop {
        loop {
            if st.steps >= self.opts.max_steps {
                return Stop::Steps;
            }
            let Some(e) = self.source.exit_step(st.p, k, cur) else {
                return Stop::ZeroVector;
            };
            st.steps += 1;
            if self.advance(st, e.point, e.t, None, sink) {
                return Stop::Length;
            }
            if e.leaves {
                return Stop::Boundary;
            }
            let next = match self.eval(st.p, cur) {
                Eval::Vector(v) => v,
                Eval::Outside => return Stop::Boundary,
                Eval::Zero => return Stop::ZeroVector,
            };
            if next.dot(k) < 0.0 {
                return Stop::ZeroVector;
            }
            k = next;
        }
    }

    /// RK4 (`tol` = None, fixed step `h0`) or Dormand–Prince (absolute tolerance `tol`).
    fn runge_kutta(
        &self,
        st: &mut State,
        mut k1: DVec3,
        h0: f64,
        tol: Option<f64>,
        cur: &mut S::Cursor,
        sink: &mut impl FnMut(&Piece) -> bool,
    ) -> Stop {
        let floor = match tol {
            None => h0 * (-12f64).exp2(),
            Some(_) => match self.opts.parameter {
                Parameter::ArcLength => self.source.scale() * (-12f64).exp2(),
                Parameter::Time => h0 * (-12f64).exp2(),
            },
        };
        let mut h = h0;
        loop {
            if st.steps >= self.opts.max_steps {
                return Stop::Steps;
            }
            let mut hh = h.min(self.opts.max_step);
            if self.opts.parameter == Parameter::ArcLength {
                hh = hh.min(1.05 * (self.opts.max_length - st.arc));
            }
            let tried = match tol {
                None => self.rk4_step(st.p, k1, hh, cur),
                Some(_) => self.dp_step(st.p, k1, hh, cur),
            };
            match tried {
                Ok((q, k_end, err, turned)) => {
                    // A step where f reverses passed a zero of the field (fixed RK4 can
                    // even stall there, its stages cancelling); the adaptive pair shrinks
                    // such a step to the floor first.
                    let reversed = turned && tol.is_none_or(|_| hh <= floor);
                    if let Some(tol) = tol {
                        if err > tol && hh > floor {
                            h = (hh * (0.9 * (tol / err).powf(0.2)).max(0.2)).max(floor);
                            continue;
                        }
                        h = if err > 0.0 {
                            hh * (0.9 * (tol / err).powf(0.2)).clamp(0.2, 5.0)
                        } else {
                            hh * 5.0
                        };
                    } else {
                        h = h0;
                    }
                    st.steps += 1;
                    if self.advance(st, q, hh, Some([k1 * hh, k_end * hh]), sink) {
                        return Stop::Length;
                    }
                    if reversed {
                        return Stop::ZeroVector;
                    }
                    k1 = k_end;
                }
                Err(_) if hh > floor => {
                    h = hh * 0.5;
                }
                Err(Fail::Zero) => return Stop::ZeroVector,
                Err(Fail::Outside) => {
                    // The rest, straight along f to the boundary.
                    let t = self.source.boundary_distance(st.p, k1, 4.0 * hh, cur);
                    if t > 0.0 {
                        st.steps += 1;
                        if self.advance(st, st.p + k1 * t, t, None, sink) {
                            return Stop::Length;
                        }
                    }
                    return Stop::Boundary;
                }
            }
        }
    }

    /// One RK4 step: the new point, f there, no error estimate, and whether f reversed
    /// (some stage against the first).
    #[inline]
    pub(crate) fn rk4_step(
        &self,
        p: DVec3,
        k1: DVec3,
        h: f64,
        cur: &mut S::Cursor,
    ) -> Result<(DVec3, DVec3, f64, bool), Fail> {
        let k2 = self.f(p + k1 * (0.5 * h), cur)?;
        let k3 = self.f(p + k2 * (0.5 * h), cur)?;
        let k4 = self.f(p + k3 * h, cur)?;
        let q = p + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
        let k = self.f(q, cur)?;
        let turned = [k2, k3, k4, k].iter().any(|s| s.dot(k1) < 0.0);
        Ok((q, k, 0.0, turned))
    }

    /// One Dormand–Prince step: the fifth-order point, f there, the error estimate, and
    /// whether f reversed (some stage against the first).
    #[inline]
    pub(crate) fn dp_step(
        &self,
        p: DVec3,
        k1: DVec3,
        h: f64,
        cur: &mut S::Cursor,
    ) -> Result<(DVec3, DVec3, f64, bool), Fail> {
        use dp::{A2, A3, A4, A5, A6, B, E};
        let k2 = self.f(p + k1 * (h * A2[0]), cur)?;
        let k3 = self.f(p + (k1 * A3[0] + k2 * A3[1]) * h, cur)?;
        let k4 = self.f(p + (k1 * A4[0] + k2 * A4[1] + k3 * A4[2]) * h, cur)?;
        let k5 = self.f(
            p + (k1 * A5[0] + k2 * A5[1] + k3 * A5[2] + k4 * A5[3]) * h,
            cur,
        )?;
        let k6 = self.f(
            p + (k1 * A6[0] + k2 * A6[1] + k3 * A6[2] + k4 * A6[3] + k5 * A6[4]) * h,
            cur,
        )?;
        let q = p + (k1 * B[0] + k3 * B[2] + k4 * B[3] + k5 * B[4] + k6 * B[5]) * h;
        let k7 = self.f(q, cur)?;
        let e = (k1 * E[0] + k3 * E[2] + k4 * E[3] + k5 * E[4] + k6 * E[5] + k7 * E[6]) * h;
        let turned = [k2, k3, k4, k5, k6, k7].iter().any(|s| s.dot(k1) < 0.0);
        Ok((q, k7, e.length(), turned))
    }
}

/// Where a trace is.
struct State {
    p: DVec3,
    arc: f64,
    tau: f64,
    steps: usize,
}
