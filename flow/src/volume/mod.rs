//! Flow volumes (Max, Becker & Crawfis, "Flow volumes for interactive vector field
//! visualization", Visualization 1993): a seed polygon in a steady flow acts as a smoke
//! generator, and the volume its smoke fills is tetrahedralized, with a density that
//! follows the volume change.
//!
//! ```
//! use tetvis_flow::volume::{flow_volume, FlowVolumeOptions, Seed};
//! use tetvis_flow::demo::TwoChargeBall;
//! # fn main() -> Result<(), tetvis_flow::FlowError> {
//! let seed = Seed::parse_disk("-0.3,0,0,1,0,0,0.1")?;
//! let vol = flow_volume(&TwoChargeBall, &FlowVolumeOptions::new(seed, 0.02))?;
//! let mesh = vol.mesh()?;
//! assert_eq!(mesh.num_cells(), vol.stats().cells);
//! assert!(mesh.cell_data().get("density").is_some());
//! # Ok(())
//! # }
//! ```
//!
//! # Construction
//! The seed ([`Seed`]) is triangulated into sample points about `spacing` apart. Every
//! sample point is advected ([`Advection`]: RK4 with the time step, or Dormand–Prince) in
//! time steps Δt up to T, the last one shortened to end on T. A layer is the front at one
//! age; consecutive layers bound prisms, each cut into 3 tetrahedra by the global diagonal
//! rule (each quadrilateral side split from its smallest vertex id; see `cells`), so the mesh
//! is conforming.
//!
//! **Refinement.** When two neighbouring points of the new layer are more than E
//! (`max_edge`) apart, a new trace is started from the seed at the midpoint of their seed
//! positions and advected through the same time steps to the new layer (so it lies on the
//! true surface of the smoke: no seam); the triangles on the split edge are split, longest
//! edge first, until no edge of the layer is longer than E, and the slab's refined prisms
//! are cut into tetrahedra as cones from their smallest new vertex, the sides split by a
//! rule their neighbours share (no hanging node). Refinement stops at seed edges 1024 times
//! shorter than the spacing (where the front tears at a separatrix). Traces are not merged.
//!
//! **Validity.** Every tetrahedron's orientation is decided exactly (`orient3d`); where a
//! prism would give a flat or inverted tetrahedron, its time step is halved, at most 6
//! times per planned step, and no further once a halving leaves as many degenerate prisms
//! as before (a no-slip wall or a shear along the front, which no step cures); then the
//! offending prisms end the volume there, counted in [`FlowStats::dropped_triangles`].
//!
//! **Ends.** A trace stops at the domain's boundary or at a stagnation point (zero or
//! reversing velocity); the triangles that hold it end at the last layer it reached, so the
//! volume ends there in whole prisms.
//!
//! # Density
//! Each cell carries `density` = ρ₀·V₀/V, V its volume and V₀ the volume of the same
//! tetrahedron (same traces, same diagonal) when its younger layer left the seed: its
//! younger vertices at their seed points, its older ones at the slab's time step after
//! release. For a linear field v = Ax + c the flow map is affine (Liouville), so
//! V/V₀ = e^{tr(A)·a} exactly, a the age of the younger layer; RK4's map is a polynomial
//! in A and commutes with itself, so that holds to the integrator's error. The total mass
//! Σ ρ·V = ρ₀·Σ V₀ is ρ₀ × the volume swept in the first step × the number of steps, which
//! tends to ρ₀·flux·T. Densities are clamped at `max_density` (stagnation makes V → 0).
//!
//! # Time
//! The state at time t holds the smoke released in [0, t], the layers of age ≤ t; with
//! puffs ([`Puffs`]) only the smoke released in [kP, kP + D). Frames at T·k/N are cuts of
//! the same traces ([`FlowVolume::mesh_at`]): the time steps include every frame time and
//! every puff edge of every frame, so each cut is exact. Point field `age` (time since the
//! point's layer left the seed); cell field `release` (the release time of the cell's
//! younger layer).

