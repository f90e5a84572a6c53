//! The run's constants a recording needs ([`Frame`]): what the writer
//! (`emit`) and the recording's summary (`summary`) share.

use tether_sim::ClassModel;

use super::options::Layout;
use tether_sim::Real;

/// The run's constants the recording needs.
pub(super) struct Frame {
    pub name: String,
    pub dim: usize,
    pub n: usize,
    pub layout: Layout,
    pub two_layer: bool,
    pub sensing_circles: bool,
    pub safety_radius: Real,
    pub sensing_radius: Real,
    pub virtual_sensing_radius: Real,
    pub epsilon: Vec<Real>,
    pub classes: Vec<ClassModel>,
    pub control_step: Real,
    pub duration: Real,
    pub every: u64,
}
