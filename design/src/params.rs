//! The parameter model: vehicle classes and teams, validated once when built.
//!
//! Raw, deserialisable forms ([`ClassParams`], [`TeamConfig`]) carry whatever the
//! user wrote; the validated forms ([`VehicleClass`], [`Team`]) can only be built
//! through constructors that check every field and name it in the error.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::Real;
use crate::bound::Bound;
use crate::error::{DesignError, ParamError};
use crate::printing::Shown;

/// The default smoothing constant σ of the planner (7), as in the paper.
pub const DEFAULT_SIGMA: Real = 1.0;
/// The default deadlock perturbation γ of the planner (7), as in the paper's Sec. VI.
pub const DEFAULT_GAMMA: Real = 0.05;

/// One vehicle class as written by the user (not yet validated).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClassParams {
    /// μ, the bound on the control input ‖u‖, m/s². Must exceed Δ.
    pub accel_bound: Real,
    /// Δ, the bound on the disturbance ‖d‖, m/s². Zero means no disturbance.
    pub disturbance_bound: Real,
    /// v^d, the bound on the desired velocity ‖q̇^d‖, m/s (zero for fixed goals).
    pub desired_speed_bound: Real,
    /// ρ, the planner speed of (7): `‖ṗ − q̇^d‖ < ρ`, m/s.
    pub planner_speed: Real,
    /// σ, the smoothing constant of the normalised gradient in (7), m.
    #[serde(default = "default_sigma")]
    pub sigma: Real,
    /// γ, the size of the deadlock perturbation η in (7), m.
    #[serde(default = "default_gamma")]
    pub gamma: Real,
}

fn default_sigma() -> Real {
    DEFAULT_SIGMA
}

fn default_gamma() -> Real {
    DEFAULT_GAMMA
}

/// A validated vehicle class: every field finite, `0 ≤ Δ < μ`, `ρ > 0`, `σ > 0`,
/// `γ ≥ 0`, `v^d ≥ 0`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(transparent)]
pub struct VehicleClass {
    params: ClassParams,
}

/// Checks that a name (of a class, a scenario, a campaign) holds no control
/// characters: names are printed, and an escape sequence in one would reach the
/// terminal. The message shows the name escaped.
pub fn check_name(field: &str, name: &str) -> Result<(), ParamError> {
    if name.chars().any(char::is_control) {
        return Err(ParamError::new(
            field,
            format!("\"{}\"", name.escape_debug()),
            "a name may not hold control characters (escape sequences, newlines, tabs)",
        ));
    }
    Ok(())
}

/// Checks that `value` is finite and satisfies `ok`, naming `field` otherwise.
fn check(field: &str, value: Real, ok: bool, rule: &str) -> Result<(), ParamError> {
    if !value.is_finite() {
        return Err(ParamError::new(
            field,
            Shown(value),
            "must be a finite number",
        ));
    }
    if !ok {
        return Err(ParamError::new(field, Shown(value), rule));
    }
    Ok(())
}

impl VehicleClass {
    /// Validates a class; `prefix` (e.g. `class[0].`) is prepended to field names in
    /// errors.
    pub fn new(params: ClassParams, prefix: &str) -> Result<Self, ParamError> {
        let f = |name: &str| format!("{prefix}{name}");
        let p = &params;
        check(
            &f("accel_bound"),
            p.accel_bound,
            p.accel_bound > 0.0,
            "the acceleration bound μ must be positive (m/s²)",
        )?;
        check(
            &f("disturbance_bound"),
            p.disturbance_bound,
            p.disturbance_bound >= 0.0,
            "the disturbance bound Δ must be zero or positive (m/s²)",
        )?;
        if p.disturbance_bound >= p.accel_bound {
            return Err(ParamError::new(
                &f("disturbance_bound"),
                Shown(p.disturbance_bound),
                format!(
                    "the control must overcome the disturbance: need Δ < μ = {} (m/s²)",
                    Shown(p.accel_bound)
                ),
            ));
        }
        check(
            &f("desired_speed_bound"),
            p.desired_speed_bound,
            p.desired_speed_bound >= 0.0,
            "the desired-speed bound v^d must be zero (fixed goals) or positive (m/s)",
        )?;
        check(
            &f("planner_speed"),
            p.planner_speed,
            p.planner_speed > 0.0,
            "the planner speed ρ must be positive (m/s)",
        )?;
        check(
            &f("sigma"),
            p.sigma,
            p.sigma > 0.0,
            "σ must be positive (m); the paper uses 1",
        )?;
        check(
            &f("gamma"),
            p.gamma,
            p.gamma >= 0.0,
            "γ must be zero (no perturbation) or positive (m)",
        )?;
        Ok(Self { params })
    }

    /// The validated parameters.
    pub fn params(&self) -> &ClassParams {
        &self.params
    }

