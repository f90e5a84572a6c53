//! Flag types shared by several commands.

use clap::ValueEnum;
use tether_design::{Bound, Variant};
use tether_sim::ControllerName;

/// `--controller` / `--controllers`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ControllerArg {
    /// Planner (7) + tracker (8).
    TwoLayer,
    /// The paper's baseline (11).
    Baseline,
    /// The baseline with its attractive term matched to the planner's speed.
    BaselineMatched,
}

impl From<ControllerArg> for ControllerName {
    fn from(c: ControllerArg) -> Self {
        match c {
            ControllerArg::TwoLayer => Self::TwoLayer,
            ControllerArg::Baseline => Self::Baseline,
            ControllerArg::BaselineMatched => Self::BaselineMatched,
        }
    }
}

/// `value` if it is finite and positive, else the error naming `flag` and saying
/// what it must be (`what` names the quantity and its unit).
pub fn finite_positive(flag: &str, value: f64, what: &str) -> anyhow::Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        anyhow::bail!(
            "invalid `{flag}` = {}: {what} must be a finite positive number",
            tether_design::Shown(value)
        )
    }
}

/// `--variant`: how vehicles learn their neighbours.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum VariantArg {
    /// Communicated virtual positions: r_p = r + 2ε, R > r + 4ε.
    #[default]
    Communicated,
    /// Sensed vehicle positions: r_p = r + 3ε, R > r + 5ε.
    Sensed,
}

impl From<VariantArg> for Variant {
    fn from(v: VariantArg) -> Self {
        match v {
            VariantArg::Communicated => Variant::Communicated,
            VariantArg::Sensed => Variant::Sensed,
        }
    }
}

/// A value or a range of values, the one syntax for ranges across the CLI:
/// `5` (a point), `4.75..5.25` (both ends included), `5±5%` or `5+-5%` (a
/// relative half-width), `5±0.25` or `5+-0.25` (an absolute one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeArg {
    /// The least value.
    pub lo: f64,
    /// The greatest value.
    pub hi: f64,
}

impl RangeArg {
    /// The centre, the value a point formula is evaluated at.
    pub fn centre(&self) -> f64 {
        0.5 * self.lo + 0.5 * self.hi
    }

    /// As an interval.
    pub fn interval(&self) -> inari::Interval {
        inari::Interval::try_from((self.lo, self.hi)).unwrap_or(inari::Interval::ENTIRE)
    }
}

fn point(x: f64) -> inari::Interval {
    inari::Interval::try_from((x, x)).unwrap_or(inari::Interval::ENTIRE)
}

impl std::str::FromStr for RangeArg {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let number = |t: &str| -> Result<f64, String> {
            let t = t.trim();
            let x: f64 = t
                .parse()
                .map_err(|_| format!("`{t}` is not a number (ranges: 5, 4.75..5.25, 5±5%)"))?;
            if x.is_finite() {
                Ok(x)
            } else {
                Err(format!("`{t}` is not finite"))
            }
        };
        let (lo, hi) = if let Some((a, b)) = s.split_once("..") {
            (number(a)?, number(b)?)
        } else if let Some((c, w)) = s.split_once('±').or_else(|| s.split_once("+-")) {
            let c = number(c)?;
            let half = match w.trim().strip_suffix('%') {
                Some(p) => {
                    let p = number(p)?;
                    if !(0.0..100.0).contains(&p) {
                        return Err(format!("the half-width {p}% must lie in [0, 100)"));
                    }
                    point(c.abs()) * point(p) / point(100.0)
                }
                None => point(number(w)?),
            };
            if half.inf() < 0.0 {
                return Err(format!(
                    "the half-width {} must not be negative",
                    half.inf()
                ));
            }
            // Rounded outward, so the range holds every value the user meant.
            ((point(c) - half).inf(), (point(c) + half).sup())
        } else {
            let x = number(s)?;
            (x, x)
        };
        if lo > hi {
            return Err(format!(
                "the range {lo}..{hi} is empty: its lower end exceeds its upper"
            ));
        }
        Ok(Self { lo, hi })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_parse_in_every_form() {
        let r: RangeArg = "4.75..5.25".parse().unwrap();
        assert_eq!((r.lo, r.hi), (4.75, 5.25));
        let p: RangeArg = "5".parse().unwrap();
        assert_eq!((p.lo, p.hi), (5.0, 5.0));
        let pct: RangeArg = "5±5%".parse().unwrap();
        assert_eq!((pct.lo, pct.hi), (4.75, 5.25));
        let third: RangeArg = "1±10%".parse().unwrap();
        assert!(third.lo <= 0.9 && third.hi >= 1.1 && third.hi - third.lo < 0.2 + 1e-15);
        let ascii: RangeArg = "5+-0.25".parse().unwrap();
        assert!(ascii.lo <= 4.75 && ascii.hi >= 5.25);
        for bad in ["5..4", "x", "5±-1", "5±120%", "nan", "1..inf"] {
            assert!(bad.parse::<RangeArg>().is_err(), "{bad}");
        }
    }
}