mod advect;
mod build;
mod cells;
mod seed;

use std::str::FromStr;
use std::time::Instant;

use tetvis_mesh::{Field, TetMesh};

pub use advect::Advection;
pub use seed::Seed;

use crate::field::VectorSource;
use crate::FlowError;
use build::{Builder, Built};

/// The most layers (time steps) a flow volume may have.
pub const MAX_LAYERS: usize = 1_000_000;
/// The most frames.
pub const MAX_FRAMES: usize = 100_000;

/// Puffs: smoke released only during [kP, kP + D), k = 0, 1, …
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Puffs {
    /// P, > 0.
    pub period: f64,
    /// D, > 0.
    pub duration: f64,
}

impl FromStr for Puffs {
    type Err = FlowError;
    /// `PERIOD,DURATION`.
    fn from_str(s: &str) -> Result<Self, FlowError> {
        let v: Vec<Option<f64>> = s
            .split(',')
            .map(|x| {
                x.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite() && *v > 0.0)
            })
            .collect();
        match v[..] {
            [Some(period), Some(duration)] => Ok(Self { period, duration }),
            _ => Err(FlowError::parse(
                "puffs",
                s,
                "expected PERIOD,DURATION, two positive numbers",
            )),
        }
    }
}

/// How to build a flow volume.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct FlowVolumeOptions {
    /// The smoke generator.
    pub seed: Seed,
    /// The seed's sample spacing (default: the seed's size / 8).
    pub seed_spacing: Option<f64>,
    /// T: how long smoke is released and advected.
    pub time: f64,
    /// Δt (default T/100).
    pub dt: Option<f64>,
    /// The integrator (default RK4 with step Δt).
    pub advection: Advection,
    /// E, the longest front edge before refinement (default 2 × the seed spacing; at
    /// least the seed spacing).
    pub max_edge: Option<f64>,
    /// ρ₀ (default 1).
    pub density: f64,
    /// The density clamp (default 100·ρ₀).
    pub max_density: Option<f64>,
    /// Puffs (default: continuous release).
    pub puffs: Option<Puffs>,
    /// N frames at T·k/N, k = 1 … N (default: one, at T).
    pub frames: Option<usize>,
}

impl FlowVolumeOptions {
    /// The defaults for `seed` and time `time`.
    #[must_use]
    pub fn new(seed: Seed, time: f64) -> Self {
        Self {
            seed,
            seed_spacing: None,
            time,
            dt: None,
            advection: Advection::default(),
            max_edge: None,
            density: 1.0,
            max_density: None,
            puffs: None,
            frames: None,
        }
    }
}

/// What building a flow volume did (the cell counts are those of the state at T).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FlowStats {
    /// Traces: the seed's points and the refinements' new ones.
    pub traces: usize,
    /// New traces started by refinement.
    pub refinements: usize,
    /// Cells of the state at T.
    pub cells: usize,
    /// Seconds to build.
    pub seconds: f64,
    /// The longest edge between points of one layer, over all layers.
    pub max_front_edge: f64,
    /// The smallest cell volume at T.
    pub min_cell_volume: f64,
    /// Σ density·volume at T.
    pub mass: f64,
    /// Traces stopped at the domain's boundary.
    pub stopped_boundary: usize,
    /// Traces stopped at a stagnation point.
    pub stopped_stagnation: usize,
    /// Layers, the seed's included.
    pub layers: usize,
    /// Time steps halved (a prism was flat or inverted).
    pub halvings: usize,
    /// Edges longer than E left unsplit (refinement limit reached, or the new trace
    /// stopped before the layer).
    pub unsplit_edges: usize,
    /// Front triangles ended because their prism stayed flat or inverted.
    pub dropped_triangles: usize,
    /// Cells whose release volume could not be computed (density ρ₀ given).
    pub release_unknown: usize,
    /// Seed sample points.
    pub seed_points: usize,
    /// Seed triangles.
    pub seed_triangles: usize,
    /// The triangulated seed's area.
    pub seed_area: f64,
}

