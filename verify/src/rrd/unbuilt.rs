//! The recorder of a Tether built without Rerun (`--no-default-features`): it
//! cannot be made, so every recording is refused with [`RrdError::NotBuilt`], and
//! nothing is written.

use std::path::Path;

use tether_sim::{Agent, Hypotheses, Observer, Real, RunReport, SimRun, Vector};

use super::options::{RecordingSummary, RrdError, RrdOptions};

/// A Rerun recording of one run: in this build, a type with no value.
pub enum RrdRecorder {}

impl RrdRecorder {
    /// Refuses: this build has no Rerun writer.
    pub fn create(_run: &SimRun, _path: &Path, _options: &RrdOptions) -> Result<Self, RrdError> {
        Err(RrdError::NotBuilt)
    }

    /// How many control periods a sample stands for (never called: no recorder
    /// exists in this build).
    pub fn every(&self) -> u64 {
        match *self {}
    }

    /// Closes the recording (never called: no recorder exists in this build).
    pub fn finish(
        self,
        _report: &RunReport,
        _hypotheses: &Hypotheses,
    ) -> Result<RecordingSummary, RrdError> {
        match self {}
    }
}

impl<const D: usize> Observer<D> for RrdRecorder {
    fn on_tick(&mut self, _t: Real, _agents: &[Agent<D>], _inputs: &[Vector<D>]) {
        match *self {}
    }
}
