//! The references of a run at every half step, streamed through a small buffer on vector
//! lanes while the plan runs ([`RefStream`]), so that the step loop never holds the whole
//! reference table.

use crate::model::coulomb;
use crate::plan::{Plan, ReferenceBlock, ReferenceLanes};

/// References streamed per refill of the buffer (32 steps), and the buffer length: a
/// refill keeps the last lane batch and computes eight more, all batches aligned as in
/// [`Plan::reference_table`].
pub(super) const CHUNK: usize = 64;
pub(super) const BUF: usize = CHUNK + 8;

/// The references of a run at every half step, k·dt/2 for k < `count`: entry k equals
/// entry k of `plan.reference_table(dt / 2, count)` (tested), computed 64 at a time into a
/// small buffer while the plan runs; from `hold_from` on, every entry is the rest state.
pub(super) struct RefStream<'a> {
    pub(super) lanes: ReferenceLanes<'a>,
    pub(super) step: f64,
    pub(super) count: usize,
    pub(super) forces: bool,
    pub(super) buf: ReferenceBlock<BUF>,
    /// Table index of `buf`'s first entry.
    pub(super) base: usize,
    /// The first k with k·step ≥ T*.
    pub(super) hold_from: usize,
    /// The Coulomb forces (trolley, hoist) added to the feedforward forces
    /// ([`RefStream::with_friction`]).
    friction: Option<[f64; 2]>,
}

impl<'a> RefStream<'a> {
    pub(super) fn new(plan: &'a Plan, step: f64, count: usize, forces: bool) -> Self {
        let tt = plan.transport_time;
        let mut hold_from = ((tt / step).ceil() as usize).min(count);
        while hold_from > 0 && (hold_from - 1) as f64 * step >= tt {
            hold_from -= 1;
        }
        while hold_from < count && (hold_from as f64 * step) < tt {
            hold_from += 1;
        }
        let lanes = plan.reference_lanes();
        let mut buf = ReferenceBlock::new();
        lanes.fill(step, count, 0, &mut buf, 0, forces);
        Self {
            lanes,
            step,
            count,
            forces,
            buf,
            base: 0,
            hold_from,
            friction: None,
        }
    }

    /// The stream whose feedforward forces add the Coulomb friction `friction` =
    /// (Fx, Fl) of the planned velocities, Fx tanh(ẋ_r / v_s) and Fl tanh(l̇1_r / v_s)
    /// ([`coulomb`]): the friction compensation of `flatness_pd` and `lqr`. `None`
    /// leaves the forces as the plan gives them.
    pub(super) fn with_friction(mut self, friction: Option<[f64; 2]>) -> Self {
        self.friction = friction;
        self.compensate(0);
        self
    }

    /// Adds the friction feedforward to the buffer's entries from `from` on (those below
    /// `count`).
    fn compensate(&mut self, from: usize) {
        let Some([fx, fl]) = self.friction else {
            return;
        };
        let end = BUF.min(self.count.saturating_sub(self.base));
        for i in from..end {
            let mut r = self.buf.get(i);
            r.force[0] += coulomb(fx, r.x[1]);
            r.force[1] += coulomb(fl, r.l1[1]);
            self.buf.set(i, &r);
        }
    }

    /// The buffer index of entry k, for k = 0, 2, 4, … in turn (entries k, k + 1, k + 2
    /// are then at hand).
    #[inline(always)]
    pub(super) fn at(&mut self, k: usize) -> usize {
        let i = k - self.base;
        if i < CHUNK {
            return i;
        }
        self.refill();
        k - self.base
    }

    #[inline(never)]
    fn refill(&mut self) {
        self.buf.shift(CHUNK);
        self.base += CHUNK;
        let keep = BUF - CHUNK;
        let (step, count, forces) = (self.step, self.count, self.forces);
        self.lanes
            .fill(step, count, self.base + keep, &mut self.buf, keep, forces);
        self.compensate(keep);
    }
}