/// The options with every default filled in, checked.
#[derive(Clone, Debug)]
pub(crate) struct Resolved {
    pub time: f64,
    pub spacing: f64,
    pub max_edge: f64,
    pub density: f64,
    pub max_density: f64,
    pub advection: Advection,
    pub puffs: Option<Puffs>,
    pub frame_times: Vec<f64>,
    pub ages: Vec<f64>,
}

fn positive(what: &str, v: f64) -> Result<f64, FlowError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(FlowError::BadOption(format!(
            "{what} must be positive and finite, not {v}"
        )))
    }
}

impl FlowVolumeOptions {
    fn resolve(&self) -> Result<Resolved, FlowError> {
        self.seed.validate()?;
        let time = positive("the time T", self.time)?;
        let dt = positive("the time step Δt", self.dt.unwrap_or(time / 100.0))?;
        let spacing = positive(
            "the seed spacing",
            self.seed_spacing.unwrap_or(self.seed.size() / 8.0),
        )?;
        let max_edge = positive("--max-edge", self.max_edge.unwrap_or(2.0 * spacing))?;
        if max_edge < spacing {
            return Err(FlowError::BadOption(format!(
                "--max-edge {max_edge} is below the seed spacing {spacing}: the seed's own \
                 edges would need refining"
            )));
        }
        let density = positive("the density ρ₀", self.density)?;
        let max_density = positive("--max-density", self.max_density.unwrap_or(100.0 * density))?;
        if max_density < density {
            return Err(FlowError::BadOption(format!(
                "--max-density {max_density} is below the density {density}"
            )));
        }
        if let Advection::Adaptive { tol }
        | Advection::Rk4 {
            max_step: Some(tol),
        } = self.advection
        {
            positive("the integrator's step or tolerance", tol)?;
        }
        let n = self.frames.unwrap_or(1);
        if n == 0 || n > MAX_FRAMES {
            return Err(FlowError::BadOption(format!(
                "--frames must be 1 to {MAX_FRAMES}, not {n}"
            )));
        }
        let frame_times: Vec<f64> = if self.frames.is_some() {
            (1..=n).map(|k| time * k as f64 / n as f64).collect()
        } else {
            vec![time]
        };
        let steps = (time / dt).ceil();
        if steps > MAX_LAYERS as f64 {
            return Err(FlowError::BadOption(format!(
                "T/Δt = {steps} time steps; at most {MAX_LAYERS}"
            )));
        }
        let mut ages: Vec<f64> = (0..steps as usize)
            .map(|k| k as f64 * dt)
            .filter(|&a| a < time - 1e-9 * dt)
            .collect();
        ages.push(time);
        let mut extra: Vec<f64> = frame_times.clone();
        if let Some(p) = self.puffs {
            for &tf in &frame_times {
                let mut k = 0.0;
                while k * p.period < tf {
                    for r in [k * p.period, k * p.period + p.duration] {
                        if r > 0.0 && r < tf {
                            extra.push(tf - r);
                        }
                    }
                    k += 1.0;
                    if extra.len() > MAX_LAYERS {
                        return Err(FlowError::BadOption(format!(
                            "the puffs and frames need more than {MAX_LAYERS} time steps"
                        )));
                    }
                }
            }
        }
        ages.extend(extra);
        ages.sort_by(f64::total_cmp);
        // Cuts within 10⁻⁶·Δt of one another are one layer.
        let mut merged: Vec<f64> = Vec::with_capacity(ages.len());
        for a in ages {
            match merged.last_mut() {
                // T itself wins over a cut just before it.
                Some(l) if a - *l <= 1e-6 * dt => {
                    if a == time {
                        *l = time;
                    }
                }
                _ => merged.push(a),
            }
        }
        if merged.len() > MAX_LAYERS {
            return Err(FlowError::BadOption(format!(
                "the time steps, frames and puffs make {} layers; at most {MAX_LAYERS}",
                merged.len()
            )));
        }
        Ok(Resolved {
            time,
            spacing,
            max_edge,
            density,
            max_density,
            advection: self.advection,
            puffs: self.puffs,
            frame_times,
            ages: merged,
        })
    }
}

