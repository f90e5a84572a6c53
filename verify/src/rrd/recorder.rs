//! The recorder: an [`Observer`] that samples every `every`-th control period
//! into column buffers and sends them to the recording a block at a time.

use std::path::{Path, PathBuf};

use rerun::RecordingStream;
use tether_sim::neighbours::{NeighbourGrid, Pair};
use tether_sim::trajectory::Trajectory;
use tether_sim::{
    Agent, BuiltScenario, Controller, Hypotheses, Observer, Real, RunReport, SimRun, Simulation,
    Vector,
};

use super::emit;
use super::frame::Frame;
use super::options::{Layout, RecordingSummary, RrdError, RrdOptions};

/// Vehicle-samples buffered before a block is sent (bounds the recorder's memory:
/// about 100 bytes each).
const BLOCK: usize = 1 << 20;

/// A Rerun recording of one run, written while it runs: attach it to
/// [`SimRun::run_observed`] (it observes 2-D and 3-D runs alike), then call
/// [`RrdRecorder::finish`] with the report.
pub struct RrdRecorder {
    inner: Dims,
}

enum Dims {
    Two(Buffer<2>),
    Three(Buffer<3>),
}

impl RrdRecorder {
    /// Creates the file at `path` (which [`check_output_path`](super::check_output_path)
    /// can test first) and logs the static geometry of `run`, which must not have
    /// run yet.
    pub fn create(run: &SimRun, path: &Path, options: &RrdOptions) -> Result<Self, RrdError> {
        let inner = match &run.simulation {
            BuiltScenario::Two(s) => Dims::Two(Buffer::new(s, run, path, options)?),
            BuiltScenario::Three(s) => Dims::Three(Buffer::new(s, run, path, options)?),
        };
        Ok(Self { inner })
    }

    /// How many control periods a sample stands for.
    pub fn every(&self) -> u64 {
        match &self.inner {
            Dims::Two(b) => b.every,
            Dims::Three(b) => b.every,
        }
    }

    /// Logs the closest approach, the events, the trails and the summary with the
    /// run's `report`, closes the file and says what it holds.
    pub fn finish(
        self,
        report: &RunReport,
        hypotheses: &Hypotheses,
    ) -> Result<RecordingSummary, RrdError> {
        match self.inner {
            Dims::Two(b) => b.finish(report, hypotheses),
            Dims::Three(b) => b.finish(report, hypotheses),
        }
    }
}

impl Observer<2> for RrdRecorder {
    fn on_start(&mut self, t: Real, agents: &[Agent<2>]) {
        if let Dims::Two(b) = &mut self.inner {
            b.sample(t, agents, None);
        }
    }

    fn on_tick(&mut self, t: Real, agents: &[Agent<2>], inputs: &[Vector<2>]) {
        if let Dims::Two(b) = &mut self.inner {
            b.tick(t, agents, inputs);
        }
    }
}

impl Observer<3> for RrdRecorder {
    fn on_start(&mut self, t: Real, agents: &[Agent<3>]) {
        if let Dims::Three(b) = &mut self.inner {
            b.sample(t, agents, None);
        }
    }

    fn on_tick(&mut self, t: Real, agents: &[Agent<3>], inputs: &[Vector<3>]) {
        if let Dims::Three(b) = &mut self.inner {
            b.tick(t, agents, inputs);
        }
    }
}

/// The per-vehicle constants the samples are divided by, and the columns of the
/// block not yet sent.
struct Buffer<const D: usize> {
    rec: RecordingStream,
    path: PathBuf,
    frame: Frame,
    every: u64,
    ticks: u64,
    trajectories: Vec<Trajectory<D>>,
    epsilon: Vec<Real>,
    speed_bound: Vec<Real>,
    accel_bound: Vec<Real>,
    // The block: per sample, then per sample and vehicle (sample-major).
    times: Vec<Real>,
    least: Vec<Real>,
    q: Vec<f32>,
    p: Vec<f32>,
    desired: Vec<f32>,
    nearest: Vec<Real>,
    tracking: Vec<Real>,
    speed: Vec<Real>,
    input_times: Vec<Real>,
    input: Vec<Real>,
    /// Per vehicle, every sampled q (per-vehicle layout only).
    trails: Vec<Vec<f32>>,
    samples: u64,
    last_time: Real,
    grid: NeighbourGrid,
    pairs: Vec<Pair>,
    points: Vec<Vector<D>>,
    error: Option<RrdError>,
}

