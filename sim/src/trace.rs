//! Time series of a run as CSV: one row per vehicle per sampled tick.

use std::io::Write;

use crate::engine::{Agent, Observer};
use crate::{Real, Vector};

/// Writes `t, vehicle, q, q̇, p, u, clock` every `every` ticks.
pub struct CsvTrace<W: Write> {
    out: W,
    every: u64,
    ticks: u64,
    error: Option<std::io::Error>,
}

impl<W: Write> CsvTrace<W> {
    /// A trace writing to `out` every `every` ticks (at least 1), header first.
    pub fn new<const D: usize>(mut out: W, every: u64) -> std::io::Result<Self> {
        let axes = ["x", "y", "z"];
        let mut header = vec!["t".to_owned(), "vehicle".to_owned()];
        for name in ["q", "v", "p", "u"] {
            for a in &axes[..D] {
                header.push(format!("{name}{a}"));
            }
        }
        header.push("clock".to_owned());
        writeln!(out, "{}", header.join(","))?;
        Ok(Self {
            out,
            every: every.max(1),
            ticks: 0,
            error: None,
        })
    }

    /// The first write error, if any (writing stops at the first one).
    pub fn finish(mut self) -> std::io::Result<W> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.out.flush()?;
        Ok(self.out)
    }

    fn write_tick<const D: usize>(
        &mut self,
        t: Real,
        agents: &[Agent<D>],
        inputs: &[Vector<D>],
    ) -> std::io::Result<()> {
        for (i, (a, u)) in agents.iter().zip(inputs).enumerate() {
            write!(self.out, "{t},{i}")?;
            for v in [&a.position, &a.velocity, &a.virtual_position, u] {
                for x in v.iter() {
                    write!(self.out, ",{x}")?;
                }
            }
            writeln!(self.out, ",{}", a.clock)?;
        }
        Ok(())
    }
}

impl<W: Write, const D: usize> Observer<D> for CsvTrace<W> {
    fn on_tick(&mut self, t: Real, agents: &[Agent<D>], inputs: &[Vector<D>]) {
        if self.error.is_none()
            && self.ticks.is_multiple_of(self.every)
            && let Err(e) = self.write_tick(t, agents, inputs)
        {
            self.error = Some(e);
        }
        self.ticks += 1;
    }
}