/// One cell of a state ([`FlowVolume::records_at`]).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct CellRecord {
    /// The age of the cell's younger layer.
    pub age: f64,
    /// ρ₀·V₀/V (clamped).
    pub density: f64,
    /// V.
    pub volume: f64,
}

/// A built flow volume: its traces and layers, cut into meshes at any frame time.
#[derive(Debug)]
pub struct FlowVolume {
    built: BuiltVolume,
    opts: Resolved,
    stats: FlowStats,
}

#[derive(Debug)]
struct BuiltVolume {
    ages: Vec<f64>,
    traces: Vec<build::Trace>,
    slabs: Vec<build::Slab>,
}

/// Builds the flow volume of `opts.seed` in `source` (a velocity field: time is its
/// parameter).
///
/// # Errors
/// [`FlowError::BadSeed`] for a degenerate seed, [`FlowError::SeedOutside`] naming the first
/// seed point outside the domain, [`FlowError::BadOption`] for bad times, spacings or
/// limits.
pub fn flow_volume<S: VectorSource>(
    source: &S,
    opts: &FlowVolumeOptions,
) -> Result<FlowVolume, FlowError> {
    flow_volume_with_progress(source, opts, &mut |_| {})
}

/// [`flow_volume`], reporting the fraction of T built after each layer.
///
/// # Errors
/// As [`flow_volume`].
pub fn flow_volume_with_progress<S: VectorSource>(
    source: &S,
    opts: &FlowVolumeOptions,
    progress: &mut dyn FnMut(f64),
) -> Result<FlowVolume, FlowError> {
    let start = Instant::now();
    let resolved = opts.resolve()?;
    let seed = opts.seed.triangulate(resolved.spacing)?;
    // Before any work: the unrefined volume's size (refinement only adds to it).
    let cells = 3.0 * seed.triangles.len() as f64 * (resolved.ages.len() - 1) as f64;
    if cells > build::MAX_CELLS as f64 {
        return Err(FlowError::BadOption(format!(
            "the flow volume would have at least {cells:.0} cells ({} seed triangles × {} \
             time steps × 3; at most {}): choose a larger --seed-spacing or --dt",
            seed.triangles.len(),
            resolved.ages.len() - 1,
            build::MAX_CELLS
        )));
    }
    let Built {
        ages,
        traces,
        slabs,
        mut stats,
    } = Builder::new(source, &resolved, &seed)?.run(progress)?;
    stats.traces = traces.len();
    let mut vol = FlowVolume {
        built: BuiltVolume {
            ages,
            traces,
            slabs,
        },
        opts: resolved,
        stats,
    };
    let t = vol.opts.time;
    let (mut cells, mut min_v, mut mass) = (0usize, f64::INFINITY, 0.0);
    for j in vol.slabs_at(t) {
        let slab = &vol.built.slabs[j];
        for (c, rho) in slab.cells.iter().zip(&slab.density) {
            let v = build::volume(c.map(|k| vol.position(k)));
            min_v = min_v.min(v);
            mass += rho * v;
        }
        cells += slab.cells.len();
    }
    vol.stats.cells = cells;
    vol.stats.min_cell_volume = if cells > 0 { min_v } else { 0.0 };
    vol.stats.mass = mass;
    vol.stats.seconds = start.elapsed().as_secs_f64();
    Ok(vol)
}

impl FlowVolume {
    /// What building it did.
    #[must_use]
    pub fn stats(&self) -> &FlowStats {
        &self.stats
    }

    /// The frame times: T, or T·k/N for N frames.
    #[must_use]
    pub fn frame_times(&self) -> &[f64] {
        &self.opts.frame_times
    }

    /// The ages of the layers (time since release), the seed's 0 first.
    #[must_use]
    pub fn ages(&self) -> &[f64] {
        &self.built.ages
    }