    /// μ, m/s².
    pub fn accel_bound(&self) -> Real {
        self.params.accel_bound
    }

    /// Δ, m/s².
    pub fn disturbance_bound(&self) -> Real {
        self.params.disturbance_bound
    }

    /// ω = v^d + ρ, the bound on the virtual agent's speed ‖ṗ‖, m/s.
    pub fn virtual_speed_bound(&self) -> Real {
        self.params.desired_speed_bound + self.params.planner_speed
    }

    /// A class with σ and γ at their defaults, for tests: panics on an invalid one.
    #[cfg(test)]
    pub(crate) fn for_test(mu: Real, delta: Real, vd: Real, rho: Real) -> Self {
        Self::new(
            ClassParams {
                accel_bound: mu,
                disturbance_bound: delta,
                desired_speed_bound: vd,
                planner_speed: rho,
                sigma: DEFAULT_SIGMA,
                gamma: DEFAULT_GAMMA,
            },
            "",
        )
        .expect("a valid test class")
    }

    /// A copy with another planner speed ρ (validated).
    pub fn with_planner_speed(&self, planner_speed: Real) -> Result<Self, ParamError> {
        Self::new(
            ClassParams {
                planner_speed,
                ..self.params
            },
            "",
        )
    }

    /// A copy with another disturbance bound Δ (validated): the class a sampled
    /// loop is designed as (see `sampling`).
    pub fn with_disturbance_bound(&self, disturbance_bound: Real) -> Result<Self, ParamError> {
        Self::new(
            ClassParams {
                disturbance_bound,
                ..self.params
            },
            "",
        )
    }

    /// A copy with another acceleration bound μ (validated).
    pub fn with_accel_bound(&self, accel_bound: Real) -> Result<Self, ParamError> {
        Self::new(
            ClassParams {
                accel_bound,
                ..self.params
            },
            "",
        )
    }
}

/// The space the team moves in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "u8", into = "u8")]
pub enum Dimension {
    /// The plane, n = 2.
    Two,
    /// Space, n = 3.
    Three,
}

impl Dimension {
    /// n as a number.
    pub fn n(self) -> u32 {
        match self {
            Self::Two => 2,
            Self::Three => 3,
        }
    }
}

impl TryFrom<u8> for Dimension {
    type Error = String;
    fn try_from(n: u8) -> Result<Self, String> {
        match n {
            2 => Ok(Self::Two),
            3 => Ok(Self::Three),
            _ => Err(format!("dimension must be 2 or 3, not {n}")),
        }
    }
}

impl From<Dimension> for u8 {
    fn from(d: Dimension) -> u8 {
        d.n() as u8
    }
}

/// How a vehicle learns where its neighbours are, which sets the virtual radii.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Variant {
    /// Virtual positions p_j are communicated: `r_p = r + 2 max ε`.
    #[default]
    Communicated,
    /// Vehicle positions q_j are sensed: `r_p = r + 3 max ε`.
    Sensed,
}

impl Variant {
    /// The multiple of max ε added to r to get r_p.
    pub fn avoidance_inflation(self) -> Real {
        match self {
            Self::Communicated => 2.0,
            Self::Sensed => 3.0,
        }
    }

    /// The multiple of max ε that R must exceed r by, so that `R_p > r_p`
    /// with `R_p = R − 2 max ε` (the paper's definition, kept in both variants).
    pub fn sensing_inflation(self) -> Real {
        self.avoidance_inflation() + 2.0
    }
}

/// The tracker gains (8) and the proof's window parameter λ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Gains {
    /// α, the derivative (velocity) gain, 1/s.
    pub alpha: Real,
    /// β, the proportional (position) gain, 1/s².
    pub beta: Real,
    /// λ = α δ, the proof's window length in units of 1/α, dimensionless.
    pub lambda: Real,
}

impl Gains {
    /// Validates that α, β and λ are finite and positive.
    pub fn new(alpha: Real, beta: Real, lambda: Real) -> Result<Self, ParamError> {
        for (field, value, what) in [
            ("alpha", alpha, "the derivative gain α (1/s)"),
            ("beta", beta, "the proportional gain β (1/s²)"),
            ("lambda", lambda, "the window λ (dimensionless)"),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ParamError::new(
                    field,
                    Shown(value),
                    format!("{what} must be a finite positive number"),
                ));
            }
        }
        Ok(Self {
            alpha,
            beta,
            lambda,
        })
    }
}

/// Given gains of a class, as written in a team file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainsConfig {
    /// α, 1/s.
    pub alpha: Real,
    /// β, 1/s².
    pub beta: Real,
    /// λ, dimensionless. When absent, the best λ for (α, β) is searched.
    pub lambda: Option<Real>,
    /// Δ_d, m/s²: the disturbance bound the gains and the tracker's saturation
    /// levels are designed for (at least Δ; default Δ). With `--control-rate`, the
    /// hold is covered only if Δ_d ≥ Δ + δ_h.
    #[serde(default)]
    pub design_disturbance_bound: Option<Real>,
}

