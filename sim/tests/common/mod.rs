//! What the campaign tests share.

/// The base scenario of the test campaigns: a two-vehicle swap, short (6 s at
/// 500 Hz, about 10 ms a run).
pub const BASE: &str = r#"
name = "swap"
duration = 6.0
control_rate = 500.0
[radii]
safety = 0.3
sensing = 0.35
epsilon = "paper-rule"
[[class]]
name = "rotorcraft"
accel_bound = 12.5
planner_speed = 0.5
alpha = 8.9
beta = 80.0
[[vehicle]]
start = [-1.0, 0.0]
goal = [1.0, 0.0]
[[vehicle]]
start = [1.0, 0.0]
goal = [-1.0, 0.0]
"#;
