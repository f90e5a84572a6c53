//! How a recording is made ([`RrdOptions`], [`Layout`]), what it reports
//! ([`RecordingSummary`]) and why it can fail ([`RrdError`]): shared by the writer,
//! the recorder and the functions that record a run.

use std::path::PathBuf;

use tether_sim::Real;

/// The default budget of vehicle-samples (vehicles × samples) of a recording:
/// about 60 MB.
pub const DEFAULT_BUDGET: u64 = 1_000_000;

/// How often a recording samples the run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum LogRate {
    /// Every control period, unless vehicles × samples would pass
    /// [`DEFAULT_BUDGET`]: then every k-th, with k the least that stays within it.
    #[default]
    Auto,
    /// This many samples per second of simulated time, Hz: every
    /// `round(control rate / Hz)`-th period (at least every period).
    Hz(Real),
}

/// How a run is recorded.
#[derive(Debug, Clone, PartialEq)]
pub struct RrdOptions {
    /// The sampling rate.
    pub rate: LogRate,
    /// Also draw R_p around every virtual agent.
    pub virtual_sensing: bool,
    /// Teams up to this size get one entity path per vehicle; larger ones one
    /// entity per role (see the module docs).
    pub per_vehicle_limit: usize,
}

impl Default for RrdOptions {
    fn default() -> Self {
        Self {
            rate: LogRate::Auto,
            virtual_sensing: false,
            per_vehicle_limit: 64,
        }
    }
}

impl RrdOptions {
    /// The periods a sample stands for, for `n` vehicles over `steps` periods of
    /// `control_step` s.
    pub fn every_for(&self, n: usize, steps: u64, control_step: Real) -> Result<u64, RrdError> {
        match self.rate {
            LogRate::Auto => {
                let samples = DEFAULT_BUDGET / (n.max(1) as u64);
                Ok(steps.div_ceil(samples.max(2) - 1).max(1))
            }
            LogRate::Hz(hz) if hz.is_finite() && hz > 0.0 => {
                let k = (1.0 / (hz * control_step)).round();
                Ok(if k.is_finite() && k >= 1.0 {
                    k.min(u64::MAX as Real) as u64
                } else {
                    1
                })
            }
            LogRate::Hz(hz) => Err(RrdError::Rate(hz)),
        }
    }
}

/// How a recording is laid out (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Layout {
    /// A path per vehicle.
    PerVehicle,
    /// An entity per role, an instance per vehicle.
    Team,
}

/// What a recording holds.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RecordingSummary {
    /// The file.
    pub path: PathBuf,
    /// Its size, bytes.
    pub bytes: u64,
    /// Samples taken (t = 0 included).
    pub samples: u64,
    /// Control periods a sample stands for.
    pub every: u64,
    /// Samples per second of simulated time, Hz.
    pub rate: Real,
    /// The layout.
    pub layout: Layout,
    /// Vehicles.
    pub vehicles: usize,
    /// The last sample's time, s.
    pub last_time: Real,
}

impl RecordingSummary {
    /// One line for a user: path, size, samples.
    pub fn describe(&self) -> String {
        format!(
            "{}: {}, {} samples of {} vehicles at {} Hz, to t = {} s (open with `rerun {}`)",
            self.path.display(),
            human_bytes(self.bytes),
            self.samples,
            self.vehicles,
            round4(self.rate),
            round4(self.last_time),
            self.path.display()
        )
    }
}

/// `x` to four decimals, without trailing zeros (1000, 9.8039).
fn round4(x: Real) -> Real {
    (x * 1e4).round() / 1e4
}

/// `bytes` with a binary prefix.
fn human_bytes(bytes: u64) -> String {
    let b = bytes as f64;
    if b < 1024.0 {
        format!("{bytes} B")
    } else if b < 1024.0 * 1024.0 {
        format!("{:.1} KiB", b / 1024.0)
    } else {
        format!("{:.1} MiB", b / (1024.0 * 1024.0))
    }
}

/// What can go wrong writing a recording.
#[derive(Debug, thiserror::Error)]
pub enum RrdError {
    /// The output path cannot be a recording.
    #[error("invalid recording path `{}`: {reason}", path.display())]
    Path {
        /// The path.
        path: PathBuf,
        /// Why, and what to give instead.
        reason: String,
    },
    /// The file could not be created.
    #[error("cannot create the recording `{}`: {reason}", path.display())]
    Create {
        /// The path.
        path: PathBuf,
        /// Rerun's or the system's message.
        reason: String,
    },
    /// Writing failed.
    #[error("writing the recording `{}` failed: {reason}", path.display())]
    Write {
        /// The path.
        path: PathBuf,
        /// Rerun's or the system's message.
        reason: String,
    },
    /// A logging rate that is not a positive number.
    #[error("invalid logging rate {0} Hz: give a positive number of samples per second")]
    Rate(Real),
    /// The scenario could not be built.
    #[error(transparent)]
    Scenario(#[from] tether_sim::ScenarioError),
    /// This Tether was built without Rerun.
    #[error(
        "this tether was built without Rerun (without its default cargo feature `rerun`), so it \
         cannot write recordings: rebuild it with the default features (`cargo install --path \
         .`), or leave out the recording flag"
    )]
    NotBuilt,
    /// A campaign's run that does not run (refused by the campaign's policy).
    #[error("run {run} does not run: {reason}")]
    Refused {
        /// The run's index.
        run: u64,
        /// Why.
        reason: String,
    },
}

impl RrdError {
    #[cfg(feature = "rerun")]
    pub(super) fn write(path: &std::path::Path, reason: impl Into<String>) -> Self {
        Self::Write {
            path: path.to_owned(),
            reason: reason.into(),
        }
    }
}