    fn position(&self, k: cells::Key) -> glam::DVec3 {
        self.built.traces[cells::trace_of(k) as usize].at(cells::layer_of(k))
    }

    /// The slabs present at time `t`: every layer of age ≤ t, and with puffs only the
    /// slabs whose smoke was released during a puff.
    fn slabs_at(&self, t: f64) -> Vec<usize> {
        let ages = &self.built.ages;
        let eps = 1e-9 * self.opts.time;
        (0..self.built.slabs.len())
            .filter(|&j| ages[j + 1] <= t + eps)
            .filter(|&j| {
                self.opts.puffs.is_none_or(|p| {
                    let r = t - 0.5 * (ages[j] + ages[j + 1]);
                    r >= 0.0 && r.rem_euclid(p.period) < p.duration
                })
            })
            .collect()
    }

    /// The cells of the state at time `t`, in the order of [`FlowVolume::mesh_at`]'s cells:
    /// the age of each one's younger layer, its density (f64, before the mesh's f32) and
    /// its volume.
    #[must_use]
    pub fn records_at(&self, t: f64) -> Vec<CellRecord> {
        let ages = &self.built.ages;
        self.slabs_at(t)
            .into_iter()
            .flat_map(|j| {
                let slab = &self.built.slabs[j];
                slab.cells
                    .iter()
                    .zip(&slab.density)
                    .map(move |(c, &density)| CellRecord {
                        age: ages[j],
                        density,
                        volume: build::volume(c.map(|k| self.position(k))),
                    })
            })
            .collect()
    }

    /// The state at T.
    ///
    /// # Errors
    /// As [`FlowVolume::mesh_at`].
    pub fn mesh(&self) -> Result<TetMesh, FlowError> {
        self.mesh_at(self.opts.time)
    }

    /// The state at time `t` (0 < t ≤ T): the cells of the smoke released in [0, t] (during
    /// puffs), numbered layer by layer; point field `age`, cell fields `density` and
    /// `release`.
    ///
    /// # Errors
    /// [`FlowError::BadOption`] for t outside (0, T]; [`FlowError::Mesh`] if the mesh is too
    /// large for 32-bit ids.
    pub fn mesh_at(&self, t: f64) -> Result<TetMesh, FlowError> {
        if !(t > 0.0 && t <= self.opts.time * (1.0 + 1e-12)) {
            return Err(FlowError::BadOption(format!(
                "a flow volume's state exists for 0 < t ≤ {}, not {t}",
                self.opts.time
            )));
        }
        let slabs = self.slabs_at(t);
        let mut keys: Vec<cells::Key> = slabs
            .iter()
            .flat_map(|&j| self.built.slabs[j].cells.iter().flatten().copied())
            .collect();
        keys.sort_unstable();
        keys.dedup();
        let id = |k: cells::Key| keys.binary_search(&k).unwrap_or(0) as u32;
        let points: Vec<[f64; 3]> = keys.iter().map(|&k| self.position(k).to_array()).collect();
        let ages = &self.built.ages;
        let age: Vec<f32> = keys
            .iter()
            .map(|&k| ages[cells::layer_of(k) as usize] as f32)
            .collect();
        let mut cells_out = Vec::new();
        let mut density = Vec::new();
        let mut release = Vec::new();
        for &j in &slabs {
            let slab = &self.built.slabs[j];
            for (c, rho) in slab.cells.iter().zip(&slab.density) {
                cells_out.push(c.map(id));
                density.push(*rho as f32);
                release.push((t - ages[j]) as f32);
            }
        }
        let mut mesh = TetMesh::new(points, cells_out)?;
        mesh.insert_point_field(Field::scalar("age", age)?)?;
        mesh.insert_cell_field(Field::scalar("density", density)?)?;
        mesh.insert_cell_field(Field::scalar("release", release)?)?;
        Ok(mesh)
    }
}

#[cfg(test)]
mod tests;
