//! Time series of a run as CSV: one row per vehicle per sampled tick.

use std::io::Write;

use crate::model::{Agent, Observer};
use crate::{Real, Vector};

/// Writes `t, vehicle, q, q̇, p, u, clock` at t = 0 and then at every `every`-th
/// tick (t = 0, k h, 2k h, ...). `u` is the input held over the period that ended
/// at t: empty at t = 0, where none has been held yet.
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

    /// One row per vehicle at `t`; `inputs` empty where none was held yet.
    fn write_tick<const D: usize>(
        &mut self,
        t: Real,
        agents: &[Agent<D>],
        inputs: &[Vector<D>],
    ) -> std::io::Result<()> {
        for (i, a) in agents.iter().enumerate() {
            write!(self.out, "{t},{i}")?;
            for v in [&a.position, &a.velocity, &a.virtual_position] {
                for x in v.iter() {
                    write!(self.out, ",{x}")?;
                }
            }
            match inputs.get(i) {
                Some(u) => u.iter().try_for_each(|x| write!(self.out, ",{x}"))?,
                None => (0..D).try_for_each(|_| write!(self.out, ","))?,
            }
            writeln!(self.out, ",{}", a.clock)?;
        }
        Ok(())
    }

    fn write_unless_failed<const D: usize>(
        &mut self,
        t: Real,
        agents: &[Agent<D>],
        inputs: &[Vector<D>],
    ) {
        if self.error.is_none()
            && let Err(e) = self.write_tick(t, agents, inputs)
        {
            self.error = Some(e);
        }
    }
}

impl<W: Write, const D: usize> Observer<D> for CsvTrace<W> {
    fn on_start(&mut self, t: Real, agents: &[Agent<D>]) {
        self.write_unless_failed(t, agents, &[]);
    }

    fn on_tick(&mut self, t: Real, agents: &[Agent<D>], inputs: &[Vector<D>]) {
        self.ticks += 1;
        if self.ticks.is_multiple_of(self.every) {
            self.write_unless_failed(t, agents, inputs);
        }
    }
}