impl<const D: usize> Buffer<D> {
    fn new(
        s: &Simulation<D>,
        run: &SimRun,
        path: &Path,
        options: &RrdOptions,
    ) -> Result<Self, RrdError> {
        let settings = s.settings();
        let n = s.agents().len();
        let steps = (settings.duration / settings.control_step).round() as u64;
        let every = options.every_for(n, steps, settings.control_step)?;
        let class = |i: usize| &s.classes()[s.class_of(i)];
        let layout = if n <= options.per_vehicle_limit {
            Layout::PerVehicle
        } else {
            Layout::Team
        };
        let frame = Frame {
            name: run.name.clone(),
            dim: D,
            n,
            layout,
            two_layer: settings.controller == Controller::TwoLayer,
            sensing_circles: options.virtual_sensing,
            safety_radius: settings.safety_radius,
            sensing_radius: settings.sensing_radius,
            virtual_sensing_radius: settings.virtual_sensing_radius,
            epsilon: (0..n).map(|i| class(i).epsilon).collect(),
            classes: s.classes().to_vec(),
            control_step: settings.control_step,
            duration: settings.duration,
            every,
        };
        let rec = emit::open(path, &frame)?;
        let trajectories = s.trajectories().to_vec();
        emit::static_geometry(&rec, &frame, &trajectories).map_err(|e| RrdError::write(path, e))?;
        Ok(Self {
            rec,
            path: path.to_owned(),
            every,
            ticks: 0,
            epsilon: frame.epsilon.clone(),
            speed_bound: (0..n).map(|i| class(i).tracker.speed_bound).collect(),
            accel_bound: (0..n).map(|i| class(i).accel_bound).collect(),
            trajectories,
            frame,
            times: Vec::new(),
            least: Vec::new(),
            q: Vec::new(),
            p: Vec::new(),
            desired: Vec::new(),
            nearest: Vec::new(),
            tracking: Vec::new(),
            speed: Vec::new(),
            input_times: Vec::new(),
            input: Vec::new(),
            trails: match layout {
                Layout::PerVehicle => vec![Vec::new(); n],
                Layout::Team => Vec::new(),
            },
            samples: 0,
            last_time: 0.0,
            grid: NeighbourGrid::new(),
            pairs: Vec::new(),
            points: Vec::new(),
            error: None,
        })
    }

    fn tick(&mut self, t: Real, agents: &[Agent<D>], inputs: &[Vector<D>]) {
        self.ticks += 1;
        if self.ticks.is_multiple_of(self.every) {
            self.sample(t, agents, Some(inputs));
        }
    }

    /// One sample at `t`; `inputs` are those held over the period ending at `t`
    /// (none at the start).
    fn sample(&mut self, t: Real, agents: &[Agent<D>], inputs: Option<&[Vector<D>]>) {
        if self.error.is_some() {
            return;
        }
        let r_big = self.frame.sensing_radius;
        self.times.push(t);
        self.last_time = t;
        self.samples += 1;
        // Nearest neighbours within R (capped at R), from the sim's own grid search.
        self.points.clear();
        self.points.extend(agents.iter().map(|a| a.position));
        self.grid.pairs_within(&self.points, r_big, &mut self.pairs);
        let base = self.nearest.len();
        self.nearest.resize(base + agents.len(), r_big);
        let mut least = r_big;
        for &(i, j) in &self.pairs {
            let d = (self.points[i as usize] - self.points[j as usize]).norm();
            let (i, j) = (base + i as usize, base + j as usize);
            self.nearest[i] = self.nearest[i].min(d);
            self.nearest[j] = self.nearest[j].min(d);
            least = least.min(d);
        }
        self.least.push(least);
        for (i, a) in agents.iter().enumerate() {
            let (goal, _) = self.trajectories[i].sample(a.clock);
            push(&mut self.q, &a.position);
            push(&mut self.p, &a.virtual_position);
            push(&mut self.desired, &goal);
            if let Some(trail) = self.trails.get_mut(i) {
                push(trail, &a.position);
            }
            self.tracking.push(a.tracking_error() / self.epsilon[i]);
            self.speed.push(a.velocity.norm() / self.speed_bound[i]);
        }
        if let Some(inputs) = inputs {
            self.input_times.push(t);
            self.input.extend(
                inputs
                    .iter()
                    .zip(&self.accel_bound)
                    .map(|(u, mu)| u.norm() / mu),
            );
        }
        if self.q.len() / D >= BLOCK {
            self.send_block();
        }
    }

    /// Sends the buffered block and empties it.
    fn send_block(&mut self) {
        if self.error.is_some() || self.times.is_empty() {
            return;
        }
        let block = emit::Block {
            times: &self.times,
            least: &self.least,
            q: &self.q,
            p: &self.p,
            desired: &self.desired,
            nearest: &self.nearest,
            tracking: &self.tracking,
            speed: &self.speed,
            input_times: &self.input_times,
            input: &self.input,
        };
        if let Err(e) = emit::block(&self.rec, &self.frame, &block) {
            self.error = Some(RrdError::write(&self.path, e));
        }
        for v in [
            &mut self.times,
            &mut self.least,
            &mut self.nearest,
            &mut self.tracking,
            &mut self.speed,
            &mut self.input_times,
            &mut self.input,
        ] {
            v.clear();
        }
        for v in [&mut self.q, &mut self.p, &mut self.desired] {
            v.clear();
        }
    }

    fn finish(
        mut self,
        report: &RunReport,
        hypotheses: &Hypotheses,
    ) -> Result<RecordingSummary, RrdError> {
        self.send_block();
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        let path = self.path.clone();
        let write = |e| RrdError::write(&path, e);
        emit::closing(&self.rec, &self.frame, &self.trails, report, hypotheses).map_err(write)?;
        self.rec
            .flush_blocking()
            .map_err(|e| RrdError::write(&path, e.to_string()))?;
        // Dropping the last handle closes the file (its footer written).
        drop(self.rec);
        let bytes = std::fs::metadata(&path)
            .map_err(|e| RrdError::write(&path, e.to_string()))?
            .len();
        let f = &self.frame;
        Ok(RecordingSummary {
            path,
            bytes,
            samples: self.samples,
            every: self.every,
            rate: 1.0 / (f.control_step * self.every as Real),
            layout: f.layout,
            vehicles: f.n,
            last_time: self.last_time,
        })
    }
}

/// Appends `v` to a flat f32 buffer (Rerun's positions are single precision).
fn push<const D: usize>(out: &mut Vec<f32>, v: &Vector<D>) {
    out.extend(v.iter().map(|&x| x as f32));
}
