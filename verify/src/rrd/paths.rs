//! The recording's timeline and entity paths, one name each, so that the writer,
//! the tests and the book name the same paths.

/// The one timeline: simulation time, s (stored as a duration).
pub const TIMELINE: &str = "sim_time";

/// The static description: gains, radii, ε and its certificate, the verdict.
pub const SUMMARY: &str = "summary";

/// Text events: violations, deadlocks, the clock deadlock, arrivals, the closest
/// approach.
pub const EVENTS: &str = "events";

/// The team's least distance between two vehicles within R, m.
pub const LEAST_DISTANCE: &str = "plots/least_distance/team";

/// The safety radius r beside it, m.
pub const SAFETY_RADIUS: &str = "plots/least_distance/r";

/// Per-vehicle layout: vehicle `i`'s position q.
pub fn vehicle(i: usize) -> String {
    format!("vehicles/{i}/vehicle")
}

/// Per-vehicle layout: the circle (2-D) or sphere (3-D) of radius r/2 around q.
pub fn vehicle_safety(i: usize) -> String {
    format!("vehicles/{i}/vehicle/safety")
}

/// Per-vehicle layout: vehicle `i`'s whole path, static.
pub fn trail(i: usize) -> String {
    format!("vehicles/{i}/trail")
}

/// Per-vehicle layout: the virtual agent p (two-layer only).
pub fn virtual_agent(i: usize) -> String {
    format!("vehicles/{i}/virtual_agent")
}

/// Per-vehicle layout: the circle or sphere of radius ε around p.
pub fn virtual_epsilon(i: usize) -> String {
    format!("vehicles/{i}/virtual_agent/epsilon")
}

/// Per-vehicle layout: the circle or sphere of radius R_p around p (on demand).
pub fn virtual_sensing(i: usize) -> String {
    format!("vehicles/{i}/virtual_agent/sensing")
}

/// Per-vehicle layout: the desired point q^d(τ).
pub fn desired(i: usize) -> String {
    format!("vehicles/{i}/desired")
}

/// Per-vehicle layout: the desired trajectory over the run's duration in its own
/// clock, static (moving trajectories only).
pub fn desired_path(i: usize) -> String {
    format!("vehicles/{i}/desired/path")
}

/// Team layout: every vehicle's q, one instance per vehicle, drawn with radius r/2.
pub const TEAM_VEHICLES: &str = "team/vehicles";

/// Team layout: every virtual agent's p, drawn with radius ε.
pub const TEAM_VIRTUAL_AGENTS: &str = "team/virtual_agents";

/// Team layout: every virtual agent's p, drawn with radius R_p (on demand).
pub const TEAM_VIRTUAL_SENSING: &str = "team/virtual_agents/sensing";

/// Team layout: every desired point q^d(τ).
pub const TEAM_DESIRED: &str = "team/desired";

/// A per-vehicle scalar series.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Series {
    /// The distance to the nearest other vehicle, capped at R, m.
    NearestDistance,
    /// ‖q − p‖/ε (two-layer only).
    TrackingRatio,
    /// ‖q̇‖/v̄ (two-layer only).
    SpeedRatio,
    /// ‖u‖/μ, of the input held over the period that ends at the sample.
    InputRatio,
}

impl Series {
    /// Every series, in the order they are written.
    pub const ALL: [Series; 4] = [
        Series::NearestDistance,
        Series::TrackingRatio,
        Series::SpeedRatio,
        Series::InputRatio,
    ];

    /// The path segment naming the series.
    pub fn name(self) -> &'static str {
        match self {
            Series::NearestDistance => "nearest_distance",
            Series::TrackingRatio => "tracking_ratio",
            Series::SpeedRatio => "speed_ratio",
            Series::InputRatio => "input_ratio",
        }
    }

    /// Per-vehicle layout: vehicle `i`'s series.
    pub fn of_vehicle(self, i: usize) -> String {
        format!("plots/{}/{i}", self.name())
    }

    /// Team layout: the series of every vehicle, one instance per vehicle.
    pub fn of_team(self) -> String {
        format!("plots/{}/team", self.name())
    }
}