/// The Rerun recording flags of `tether sim` (and the rate and R_p flags of the
/// other recording commands).
#[derive(Debug, Clone, clap::Args)]
pub struct RrdArgs {
    /// Write a Rerun recording of the run to this file (open it with `rerun FILE.rrd`).
    #[arg(long, value_name = "FILE.rrd")]
    pub rrd: Option<std::path::PathBuf>,
    #[command(flatten)]
    pub how: RrdHow,
}

/// How a Rerun recording samples and draws a run.
#[derive(Debug, Clone, clap::Args)]
pub struct RrdHow {
    /// Samples per second of simulated time in the recording [default: every
    /// control period, or fewer so that vehicles × samples stays within 10⁶].
    #[arg(long, value_name = "HZ")]
    pub rrd_rate: Option<f64>,
    /// Also draw R_p around every virtual agent in the recording.
    #[arg(long)]
    pub rrd_sensing: bool,
}

impl RrdArgs {
    /// The recording options, validated.
    pub fn options(&self) -> anyhow::Result<tether_verify::rrd::RrdOptions> {
        self.how.options()
    }
}

impl RrdHow {
    /// The recording options, validated.
    pub fn options(&self) -> anyhow::Result<tether_verify::rrd::RrdOptions> {
        use tether_verify::rrd::{LogRate, RrdOptions};
        let rate = match self.rrd_rate {
            Some(hz) => LogRate::Hz(finite_positive("--rrd-rate", hz, "the logging rate (Hz)")?),
            None => LogRate::Auto,
        };
        Ok(RrdOptions {
            rate,
            virtual_sensing: self.rrd_sensing,
            ..RrdOptions::default()
        })
    }
}

/// Which certificate bounds ‖q − p‖.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum BoundArg {
    /// Prop. 3 alone (the paper's rule): gains minimise ε of (10).
    Prop3,
    /// The peak certificate alone (exact in the linear regime, from rest): gains
    /// minimise ε_pp (for starts no faster than --initial-speed).
    Peak,
    /// Every certificate but the invariant set: the better certified of the two
    /// optimal designs, bounded by the least certified ε at its gains (the other
    /// design is shown beside).
    #[default]
    Best,
    /// The invariant set alone: a quadratic set the saturated tracker cannot leave
    /// (a float search, then interval branch-and-bound: about a second per class),
    /// for gains whose linear regime does not reach.
    Invariant,
}

impl From<BoundArg> for Bound {
    fn from(b: BoundArg) -> Self {
        match b {
            BoundArg::Prop3 => Bound::Prop3,
            BoundArg::Peak => Bound::Peak,
            BoundArg::Best => Bound::Best,
            BoundArg::Invariant => Bound::Invariant,
        }
    }
}

/// The bound a command uses: its `--bound` flag, else the team file's `bound`, else
/// `best`.
pub fn chosen_bound(flag: Option<BoundArg>, file: Option<Bound>) -> Bound {
    flag.map(Bound::from).or(file).unwrap_or(Bound::Best)
}