/// A class entry of a team file.
///
/// The fields of [`ClassParams`] are spelled out rather than `#[serde(flatten)]`ed:
/// serde cannot combine `flatten` with `deny_unknown_fields`, and unknown keys must be
/// errors. (The sim crate's scenario classes do the same, for the same reason.)
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClassConfig {
    /// A name for reports; defaults to `class-<index>`.
    pub name: Option<String>,
    /// How many vehicles of this class (at least 1).
    #[serde(default = "default_count")]
    pub count: u64,
    /// μ, m/s².
    pub accel_bound: Real,
    /// Δ, m/s².
    pub disturbance_bound: Real,
    /// v^d, m/s.
    pub desired_speed_bound: Real,
    /// ρ, m/s.
    pub planner_speed: Real,
    /// σ, m.
    #[serde(default = "default_sigma")]
    pub sigma: Real,
    /// γ, m.
    #[serde(default = "default_gamma")]
    pub gamma: Real,
    /// Gains to analyse instead of optimising.
    pub gains: Option<GainsConfig>,
    /// v₀, m/s: a bound on the initial speed ‖q̇(0)‖ of the class's vehicles
    /// (default 0: they start at rest). The peak certificate is evaluated for it;
    /// Prop. 1 needs it at most v̄.
    #[serde(default)]
    pub initial_speed: Real,
}

fn default_count() -> u64 {
    1
}

impl ClassConfig {
    /// The class's design parameters (not yet validated): the fields this serde
    /// copy of [`ClassParams`] shares with it (a test checks that they are all).
    pub fn params(&self) -> ClassParams {
        ClassParams {
            accel_bound: self.accel_bound,
            disturbance_bound: self.disturbance_bound,
            desired_speed_bound: self.desired_speed_bound,
            planner_speed: self.planner_speed,
            sigma: self.sigma,
            gamma: self.gamma,
        }
    }
}

/// A team file as written by the user (not yet validated).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TeamConfig {
    /// r, the safety (avoidance) radius, m.
    pub safety_radius: Real,
    /// R, the sensing/communication radius, m (optional: the design reports the least one).
    pub sensing_radius: Option<Real>,
    /// n, 2 or 3.
    #[serde(default = "default_dimension")]
    pub dimension: Dimension,
    /// How neighbours are perceived.
    #[serde(default)]
    pub variant: Variant,
    /// Which certificates may bound ‖q − p‖, and so which gains are optimal:
    /// `"prop3"`, `"peak"` or `"best"` (absent: the command's `--bound`, `best` by
    /// default).
    #[serde(default)]
    pub bound: Option<Bound>,
    /// The vehicle classes.
    #[serde(rename = "class")]
    pub classes: Vec<ClassConfig>,
}

fn default_dimension() -> Dimension {
    Dimension::Two
}

/// A validated class of a team.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TeamClass {
    /// The class name.
    pub name: String,
    /// How many vehicles.
    pub count: u64,
    /// The vehicle class.
    pub vehicle: VehicleClass,
    /// Given gains (α, β) and optionally λ, validated positive.
    pub gains: Option<(Real, Real, Option<Real>)>,
    /// Δ_d of the given gains, m/s² (`None`: the class's Δ).
    pub design_disturbance: Option<Real>,
    /// v₀, the bound on the initial speed ‖q̇(0)‖ of its vehicles, m/s (0: at
    /// rest), validated finite and non-negative.
    pub initial_speed: Real,
}

/// A validated team.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Team {
    /// r, m.
    pub safety_radius: Real,
    /// R, m, validated `> r` when present.
    pub sensing_radius: Option<Real>,
    /// n.
    pub dimension: Dimension,
    /// Communicated or sensed.
    pub variant: Variant,
    /// At least one class.
    pub classes: Vec<TeamClass>,
    /// The team file's `bound`, when it names one.
    pub bound: Option<Bound>,
}

