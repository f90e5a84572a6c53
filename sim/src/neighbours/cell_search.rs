//! The grid search proper: the points sorted into their cells, then each occupied
//! cell paired with itself and its later half of neighbouring cells, in parallel
//! tasks whose results are concatenated in task order.

use rayon::prelude::*;

use super::frame::{Frame, MAX_OFFSETS, MAX_ROWS, NO_CELL, Pair, half_offsets};
use crate::Vector;

/// The buffers of one search that need not survive it: shared by searches of
/// different point sets one after the other (each keeps its own `order`).
#[derive(Debug, Default, Clone)]
pub(super) struct GridScratch {
    /// (cell key, point), sorted.
    keyed: Vec<(u64, u32)>,
    /// Where each occupied cell (run of equal keys) starts in `keyed`, ascending,
    /// and the end.
    run_starts: Vec<u32>,
    /// Pairs found per parallel task, concatenated in task order.
    chunks: Vec<Vec<Pair>>,
}

/// Occupied cells handled per parallel task.
const RUNS_PER_TASK: usize = 2048;
/// Points keyed per parallel task.
const POINTS_PER_TASK: usize = 8192;

impl GridScratch {
    /// Sorts the points into their cells: `keyed` by (key, index) and the runs of
    /// equal keys. Keys them in `order` (the last sorted order, updated).
    pub(super) fn sort<const D: usize>(
        &mut self,
        n: usize,
        point: &(impl Fn(usize) -> Vector<D> + Sync),
        frame: &Frame<D>,
        order: &mut Vec<u32>,
    ) {
        if order.len() != n {
            order.clear();
            order.extend(0..n as u32);
        }
        let keyed = &mut self.keyed;
        keyed.clear();
        keyed.resize(n, (0, 0));
        keyed
            .par_chunks_mut(POINTS_PER_TASK)
            .zip(order.par_chunks(POINTS_PER_TASK))
            .for_each(|(keyed, order)| {
                for (slot, &i) in keyed.iter_mut().zip(order) {
                    *slot = (frame.key(&point(i as usize)), i);
                }
            });
        // (key, index) pairs are distinct, so any correct sort gives the same order.
        sort_almost_sorted(keyed);
        let finite_count = keyed.partition_point(|&(key, _)| key != NO_CELL);
        if finite_count == n {
            order.clear();
            order.extend(keyed.iter().map(|&(_, i)| i));
        }
        keyed.truncate(finite_count);
        let run_starts = &mut self.run_starts;
        run_starts.clear();
        // At most one run a point: an exact, not doubling, capacity.
        run_starts.reserve_exact(keyed.len() + 1);
        let mut previous = NO_CELL;
        for (k, &(key, _)) in keyed.iter().enumerate() {
            if key != previous {
                run_starts.push(k as u32);
                previous = key;
            }
        }
        run_starts.push(keyed.len() as u32);
    }