impl Team {
    /// Validates a team from its parts: `r > 0`, `R > r` when given, at least one
    /// class, and positive given gains.
    pub fn new(
        safety_radius: Real,
        sensing_radius: Option<Real>,
        dimension: Dimension,
        variant: Variant,
        classes: Vec<TeamClass>,
    ) -> Result<Self, ParamError> {
        check(
            "safety_radius",
            safety_radius,
            safety_radius > 0.0,
            "the safety radius r must be positive (m)",
        )?;
        if let Some(big_r) = sensing_radius {
            check(
                "sensing_radius",
                big_r,
                big_r > safety_radius,
                &format!(
                    "the sensing radius R must exceed the safety radius r = {} m \
                     (leave it out to get the least certified R)",
                    Shown(safety_radius)
                ),
            )?;
        }
        if classes.is_empty() {
            return Err(ParamError::new(
                "class",
                "[]",
                "a team needs at least one [[class]] table",
            ));
        }
        for (k, c) in classes.iter().enumerate() {
            check_name(&format!("class[{k}].name"), &c.name)?;
            if c.name.trim().is_empty() {
                return Err(ParamError::new(
                    &format!("class[{k}].name"),
                    format!("{:?}", c.name),
                    format!("a class needs a name (leave `name` out for `class-{k}`)"),
                ));
            }
            if classes[..k].iter().any(|o| o.name == c.name) {
                return Err(ParamError::new(
                    &format!("class[{k}].name"),
                    &c.name,
                    "is used by an earlier class: give each class its own name",
                ));
            }
            if c.count == 0 {
                return Err(ParamError::new(
                    &format!("class[{k}].count"),
                    0,
                    "a class needs at least one vehicle",
                ));
            }
            check(
                &format!("class[{k}].initial_speed"),
                c.initial_speed,
                c.initial_speed.is_finite() && c.initial_speed >= 0.0,
                "the initial-speed bound v₀ must be finite, zero (at rest) or positive (m/s)",
            )?;
            if let Some((alpha, beta, lambda)) = c.gains {
                Gains::new(alpha, beta, lambda.unwrap_or(1.0)).map_err(|e| ParamError {
                    field: format!("class[{k}].gains.{}", e.field),
                    ..e
                })?;
            }
        }
        Ok(Self {
            safety_radius,
            sensing_radius,
            dimension,
            variant,
            classes,
            bound: None,
        })
    }

    /// Validates a team file's content.
    pub fn from_config(config: TeamConfig) -> Result<Self, ParamError> {
        let mut classes = Vec::with_capacity(config.classes.len());
        for (k, c) in config.classes.into_iter().enumerate() {
            let vehicle = VehicleClass::new(c.params(), &format!("class[{k}]."))?;
            let design_disturbance = c.gains.and_then(|g| g.design_disturbance_bound);
            if let Some(dd) = design_disturbance {
                let delta = vehicle.disturbance_bound();
                check(
                    &format!("class[{k}].gains.design_disturbance_bound"),
                    dd,
                    dd >= delta,
                    &format!(
                        "Δ_d must be at least the class's disturbance bound Δ = {} (m/s²)",
                        Shown(delta)
                    ),
                )?;
            }
            classes.push(TeamClass {
                name: c.name.unwrap_or_else(|| format!("class-{k}")),
                count: c.count,
                vehicle,
                gains: c.gains.map(|g| (g.alpha, g.beta, g.lambda)),
                design_disturbance,
                initial_speed: c.initial_speed,
            });
        }
        let mut team = Self::new(
            config.safety_radius,
            config.sensing_radius,
            config.dimension,
            config.variant,
            classes,
        )?;
        team.bound = config.bound;
        Ok(team)
    }

    /// Parses and validates a team from TOML text; `path` names it in errors.
    pub fn from_toml_str(text: &str, path: &Path) -> Result<Self, DesignError> {
        let config: TeamConfig = toml::from_str(text).map_err(|e| DesignError::Parse {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
        Ok(Self::from_config(config)?)
    }

    /// Reads, parses and validates a team file.
    pub fn load(path: &Path) -> Result<Self, DesignError> {
        let text = crate::input::read_input(path).map_err(|error| DesignError::Read {
            path: path.to_owned(),
            error,
        })?;
        Self::from_toml_str(&text, path)
    }

    /// The total number of vehicles (saturating at `u64::MAX`: counts are the user's).
    pub fn vehicle_count(&self) -> u64 {
        self.classes
            .iter()
            .fold(0, |n: u64, c| n.saturating_add(c.count))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_team_class_carries_exactly_the_class_fields() {
        // `ClassConfig` adds a name, a count and gains to `ClassParams` (flatten
        // cannot refuse unknown keys): its other fields, read back as `ClassParams`
        // (which refuses unknown and needs every required field), are `params()`.
        let c: ClassConfig = toml::from_str(
            "accel_bound = 9.0\ndisturbance_bound = 1.0\ndesired_speed_bound = 0.2\n\
             planner_speed = 0.4\nsigma = 0.8\ngamma = 0.1\ncount = 3\nname = \"x\"",
        )
        .unwrap();
        let mut table = toml::Value::try_from(&c).unwrap();
        let t = table.as_table_mut().unwrap();
        for own in ["name", "count", "gains", "initial_speed"] {
            t.remove(own);
        }
        let back: ClassParams = table.try_into().expect("the same fields");
        assert_eq!(back, c.params());
    }
}