    /// Every pair of points in the same or neighbouring cells for which `test(i, j)`
    /// holds, each once, in the search's order: per cell, its own pairs, then those
    /// with each half offset in [`half_offsets`] order, members by index.
    pub(super) fn search<const D: usize>(
        &mut self,
        frame: &Frame<D>,
        test: impl Fn(u32, u32) -> bool + Sync,
        out: &mut Vec<Pair>,
    ) {
        // The half offsets in order: a row is three cells consecutive along the last
        // axis (stride 1), found by one cursor at its first cell. Row 0 is the
        // cell's own row, where the one half offset is the next cell.
        // Fixed-size tables (a search runs every period: no allocation here): 2-D
        // has 4 half offsets in 2 rows, 3-D 13 in 5.
        let offsets = half_offsets(D);
        let mut row_store = [0u64; MAX_ROWS];
        let mut rows = 1; // row 0, the own row, has base 0
        // (row, position in the row) per offset; in the own row, the position is
        // the key step itself.
        let mut plan_store = [(0usize, 0usize); MAX_OFFSETS];
        for (slot, off) in plan_store.iter_mut().zip(offsets) {
            let last = off[D - 1];
            let delta = frame.delta(off);
            if off[..D - 1].iter().all(|&x| x == 0) {
                *slot = (0, last as usize);
                continue;
            }
            let base = delta.wrapping_sub((last + 1) as u64);
            let row = match row_store[1..rows].iter().position(|&b| b == base) {
                Some(r) => r + 1,
                None => {
                    row_store[rows] = base;
                    rows += 1;
                    rows - 1
                }
            };
            *slot = (row, (last + 1) as usize);
        }
        let row_bases = &row_store[..rows];
        let plan = &plan_store[..offsets.len()];
        const SPAN: u64 = 2; // a row's last cell, from its first
        let (keyed, run_starts) = (&self.keyed, &self.run_starts);
        let runs = run_starts.len() - 1;
        let run_key = |r: usize| keyed[run_starts[r] as usize].0;
        let members_of = |r: usize| &keyed[run_starts[r] as usize..run_starts[r + 1] as usize];
        let tasks = runs.div_ceil(RUNS_PER_TASK);
        let chunks = &mut self.chunks;
        chunks.resize_with(tasks, Default::default);
        chunks.par_iter_mut().enumerate().for_each(|(task, local)| {
            local.clear();
            let mut emit = |i: u32, j: u32| {
                if test(i, j) {
                    local.push((i.min(j), i.max(j)));
                }
            };
            let first = task * RUNS_PER_TASK;
            let last = (first + RUNS_PER_TASK).min(runs);
            // One cursor per row (but the own one) into the runs, advanced
            // monotonically: the first run at or after the row's first cell.
            let mut cursor_store = [0usize; MAX_ROWS];
            for (c, &b) in cursor_store.iter_mut().zip(row_bases) {
                let target = run_key(first).wrapping_add(b);
                *c = run_starts[..runs].partition_point(|&st| keyed[st as usize].0 < target);
            }
            let cursors = &mut cursor_store[..row_bases.len()];
            // The occupied cells of each row, by position (NONE if empty).
            const NONE: usize = usize::MAX;
            let mut found_store = [[NONE; 3]; MAX_ROWS];
            let found = &mut found_store[..row_bases.len()];
            for a in first..last {
                let key = run_key(a);
                let members = members_of(a);
                for (x, &(_, i)) in members.iter().enumerate() {
                    for &(_, j) in &members[x + 1..] {
                        emit(i, j);
                    }
                }
                let mut any = a + 1 < runs && run_key(a + 1) == key.wrapping_add(1);
                for (c, &base) in cursors.iter_mut().zip(row_bases).skip(1) {
                    let target = key.wrapping_add(base);
                    while *c < runs && run_key(*c) < target {
                        *c += 1;
                    }
                    any |= *c < runs && run_key(*c) <= target.saturating_add(SPAN);
                }
                if !any {
                    continue;
                }
                for (r, row) in found.iter_mut().enumerate() {
                    *row = [NONE; 3];
                    let (start, mut b) = if r == 0 {
                        (key, a + 1)
                    } else {
                        (key.wrapping_add(row_bases[r]), cursors[r])
                    };
                    while b < runs && run_key(b) - start <= SPAN {
                        row[(run_key(b) - start) as usize] = b;
                        b += 1;
                    }
                }
                for &(row, at) in plan {
                    let b = found[row][at];
                    if b == NONE {
                        continue;
                    }
                    for &(_, i) in members {
                        for &(_, j) in members_of(b) {
                            emit(i, j);
                        }
                    }
                }
            }
        });
        let total = chunks.iter().map(Vec::len).sum();
        out.reserve(total);
        for c in chunks.iter() {
            out.extend_from_slice(c);
        }
    }
}

/// Sorts `v`, fast when it is almost sorted (points move little between calls): an
/// insertion sort, abandoned for a quicksort once it has moved more than a few
/// elements per entry. Any correct sort gives the same result on distinct entries.
fn sort_almost_sorted(v: &mut [(u64, u32)]) {
    let budget = 4 * v.len() + 64;
    let mut moved = 0usize;
    for k in 1..v.len() {
        if v[k] >= v[k - 1] {
            continue;
        }
        let x = v[k];
        let mut j = k;
        while j > 0 && v[j - 1] > x {
            v[j] = v[j - 1];
            j -= 1;
        }
        v[j] = x;
        moved += k - j;
        if moved > budget {
            // Unstable (in place, no buffer): the entries are distinct.
            if v.len() > 4 * RUNS_PER_TASK {
                v.par_sort_unstable();
            } else {
                v.sort_unstable();
            }
            return;
        }
    }
}
